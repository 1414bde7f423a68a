// SPDX-License-Identifier: Apache-2.0
// Passthrough nodes between the classic and XML encodings (X3D 19776-1 and -2:
// same nodes and fields, different syntax). See vrml_passthrough.h for the limits.
#include "io/x3d/vrml_passthrough.h"

#include <algorithm>
#include <cctype>
#include <initializer_list>
#include <pugixml.hpp>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "io/formats.h"
#include "io/x3d/node_table.h"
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

// A node type of the X3D 4.0 / VRML97 node table. Another type (a PROTO instance, an
// extension node) is not converted from classic to XML, where it would need a
// ProtoInstance.
bool is_standard_node(std::string_view t) { return x3d::find_node(t) != nullptr; }

// The table's field of a node, or nullptr (unknown node or field: types are inferred).
const x3d::FieldInfo* table_field(std::string_view node, std::string_view field) {
    const x3d::NodeInfo* n = x3d::find_node(node);
    return n ? x3d::find_field(*n, field) : nullptr;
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

// The containerField of a node type: the node table's default, children for a type the
// table does not know.
std::string_view default_container(std::string_view type) {
    const x3d::NodeInfo* n = x3d::find_node(type);
    return n ? n->container : std::string_view("children");
}

// ---- classic -> XML --------------------------------------------------------------

class ClassicToXml {
public:
    ClassicToXml(std::string_view text, const DefTypes* defined)
        : tok_(text, ctx_), defined_(defined) {}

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

    // `<name a='v' .../>` (values escaped).
    static std::string empty_element(
        const char* name,
        std::initializer_list<std::pair<const char*, std::string_view>> attributes) {
        std::string out = "<";
        out += name;
        for (const auto& [a, v] : attributes) {
            out += ' ';
            out += a;
            out += "='";
            xml_escape(out, v);
            out += '\'';
        }
        return out + "/>";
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
            out = empty_element("component", {{"name", a}, {"level", level}});
            return true;
        }
        if (kind == "META") {
            if (!word(a) || !word(b) || !next()) return false;
            out = empty_element("meta", {{"name", a}, {"content", b}});
            return true;
        }
        if (kind == "UNIT") {
            if (!word(a) || !word(b) || !word(c) || !next()) return false;
            out = empty_element("unit", {{"category", a}, {"name", b}, {"conversionFactor", c}});
            return true;
        }
        if (kind == "IMPORT") {  // IMPORT inline.exported [AS name]
            if (!word(a) || !next() || cur().kind != TokenKind::Period || !word(b) || !next())
                return false;
            c = b;
            if (cur().is("AS") && (!word(c) || !next())) return false;
            out = empty_element("IMPORT", {{"inlineDEF", a}, {"importedDEF", b}, {"AS", c}});
            return true;
        }
        // EXPORT local [AS name]
        if (!word(a) || !next()) return false;
        b = a;
        if (cur().is("AS") && (!word(b) || !next())) return false;
        out = empty_element("EXPORT", {{"localDEF", a}, {"AS", b}});
        return true;
    }

    bool node(std::string_view container, std::string& out, int depth) {
        if (depth > kMaxDepth || cur().kind != TokenKind::Identifier) return false;
        std::string def;
        if (cur().is("USE")) {
            if (!next() || cur().kind != TokenKind::Identifier) return false;
            std::string type;
            if (const auto it = types_.find(std::string(cur().text)); it != types_.end()) {
                type = it->second;
            } else if (defined_) {  // defined outside this text, earlier in the output
                const auto d = defined_->find(cur().text);
                if (d != defined_->end()) type = d->second;
            }
            if (type.empty()) return false;  // type unknown
            out += "<" + type + " USE='";
            xml_escape(out, cur().text);
            out += "'";
            container_attribute(out, container, type);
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
            const std::string field(x3d::x3d_name(type, cur().text));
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
        container_attribute(out, container, type);
        out += attrs;
        if (kids.empty()) {
            out += "/>";
        } else {
            out += ">" + kids + "</" + type + ">";
        }
        return true;
    }

    // containerField only where it is not the node type's default (the node table's;
    // children for a type the table does not know). Metadata nodes always: their default
    // is `metadata` in X3D 3.x and `value` in 4.0, and the output says version 3.3.
    static void container_attribute(std::string& out, std::string_view container,
                                    std::string_view type) {
        if (container.empty()) return;
        if (container == default_container(type) && !type.starts_with("Metadata")) return;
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
        const x3d::FieldInfo* field_info = table_field(type, field);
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
            else if (field_info ? field_info->type == x3d::FieldType::MFString
                                : bracket || is_mf_string(field))
                v += std::string(t.text);  // keeps "..."
            else
                v += decode_string(t);
        }
        attrs += " " + field + "='";
        xml_escape(attrs, v);
        attrs += "'";
        return true;
    }

    ReadContext ctx_{"passthrough", {}, nullptr, nullptr};
    Tokenizer tok_;
    std::unordered_map<std::string, std::string> types_;  // DEF name -> node type (lookup only)
    const DefTypes* defined_;                             // see classic_to_xml
};

// ---- XML -> classic --------------------------------------------------------------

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

// An XML attribute value of a field of known type in classic syntax: SFString quoted,
// MFString as a list of its quoted strings, booleans in capitals, MF values bracketed.
// False if the value does not have the type's form (the node is then not converted).
bool typed_value_to_classic(x3d::FieldType type, std::string_view v, std::string& out) {
    using x3d::FieldType;
    const bool mf = x3d::is_mf(type);
    if (type == FieldType::SFString) {
        out += '"';
        classic_escape(out, v);
        out += '"';
        return true;
    }
    if (type == FieldType::MFString) {
        out += "[ ";
        if (v.find('"') != std::string_view::npos) {
            out += v;  // already "a" "b"
        } else if (!v.empty()) {
            out += '"';
            classic_escape(out, v);
            out += '"';
        }
        out += " ]";
        return true;
    }
    if (x3d::is_node(type)) return false;  // a node in an attribute: not X3D XML
    if (mf) out += "[ ";
    if (type == FieldType::SFBool || type == FieldType::MFBool) {
        std::size_t i = 0;
        bool any = false;
        while (i < v.size()) {
            while (i < v.size() && (std::isspace(static_cast<unsigned char>(v[i])) || v[i] == ','))
                ++i;
            const std::size_t b = i;
            while (i < v.size() && !std::isspace(static_cast<unsigned char>(v[i])) && v[i] != ',')
                ++i;
            const std::string_view w = v.substr(b, i - b);
            if (w.empty()) break;
            if (w != "true" && w != "false" && w != "TRUE" && w != "FALSE") return false;
            if (any) out += ' ';
            out += (w == "true" || w == "TRUE") ? "TRUE" : "FALSE";
            any = true;
        }
        if (!any && !mf) return false;
    } else {
        std::size_t count = 0;
        if (!is_number_list(v, count) || (count == 0 && !mf)) return false;
        for (const char c : v) out.push_back(c == ',' ? ' ' : c);
    }
    if (mf) out += " ]";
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
    const x3d::NodeInfo* info = x3d::find_node(type);
    for (pugi::xml_attribute a = e.first_attribute(); a; a = a.next_attribute()) {
        const std::string_view f = a.name();
        if (f == "DEF" || f == "USE" || f == "containerField" || f == "class" || f == "id" ||
            f == "style" || f.starts_with("xmlns") || f.find(':') != std::string_view::npos)
            continue;
        if (!valid_identifier(f)) return false;
        const std::string_view v = a.value();
        out += ' ';
        out += vrml97 ? x3d::vrml97_name(type, f) : f;
        out += ' ';
        std::size_t count = 0;
        const x3d::FieldInfo* fi = info ? x3d::find_field(*info, f) : nullptr;
        if (fi) {
            if (!typed_value_to_classic(fi->type, v, out)) return false;
        } else if (is_mf_string(f)) {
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
        // A Metadata node without containerField: `metadata` in X3D 3.x (4.0 says value, but
        // a MetadataSet's value list is where 4.0 files write it explicitly as well).
        if (!c.attribute("containerField") && std::string_view(c.name()).starts_with("Metadata"))
            container = "metadata";
        if (vrml97) container = std::string(x3d::vrml97_name(type, container));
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
        const x3d::FieldInfo* fi = info ? x3d::find_field(*info, field) : nullptr;
        const bool sf = (fi ? fi->type == x3d::FieldType::SFNode : is_sf_node_field(field)) &&
                        nodes.size() == 1;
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

std::optional<std::string> classic_to_xml(std::string_view text, const DefTypes* defined) {
    try {
        return ClassicToXml(text, defined).run();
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

// ---- X3D classic -> VRML97 ---------------------------------------------------------

namespace {

bool is_node_start(const Token& t) {
    return t.kind == TokenKind::Identifier && !t.is("TRUE") && !t.is("FALSE") && !t.is("NULL") &&
           !t.is("IS");
}

// One pass over classic text: the edits (cuts and renames) that make it VRML97. Any
// syntax it does not expect makes run() false, and the caller keeps the text.
class ToVrml97 {
public:
    ToVrml97(std::string_view text, Vrml97Filter& f) : text_(text), tok_(text, ctx_), f_(f) {}

    bool statements() {
        if (!next()) return false;
        while (cur().kind != TokenKind::End)
            if (!statement()) return false;
        return true;
    }

    bool fields(std::string_view type) {
        if (!next()) return false;
        const x3d::NodeInfo* info = f_.protos.count(type) ? nullptr : x3d::find_node(type);
        while (cur().kind != TokenKind::End)
            if (!body_element(type, info)) return false;
        return true;
    }

    std::string result() const {
        std::string out;
        std::size_t at = 0;
        for (const Edit& e : edits_) {
            if (e.begin < at) continue;  // never: edits come in order and do not overlap
            out.append(text_, at, e.begin - at);
            out += e.with;
            at = e.end;
        }
        out.append(text_, at, std::string_view::npos);
        return out;
    }

    /// Adds what this pass dropped and renamed to the filter (after a successful pass).
    void commit() {
        for (const auto& [what, n] : counted_) f_.dropped[what] += n;
        f_.dropped_defs.insert(dropped_defs_.begin(), dropped_defs_.end());
        f_.renamed += renamed_;
    }

private:
    enum class Outcome : std::uint8_t { Error, Kept, Dropped };
    struct Edit {
        std::size_t begin, end;
        std::string with;
    };

    const Token& cur() const { return tok_.current(); }
    bool next() { return static_cast<bool>(tok_.advance()); }
    bool is_dropped(const std::string& def) const {
        return dropped_defs_.count(def) || f_.dropped_defs.count(def);
    }
    bool identifier(std::string& into) {
        if (cur().kind != TokenKind::Identifier) return false;
        into = cur().text;
        return next();
    }
    void cut(std::size_t begin) {
        if (!dropping_) edits_.push_back({begin, tok_.previous_end(), {}});
    }
    void count(const std::string& what) {
        if (!dropping_) ++counted_[what];
    }

    bool statement() {
        if (cur().is("ROUTE")) return route();
        if (cur().is("PROTO")) return proto();
        if (cur().is("EXTERNPROTO")) return externproto();
        if (cur().is("IMPORT") || cur().is("EXPORT")) return import_export();
        const std::size_t begin = cur().offset;
        const Outcome o = node();
        if (o == Outcome::Dropped) cut(begin);
        return o != Outcome::Error;
    }

    Outcome node() {
        if (depth_ > kMaxDepth) return Outcome::Error;
        std::string name;
        if (cur().is("USE")) {
            if (!next() || !identifier(name)) return Outcome::Error;
            if (!is_dropped(name)) return Outcome::Kept;
            const auto t = f_.def_types.find(name);
            count("USE " + (t != f_.def_types.end() ? t->second : name));
            return Outcome::Dropped;
        }
        std::string def;
        if (cur().is("DEF") && (!next() || !identifier(def))) return Outcome::Error;
        std::string type;
        if (!identifier(type) || cur().kind != TokenKind::LBrace || !next()) return Outcome::Error;
        const x3d::NodeInfo* info = f_.protos.count(type) ? nullptr : x3d::find_node(type);
        if (!def.empty()) f_.def_types[def] = type;
        const bool drop = info && !info->vrml97;
        if (dropping_ && !def.empty()) dropped_defs_.insert(def);  // inside a dropped value
        if (drop) {
            if (!def.empty()) dropped_defs_.insert(def);
            count(type);
            ++dropping_;
        }
        ++depth_;
        bool ok = true;
        while (ok && cur().kind != TokenKind::RBrace) ok = body_element(type, info);
        --depth_;
        if (drop) --dropping_;
        if (!ok || !next()) return Outcome::Error;
        return drop ? Outcome::Dropped : Outcome::Kept;
    }

    static bool is_interface_keyword(const Token& t) {
        return t.is("field") || t.is("eventIn") || t.is("eventOut") || t.is("exposedField") ||
               t.is("inputOnly") || t.is("outputOnly") || t.is("initializeOnly") ||
               t.is("inputOutput");
    }

    bool body_element(std::string_view type, const x3d::NodeInfo* info) {
        if (cur().kind != TokenKind::Identifier) return false;
        if (cur().is("ROUTE") || cur().is("PROTO") || cur().is("EXTERNPROTO") ||
            cur().is("IMPORT") || cur().is("EXPORT"))
            return statement();
        if (is_interface_keyword(cur())) return declaration(true);  // Script, PROTO body
        const std::size_t begin = cur().offset;
        std::string name;
        if (!identifier(name)) return false;
        const x3d::FieldInfo* fi = info ? x3d::find_field(*info, name) : nullptr;
        bool keep = !info || (fi && fi->vrml97 != x3d::Access::None);
        if (info && !keep) {
            const std::string_view renamed = x3d::vrml97_name(type, name);
            const x3d::FieldInfo* r = renamed != name ? x3d::find_field(*info, renamed) : nullptr;
            if (r && r->vrml97 != x3d::Access::None) {
                if (!dropping_) {
                    edits_.push_back({begin, begin + name.size(), std::string(renamed)});
                    ++renamed_;
                }
                fi = r;
                keep = true;
            }
        }
        if (!keep) {
            count(std::string(type) + "." + name);
            ++dropping_;
            const Outcome o = value(fi ? &fi->type : nullptr);
            --dropping_;
            cut(begin);
            return o != Outcome::Error;
        }
        const Outcome o = value(fi ? &fi->type : nullptr);
        if (o == Outcome::Dropped) cut(begin);  // an SFNode whose node VRML97 lacks
        return o != Outcome::Error;
    }

    // A field value; Dropped when it is one node that is dropped.
    Outcome value(const x3d::FieldType* type) {
        if (cur().is("IS")) {
            std::string name;
            return next() && identifier(name) ? Outcome::Kept : Outcome::Error;
        }
        if (cur().is("NULL")) return next() ? Outcome::Kept : Outcome::Error;
        if (cur().kind == TokenKind::LBracket) {
            if (!next()) return Outcome::Error;
            while (cur().kind != TokenKind::RBracket) {
                if (is_node_start(cur()) && (!type || x3d::is_node(*type))) {
                    const std::size_t begin = cur().offset;
                    const Outcome o = node();
                    if (o == Outcome::Error) return o;
                    if (o == Outcome::Dropped) cut(begin);
                    continue;
                }
                if (cur().kind == TokenKind::End || cur().kind == TokenKind::LBrace ||
                    cur().kind == TokenKind::RBrace || !next())
                    return Outcome::Error;
            }
            return next() ? Outcome::Kept : Outcome::Error;
        }
        if (is_node_start(cur()) && (!type || x3d::is_node(*type))) return node();
        // SF or an unbracketed one-value MF: numbers, strings, TRUE/FALSE.
        bool any = false;
        while (cur().kind == TokenKind::Number || cur().kind == TokenKind::String ||
               cur().is("TRUE") || cur().is("FALSE")) {
            any = true;
            if (!next()) return Outcome::Error;
        }
        return any ? Outcome::Kept : Outcome::Error;
    }

    // `field SFNode name value`, `eventIn SFBool name [IS x]` (values only where allowed).
    bool declaration(bool with_value) {
        const bool has_value = cur().is("field") || cur().is("exposedField") ||
                               cur().is("initializeOnly") || cur().is("inputOutput");
        std::string type_name, name;
        if (!next() || !identifier(type_name) || !identifier(name)) return false;
        if (!with_value) return true;
        if (cur().is("IS")) return value(nullptr) != Outcome::Error;
        if (!has_value) return true;
        x3d::FieldType t{};
        const bool known = x3d::parse_type(type_name, t);
        return value(known ? &t : nullptr) != Outcome::Error;
    }

    bool proto() {
        std::string name;
        if (!next() || !identifier(name)) return false;
        f_.protos.insert(name);
        if (cur().kind != TokenKind::LBracket || !next()) return false;
        while (cur().kind != TokenKind::RBracket)
            if (!is_interface_keyword(cur()) || !declaration(true)) return false;
        if (!next() || cur().kind != TokenKind::LBrace || !next()) return false;
        ++depth_;
        while (cur().kind != TokenKind::RBrace) {
            if (cur().kind == TokenKind::End || !statement()) return false;
        }
        --depth_;
        return next();
    }

    bool externproto() {
        std::string name;
        if (!next() || !identifier(name)) return false;
        f_.protos.insert(name);
        if (cur().kind != TokenKind::LBracket || !next()) return false;
        while (cur().kind != TokenKind::RBracket)
            if (!is_interface_keyword(cur()) || !declaration(false)) return false;
        if (!next()) return false;
        return value(nullptr) != Outcome::Error;  // the URL list
    }

    bool import_export() {  // X3D only: IMPORT a.b [AS c], EXPORT a [AS b]
        const std::size_t begin = cur().offset;
        const std::string kind = cur().text;
        std::string a, b;
        if (!next() || !identifier(a)) return false;
        if (kind == "IMPORT" && (cur().kind != TokenKind::Period || !next() || !identifier(b)))
            return false;
        if (cur().is("AS") && (!next() || !identifier(b))) return false;
        count(kind);
        cut(begin);
        return true;
    }

    // The ROUTE is dropped when it names a dropped node, or an event VRML97's node lacks.
    bool route() {
        const std::size_t begin = cur().offset;
        std::string node[2], event[2];
        if (!next()) return false;
        for (int side = 0; side < 2; ++side) {
            if (!identifier(node[side]) || cur().kind != TokenKind::Period || !next() ||
                !identifier(event[side]))
                return false;
            if (side == 0 && (!cur().is("TO") || !next())) return false;
        }
        for (int side = 0; side < 2; ++side) {
            const auto t = f_.def_types.find(node[side]);
            const std::string type = t != f_.def_types.end() ? t->second : std::string();
            bool drop = is_dropped(node[side]);
            // A Script's (and a shader's) events are its own declarations, not the table's.
            const bool declares =
                type == "Script" || type.ends_with("Shader") || type == "ShaderProgram";
            if (!drop && !type.empty() && !declares && !f_.protos.count(type)) {
                const x3d::NodeInfo* info = x3d::find_node(type);
                drop = info && !x3d::find_event(*info, event[side], true);
            }
            if (drop) {
                count("ROUTE " + (type.empty() ? node[side] : type) + "." + event[side]);
                cut(begin);
                return true;
            }
        }
        return true;
    }

    std::string_view text_;
    ReadContext ctx_{"vrml97", {}, nullptr, nullptr};
    Tokenizer tok_;
    Vrml97Filter& f_;
    std::vector<Edit> edits_;
    std::map<std::string, std::size_t> counted_;
    std::set<std::string> dropped_defs_;
    std::size_t renamed_ = 0;
    int dropping_ = 0;  // inside something dropped: no edits, no counts, DEFs noted as dropped
    int depth_ = 0;
};

}  // namespace

std::string Vrml97Filter::summary() const {
    std::size_t total = 0;
    for (const auto& [what, n] : dropped) total += n;
    if (!total) return {};
    std::vector<std::pair<std::string, std::size_t>> list(dropped.begin(), dropped.end());
    std::stable_sort(list.begin(), list.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    std::string names;
    constexpr std::size_t kNamed = 24;
    for (std::size_t i = 0; i < list.size() && i < kNamed; ++i)
        names += (i ? ", " : "") + list[i].first + " (" + std::to_string(list[i].second) + ")";
    if (list.size() > kNamed) names += ", and " + std::to_string(list.size() - kNamed) + " more";
    return std::to_string(total) +
           (total == 1 ? " X3D node, field or ROUTE has no VRML97 form; dropped: "
                       : " X3D nodes, fields and ROUTEs have no VRML97 form; dropped: ") +
           names;
}

void note_protos(std::string_view text, Vrml97Filter& filter) {
    if (text.find("PROTO") == std::string_view::npos) return;
    try {
        const ReadContext ctx{"protos", {}, nullptr, nullptr};
        Tokenizer tok(text, ctx);
        bool after = false;
        while (tok.advance() && tok.current().kind != TokenKind::End) {
            const Token& t = tok.current();
            if (after && t.kind == TokenKind::Identifier) filter.protos.insert(t.text);
            after = t.is("PROTO") || t.is("EXTERNPROTO");
        }
    } catch (const std::exception&) {
    }
}

std::string vrml97_filter(std::string_view text, Vrml97Filter& filter) {
    try {
        ToVrml97 pass(text, filter);
        if (!pass.statements()) return std::string(text);
        pass.commit();  // counts only what a successful pass drops
        return pass.result();
    } catch (const std::exception&) {
        return std::string(text);
    }
}

std::string vrml97_filter_fields(std::string_view type, std::string_view fields,
                                 Vrml97Filter& filter) {
    try {
        ToVrml97 pass(fields, filter);
        if (!pass.fields(type)) return std::string(fields);
        pass.commit();
        return pass.result();
    } catch (const std::exception&) {
        return std::string(fields);
    }
}

}  // namespace meshpost::detail
