// SPDX-License-Identifier: Apache-2.0
// Passthrough nodes between the classic and XML encodings (X3D 19776-1 and -2:
// same nodes and fields, different syntax). See vrml_passthrough.h for the limits.
#include "io/x3d/vrml_passthrough.h"

#include <algorithm>
#include <pugixml.hpp>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "io/formats.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace {

constexpr int kMaxDepth = 256;

bool is_mf_string(std::string_view field) {
    static const std::unordered_set<std::string_view> k = {
        "url",     "type",      "info",    "string",         "family",
        "justify", "parameter", "backUrl", "bottomUrl",      "frontUrl",
        "leftUrl", "rightUrl",  "topUrl",  "transitionType", "objectType"};
    return k.count(field) != 0;
}

bool is_mf_number(std::string_view field, std::string_view node) {
    static const std::unordered_set<std::string_view> k = {
        "key", "keyValue", "range", "skyAngle", "groundAngle", "skyColor", "groundColor",
        "avatarSize", "point", "vector", "coordIndex", "colorIndex", "normalIndex", "texCoordIndex",
        "index", "height", "crossSection", "spine", "fanCount", "stripCount", "vertexCount",
        "length", "keyVelocity", "weight",
        // H-Anim (19774): MFFloat / MFInt32 / MFVec3f fields of Humanoid, Joint, Displacer
        "stiffness", "llimit", "ulimit", "skinCoordIndex", "skinCoordWeight", "displacements",
        "coordIndex", "jointBindingPositions", "jointBindingScales", "jointBindingRotations"};
    if (k.count(field)) return true;
    if (field == "color") return node == "Color" || node == "ColorRGBA";
    if (field == "scale" || field == "orientation") return node == "Extrusion";
    return false;
}

// VRML97 and the X3D nodes a passthrough is likely to hold. A type not listed here
// (a PROTO instance, an extension node) is not converted.
bool is_standard_node(std::string_view t) {
    static const std::unordered_set<std::string_view> k = {"HAnimHumanoid",
                                                           "HAnimJoint",
                                                           "HAnimSegment",
                                                           "HAnimSite",
                                                           "HAnimDisplacer",
                                                           "HAnimMotion",
                                                           "Anchor",
                                                           "Appearance",
                                                           "AudioClip",
                                                           "Background",
                                                           "Billboard",
                                                           "Box",
                                                           "Collision",
                                                           "Color",
                                                           "ColorInterpolator",
                                                           "ColorRGBA",
                                                           "Cone",
                                                           "Coordinate",
                                                           "CoordinateDouble",
                                                           "CoordinateInterpolator",
                                                           "Cylinder",
                                                           "CylinderSensor",
                                                           "DirectionalLight",
                                                           "ElevationGrid",
                                                           "Extrusion",
                                                           "Fog",
                                                           "FontStyle",
                                                           "Group",
                                                           "ImageTexture",
                                                           "IndexedFaceSet",
                                                           "IndexedLineSet",
                                                           "Inline",
                                                           "LOD",
                                                           "LineSet",
                                                           "Material",
                                                           "MovieTexture",
                                                           "NavigationInfo",
                                                           "Normal",
                                                           "NormalInterpolator",
                                                           "OrientationInterpolator",
                                                           "OrthoViewpoint",
                                                           "PixelTexture",
                                                           "PlaneSensor",
                                                           "PointLight",
                                                           "PointSet",
                                                           "PositionInterpolator",
                                                           "ProximitySensor",
                                                           "ScalarInterpolator",
                                                           "Shape",
                                                           "Sound",
                                                           "Sphere",
                                                           "SphereSensor",
                                                           "SpotLight",
                                                           "StaticGroup",
                                                           "Switch",
                                                           "Text",
                                                           "TextureBackground",
                                                           "TextureCoordinate",
                                                           "TextureTransform",
                                                           "TimeSensor",
                                                           "TouchSensor",
                                                           "Transform",
                                                           "Viewpoint",
                                                           "ViewpointGroup",
                                                           "VisibilitySensor",
                                                           "WorldInfo",
                                                           "KeySensor",
                                                           "StringSensor",
                                                           "BooleanFilter",
                                                           "BooleanToggle",
                                                           "BooleanTrigger",
                                                           "BooleanSequencer",
                                                           "IntegerSequencer",
                                                           "IntegerTrigger",
                                                           "TimeTrigger",
                                                           "MetadataString",
                                                           "MetadataFloat",
                                                           "MetadataInteger",
                                                           "MetadataDouble",
                                                           "MetadataSet",
                                                           "IndexedTriangleSet",
                                                           "TriangleSet",
                                                           "IndexedTriangleFanSet",
                                                           "IndexedTriangleStripSet",
                                                           "TriangleFanSet",
                                                           "TriangleStripSet",
                                                           "TwoSidedMaterial",
                                                           "MultiTexture",
                                                           "LoadSensor"};
    return k.count(t) != 0;
}

bool is_interface_keyword(std::string_view t) {
    return t == "field" || t == "eventIn" || t == "eventOut" || t == "exposedField" ||
           t == "inputOnly" || t == "outputOnly" || t == "initializeOnly" || t == "inputOutput" ||
           t == "IS";
}

void xml_escape(std::string& out, std::string_view s) {
    for (const char c : s) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&apos;";
                break;
            default:
                out.push_back(c);
        }
    }
}

void classic_escape(std::string& out, std::string_view s) {
    for (const char c : s) {
        if (c == '"' || c == '\\') out.push_back('\\');
        out.push_back(c);
    }
}

bool valid_identifier(std::string_view s) {
    if (s.empty()) return false;
    const unsigned char first = static_cast<unsigned char>(s[0]);
    if ((first >= '0' && first <= '9') || first == '+' || first == '-') return false;
    for (const char ch : s) {
        const unsigned char c = static_cast<unsigned char>(ch);
        if (c <= 0x20 || c == '"' || c == '#' || c == '\'' || c == ',' || c == '.' || c == '[' ||
            c == '\\' || c == ']' || c == '{' || c == '}' || c == 0x7f)
            return false;
    }
    return true;
}

// ---- classic -> XML --------------------------------------------------------------

class ClassicToXml {
public:
    explicit ClassicToXml(std::string_view text) : tok_(text, ctx_) {}

    std::optional<std::string> run() {
        if (!tok_.advance()) return std::nullopt;
        std::string out;
        if (cur().is("ROUTE")) {
            if (!route(out)) return std::nullopt;
        } else if (is_statement(cur())) {
            if (!statement(out)) return std::nullopt;
        } else if (!node({}, out, 0)) {
            return std::nullopt;
        }
        if (cur().kind != TokenKind::End) return std::nullopt;
        return out;
    }

private:
    const Token& cur() const { return tok_.current(); }
    bool next() { return static_cast<bool>(tok_.advance()); }

    bool route(std::string& out) {
        std::string part[4];
        if (!next()) return false;
        for (int side = 0; side < 2; ++side) {
            if (cur().kind != TokenKind::Identifier) return false;
            part[2 * side] = std::string(cur().text);
            if (!next() || cur().kind != TokenKind::Period || !next()) return false;
            if (cur().kind != TokenKind::Identifier) return false;
            part[2 * side + 1] = std::string(cur().text);
            if (!next()) return false;
            if (side == 0) {
                if (!cur().is("TO") || !next()) return false;
            }
        }
        out += "<ROUTE fromNode='";
        xml_escape(out, part[0]);
        out += "' fromField='";
        xml_escape(out, part[1]);
        out += "' toNode='";
        xml_escape(out, part[2]);
        out += "' toField='";
        xml_escape(out, part[3]);
        out += "'/>";
        return true;
    }

    static bool is_statement(const Token& t) {
        return t.is("PROFILE") || t.is("COMPONENT") || t.is("META") || t.is("UNIT") ||
               t.is("IMPORT") || t.is("EXPORT");
    }

    // The next token's text (strings decoded); false at the end.
    bool word(std::string& w) {
        if (!next() || cur().kind == TokenKind::End) return false;
        w = cur().kind == TokenKind::String ? decode_string(cur()) : std::string(cur().text);
        return true;
    }

    void attribute(std::string& out, const char* name, std::string_view v) {
        out += ' ';
        out += name;
        out += "='";
        xml_escape(out, v);
        out += '\'';
    }

    // X3D header statements and IMPORT/EXPORT (19776-2 6.3, 19776-1 5.3.2 and 6.x).
    bool statement(std::string& out) {
        const std::string kind(cur().text);
        std::string a, b, c;
        if (kind == "PROFILE") {
            if (!word(a) || !next()) return false;
            out = "<!--profile " + a + "-->";  // the writer takes the profile itself
            return true;
        }
        if (kind == "COMPONENT") {
            if (!word(a)) return false;
            std::string level = "1";
            if (!next()) return false;
            // Name:2, Name: 2, Name :2, Name : 2
            const auto colon = a.find(':');
            if (colon != std::string::npos) {
                if (colon + 1 < a.size()) {
                    level = a.substr(colon + 1);
                } else if (cur().kind == TokenKind::Number) {
                    level = cur().text;
                    if (!next()) return false;
                }
                a.resize(colon);
            } else if (cur().is(":")) {
                if (!next() || cur().kind != TokenKind::Number) return false;
                level = cur().text;
                if (!next()) return false;
            } else if (cur().kind == TokenKind::Identifier && cur().text.starts_with(":")) {
                level = cur().text.substr(1);
                if (!next()) return false;
            }
            out = "<component";
            attribute(out, "name", a);
            attribute(out, "level", level);
            out += "/>";
            return true;
        }
        if (kind == "META") {
            if (!word(a) || !word(b) || !next()) return false;
            out = "<meta";
            attribute(out, "name", a);
            attribute(out, "content", b);
            out += "/>";
            return true;
        }
        if (kind == "UNIT") {
            if (!word(a) || !word(b) || !word(c) || !next()) return false;
            out = "<unit";
            attribute(out, "category", a);
            attribute(out, "name", b);
            attribute(out, "conversionFactor", c);
            out += "/>";
            return true;
        }
        if (kind == "IMPORT") {  // IMPORT inline.exported [AS name]
            if (!word(a) || !next() || cur().kind != TokenKind::Period || !word(b) || !next())
                return false;
            c = b;
            if (cur().is("AS") && (!word(c) || !next())) return false;
            out = "<IMPORT";
            attribute(out, "inlineDEF", a);
            attribute(out, "importedDEF", b);
            attribute(out, "AS", c);
            out += "/>";
            return true;
        }
        // EXPORT local [AS name]
        if (!word(a) || !next()) return false;
        b = a;
        if (cur().is("AS") && (!word(b) || !next())) return false;
        out = "<EXPORT";
        attribute(out, "localDEF", a);
        attribute(out, "AS", b);
        out += "/>";
        return true;
    }

    bool node(std::string_view container, std::string& out, int depth) {
        if (depth > kMaxDepth || cur().kind != TokenKind::Identifier) return false;
        std::string def;
        if (cur().is("USE")) {
            if (!next() || cur().kind != TokenKind::Identifier) return false;
            const auto it = types_.find(std::string(cur().text));
            if (it == types_.end()) return false;  // defined outside this text: type unknown
            out += "<" + it->second + " USE='";
            xml_escape(out, cur().text);
            out += "'";
            container_attribute(out, container);
            out += "/>";
            return next();
        }
        if (cur().is("DEF")) {
            if (!next() || cur().kind != TokenKind::Identifier) return false;
            def = std::string(cur().text);
            if (!next()) return false;
        }
        if (cur().kind != TokenKind::Identifier || !is_standard_node(cur().text)) return false;
        const std::string type(cur().text);
        if (!next() || cur().kind != TokenKind::LBrace || !next()) return false;
        if (!def.empty()) types_[def] = type;
        std::string attrs, kids;
        while (cur().kind != TokenKind::RBrace) {
            if (cur().kind != TokenKind::Identifier || is_interface_keyword(cur().text))
                return false;
            std::string field(cur().text);
            if ((type == "Switch" && field == "choice") || (type == "LOD" && field == "level"))
                field = "children";
            if (!next()) return false;
            if (!value(type, field, attrs, kids, depth)) return false;
            if (cur().is("IS")) return false;
        }
        if (!next()) return false;
        out += "<" + type;
        if (!def.empty()) {
            out += " DEF='";
            xml_escape(out, def);
            out += "'";
        }
        container_attribute(out, container);
        out += attrs;
        if (kids.empty()) {
            out += "/>";
        } else {
            out += ">" + kids + "</" + type + ">";
        }
        return true;
    }

    static void container_attribute(std::string& out, std::string_view container) {
        if (container.empty() || container == "children") return;
        out += " containerField='";
        out += container;
        out += "'";
    }

    bool starts_node() const {
        return cur().kind == TokenKind::Identifier && !cur().is("TRUE") && !cur().is("FALSE");
    }

    bool value(const std::string& type, const std::string& field, std::string& attrs,
               std::string& kids, int depth) {
        if (cur().is("NULL")) return next();
        const bool bracket = cur().kind == TokenKind::LBracket;
        if (bracket && !next()) return false;
        if (bracket && cur().kind == TokenKind::RBracket) return next();  // empty: the default
        if (starts_node()) {
            if (!bracket) return node(field, kids, depth + 1);
            while (cur().kind != TokenKind::RBracket) {
                if (cur().is("NULL")) {
                    if (!next()) return false;
                    continue;
                }
                if (!starts_node() || !node(field, kids, depth + 1)) return false;
            }
            return next();
        }
        std::vector<Token> items;
        while (bracket ? cur().kind != TokenKind::RBracket
                       : (cur().kind == TokenKind::Number || cur().kind == TokenKind::String ||
                          cur().is("TRUE") || cur().is("FALSE"))) {
            if (cur().kind == TokenKind::End || cur().kind == TokenKind::LBrace ||
                cur().kind == TokenKind::RBrace)
                return false;
            items.push_back(cur());
            if (!next()) return false;
            // An unbracketed string or boolean is one value; numbers run on (SFVec3f ...).
            if (!bracket && items.back().kind != TokenKind::Number) break;
        }
        if (bracket && !next()) return false;
        std::string v;
        const bool strings = !items.empty() && items[0].kind == TokenKind::String;
        for (std::size_t i = 0; i < items.size(); ++i) {
            const Token& t = items[i];
            if ((t.kind == TokenKind::String) != strings) return false;  // mixed list
            if (i) v += ' ';
            if (t.is("TRUE"))
                v += "true";
            else if (t.is("FALSE"))
                v += "false";
            else if (t.kind == TokenKind::Number)
                v += std::string(t.text);
            else if (bracket || is_mf_string(field))
                v += std::string(t.text);  // keeps "..."
            else
                v += decode_string(t);
        }
        (void)type;
        attrs += " " + field + "='";
        xml_escape(attrs, v);
        attrs += "'";
        return true;
    }

    ReadContext ctx_{"passthrough", {}, nullptr, nullptr};
    Tokenizer tok_;
    std::unordered_map<std::string, std::string> types_;  // DEF name -> node type (lookup only)
};

// ---- XML -> classic --------------------------------------------------------------

std::string_view default_container(std::string_view t) {
    static const std::unordered_set<std::string_view> kGeometry = {"Box",
                                                                   "Cone",
                                                                   "Cylinder",
                                                                   "Sphere",
                                                                   "Text",
                                                                   "IndexedFaceSet",
                                                                   "IndexedLineSet",
                                                                   "LineSet",
                                                                   "PointSet",
                                                                   "ElevationGrid",
                                                                   "Extrusion",
                                                                   "IndexedTriangleSet",
                                                                   "TriangleSet",
                                                                   "IndexedTriangleFanSet",
                                                                   "IndexedTriangleStripSet",
                                                                   "TriangleFanSet",
                                                                   "TriangleStripSet"};
    if (kGeometry.count(t)) return "geometry";
    if (t == "Appearance") return "appearance";
    if (t == "Material" || t == "TwoSidedMaterial") return "material";
    if (t == "ImageTexture" || t == "PixelTexture" || t == "MovieTexture" || t == "MultiTexture")
        return "texture";
    if (t == "TextureTransform") return "textureTransform";
    if (t == "Coordinate" || t == "CoordinateDouble") return "coord";
    if (t == "Color" || t == "ColorRGBA") return "color";
    if (t == "Normal") return "normal";
    if (t == "TextureCoordinate") return "texCoord";
    if (t == "FontStyle") return "fontStyle";
    if (t == "AudioClip") return "source";
    if (t.starts_with("Metadata")) return "metadata";
    return "children";
}

bool is_sf_node_field(std::string_view f) {
    return f == "geometry" || f == "appearance" || f == "material" || f == "texture" ||
           f == "textureTransform" || f == "coord" || f == "color" || f == "normal" ||
           f == "texCoord" || f == "fontStyle" || f == "source" || f == "metadata" || f == "proxy";
}

bool is_number_list(std::string_view v, std::size_t& count) {
    count = 0;
    std::size_t i = 0;
    while (i < v.size()) {
        while (i < v.size() &&
               (v[i] == ' ' || v[i] == '\t' || v[i] == '\n' || v[i] == '\r' || v[i] == ','))
            ++i;
        if (i >= v.size()) break;
        const std::size_t b = i;
        while (i < v.size() &&
               !(v[i] == ' ' || v[i] == '\t' || v[i] == '\n' || v[i] == '\r' || v[i] == ','))
            ++i;
        double d = 0;
        std::int32_t n = 0;
        const std::string_view t = v.substr(b, i - b);
        if (parse_double(t, d) != NumberError::None && parse_int32(t, n) != NumberError::None)
            return false;
        ++count;
    }
    return true;
}

bool element_to_classic(pugi::xml_node e, bool vrml97, std::string& out, int depth) {
    if (depth > kMaxDepth) return false;
    const std::string_view type = e.name();
    if (type == "ROUTE") {
        const char* a[4] = {"fromNode", "fromField", "toNode", "toField"};
        std::string v[4];
        for (int i = 0; i < 4; ++i) {
            v[i] = e.attribute(a[i]).value();
            if (!valid_identifier(v[i])) return false;
        }
        out += "ROUTE " + v[0] + "." + v[1] + " TO " + v[2] + "." + v[3];
        return true;
    }
    auto quoted = [](std::string_view v) {
        std::string q = "\"";
        classic_escape(q, v);
        return q + "\"";
    };
    if (type == "component" || type == "unit" || type == "meta" || type == "IMPORT" ||
        type == "EXPORT") {
        auto attr = [&](const char* n) { return std::string(e.attribute(n).value()); };
        if (type == "meta") {
            out += "META " + quoted(attr("name")) + " " + quoted(attr("content"));
            return true;
        }
        if (type == "component") {
            if (!valid_identifier(attr("name"))) return false;
            const std::string level = attr("level");
            out += "COMPONENT " + attr("name") + (level.empty() ? "" : ":" + level);
            return true;
        }
        if (type == "unit") {
            out += "UNIT " + attr("category") + " " + attr("name") + " " + attr("conversionFactor");
            return true;
        }
        const bool imp = type == "IMPORT";
        const std::string a = imp ? attr("inlineDEF") : attr("localDEF");
        const std::string b = imp ? attr("importedDEF") : attr("AS");
        const std::string as = attr("AS");
        if (!valid_identifier(a) || !valid_identifier(b)) return false;
        if (imp) {
            out += "IMPORT " + a + "." + b;
            if (!as.empty() && as != b) out += " AS " + as;
        } else {
            out += "EXPORT " + a;
            if (!as.empty() && as != a) out += " AS " + as;
        }
        return true;
    }
    if (type == "ProtoDeclare" || type == "ExternProtoDeclare" || type == "ProtoInstance" ||
        type == "IS" || type == "field" || type == "fieldValue" || type == "connect" ||
        type == "ProtoInterface" || type == "ProtoBody")
        return false;
    if (!valid_identifier(type)) return false;
    if (const pugi::xml_attribute use = e.attribute("USE")) {
        if (!valid_identifier(use.value())) return false;
        out += "USE ";
        out += use.value();
        return true;
    }
    if (const pugi::xml_attribute def = e.attribute("DEF")) {
        if (!valid_identifier(def.value())) return false;
        out += "DEF ";
        out += def.value();
        out += ' ';
    }
    out += type;
    out += " {";
    for (pugi::xml_attribute a = e.first_attribute(); a; a = a.next_attribute()) {
        const std::string_view f = a.name();
        if (f == "DEF" || f == "USE" || f == "containerField" || f == "class" || f == "id" ||
            f == "style" || f.starts_with("xmlns") || f.find(':') != std::string_view::npos)
            continue;
        if (!valid_identifier(f)) return false;
        const std::string_view v = a.value();
        out += ' ';
        out += f;
        out += ' ';
        std::size_t count = 0;
        if (is_mf_string(f)) {
            out += "[ ";
            if (v.find('"') != std::string_view::npos) {
                out += v;
            } else if (!v.empty()) {
                out += '"';
                classic_escape(out, v);
                out += '"';
            }
            out += " ]";
        } else if (v == "true" || v == "false" || v == "TRUE" || v == "FALSE") {
            out += (v == "true" || v == "TRUE") ? "TRUE" : "FALSE";
        } else if (is_number_list(v, count) && count > 0) {
            const bool mf = is_mf_number(f, type) || count > 4;
            if (mf) out += "[ ";
            for (const char c : v) out.push_back(c == ',' ? ' ' : c);
            if (mf) out += " ]";
        } else if (is_mf_number(f, type)) {
            out += "[ ]";
        } else {
            out += '"';
            classic_escape(out, v);
            out += '"';
        }
    }
    // Children grouped by their field, in order of first appearance.
    std::vector<std::pair<std::string, std::vector<pugi::xml_node>>> fields;
    for (pugi::xml_node c = e.first_child(); c; c = c.next_sibling()) {
        if (c.type() == pugi::node_comment) continue;
        if (c.type() != pugi::node_element) {
            // Text or CDATA (a Script body) has no classic field to go to.
            const std::string_view t = c.value();
            if (t.find_first_not_of(" \t\r\n") != std::string_view::npos) return false;
            continue;
        }
        std::string container = c.attribute("containerField").value();
        if (container.empty()) container = std::string(default_container(c.name()));
        if (vrml97 && container == "children" && type == "Switch") container = "choice";
        if (vrml97 && container == "children" && type == "LOD") container = "level";
        auto it = std::find_if(fields.begin(), fields.end(),
                               [&](const auto& p) { return p.first == container; });
        if (it == fields.end()) {
            fields.emplace_back(container, std::vector<pugi::xml_node>{});
            it = fields.end() - 1;
        }
        it->second.push_back(c);
    }
    for (const auto& [field, nodes] : fields) {
        out += ' ';
        out += field;
        const bool sf = is_sf_node_field(field) && nodes.size() == 1;
        out += sf ? " " : " [ ";
        for (const pugi::xml_node c : nodes) {
            if (!element_to_classic(c, vrml97, out, depth + 1)) return false;
            out += ' ';
        }
        if (!sf) out += "]";
    }
    out += " }";
    return true;
}

}  // namespace

std::optional<std::string> classic_to_xml(std::string_view text) {
    try {
        return ClassicToXml(text).run();
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

std::optional<std::string> xml_to_classic(std::string_view text, bool vrml97) {
    try {
        pugi::xml_document doc;
        if (!doc.load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_utf8))
            return std::nullopt;
        const pugi::xml_node e = doc.document_element();
        if (!e) return std::nullopt;
        std::string out;
        if (!element_to_classic(e, vrml97, out, 0)) return std::nullopt;
        return out;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

}  // namespace meshpost::detail
