// SPDX-License-Identifier: Apache-2.0
// VRML97, X3D classic and X3D XML writers. The scene is re-emitted with its
// hierarchy, DEF names (DEF/USE for shared shapes, nodes, materials, textures),
// Transforms, an Appearance and a Material on every Shape (a shape without a
// Material is drawn unlit, as a flat silhouette), `ccw TRUE`, the input's solid
// and creaseAngle, and the attribute bindings as index fields and per-vertex
// flags. Numbers are printed with std::to_chars shortest round trip.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

#include "core/math.h"
#include "core/result_guard.h"
#include "core/scene_graph.h"
#include "io/bytes/output_sink.h"
#include "io/formats.h"
#include "io/x3d/ifs_builder.h"
#include "io/x3d/kept_names.h"
#include "io/x3d/vrml_passthrough.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace {

constexpr std::uint32_t kMaxWriteDepth = 1024;

bool is_classic_verbatim(Format f) { return f == Format::Vrml || f == Format::X3dv; }

// A valid VRML/X3D identifier from any name (glTF names may hold spaces, dots...).
std::string vrml_name(std::string_view in) {
    std::string out;
    out.reserve(in.size());
    for (const char ch : in) {
        const unsigned char c = static_cast<unsigned char>(ch);
        const bool bad = c <= 0x20 || c == '"' || c == '#' || c == '\'' || c == ',' || c == '.' ||
                         c == '[' || c == '\\' || c == ']' || c == '{' || c == '}' || c == 0x7f ||
                         c == '&' || c == '<' || c == '>';
        out.push_back(bad ? '_' : ch);
    }
    if (!out.empty()) {
        const char c = out[0];
        if ((c >= '0' && c <= '9') || c == '+' || c == '-') out.insert(out.begin(), '_');
    }
    static const std::unordered_set<std::string_view> kReserved = {
        "DEF",         "USE",          "NULL",      "TRUE",       "FALSE",          "PROTO",
        "EXTERNPROTO", "ROUTE",        "TO",        "IS",         "eventIn",        "eventOut",
        "field",       "exposedField", "inputOnly", "outputOnly", "initializeOnly", "inputOutput",
        "IMPORT",      "EXPORT",       "AS",        "PROFILE",    "COMPONENT",      "META",
        "UNIT"};
    if (kReserved.count(out)) out.insert(out.begin(), '_');
    return out;
}

bool is_identity_rotation(const std::array<double, 4>& q) {
    return q[0] == 0 && q[1] == 0 && q[2] == 0;
}

// three.js's VRMLLoader fails on a Background with groundColor but no groundAngle
// (ECOSYSTEM.md 4), which VRML97 allows for one colour. Add the angles: one colour
// becomes the same colour twice with groundAngle [ pi/2 ], n colours get n-1 evenly
// spaced angles. Returns the text unchanged if nothing needs doing.
std::string fix_background(const std::string& text, bool& changed) {
    changed = false;
    const ReadContext ctx{"verbatim", {}, nullptr, nullptr};
    Tokenizer tok(text, ctx);
    int depth = 0;
    bool has_angle = false;
    std::size_t color_begin = 0, color_end = 0;
    std::vector<std::string> numbers;
    bool found = false;
    while (tok.advance() && tok.current().kind != TokenKind::End) {
        const Token t = tok.current();
        if (t.kind == TokenKind::LBrace || t.kind == TokenKind::LBracket)
            ++depth;
        else if (t.kind == TokenKind::RBrace || t.kind == TokenKind::RBracket)
            --depth;
        else if (depth == 1 && t.is("groundAngle"))
            has_angle = true;
        else if (depth == 1 && t.is("groundColor") && !found) {
            found = true;
            color_begin = t.offset;
            if (!tok.advance()) return text;
            if (tok.current().kind == TokenKind::LBracket) {
                while (tok.advance() && tok.current().kind == TokenKind::Number)
                    numbers.emplace_back(tok.current().text);
                if (tok.current().kind != TokenKind::RBracket) return text;
                color_end = tok.current().end();
            } else {
                for (int k = 0; k < 3 && tok.current().kind == TokenKind::Number; ++k) {
                    numbers.emplace_back(tok.current().text);
                    color_end = tok.current().end();
                    if (k < 2 && !tok.advance()) return text;
                }
            }
        }
    }
    const std::size_t colors = numbers.size() / 3;
    if (!found || has_angle || colors == 0 || numbers.size() % 3 != 0) return text;
    std::string field = "groundColor [ ";
    for (std::size_t i = 0; i < numbers.size(); ++i)
        field += numbers[i] + ((i % 3 == 2) ? ", " : " ");
    std::string angles = "groundAngle [ ";
    if (colors == 1) {
        field += numbers[0] + " " + numbers[1] + " " + numbers[2] + " ";
        angles += "1.5707964 ";
    } else {
        for (std::size_t k = 1; k < colors; ++k) {
            char buf[32];
            const auto r = std::to_chars(
                buf, buf + sizeof buf, float(1.5707963267948966 * double(k) / double(colors - 1)));
            angles.append(buf, r.ptr);
            angles += ' ';
        }
    }
    field += "] " + angles + "]";
    changed = true;
    return text.substr(0, color_begin) + field + text.substr(color_end);
}

// VRML97 and X3D classic name the interface declarations of PROTO, EXTERNPROTO and
// Script differently; everything else a passthrough node holds is left alone.
std::string convert_interface_keywords(const std::string& text, bool to_x3d) {
    static const std::pair<std::string_view, std::string_view> kMap[] = {
        {"eventIn", "inputOnly"},
        {"eventOut", "outputOnly"},
        {"field", "initializeOnly"},
        {"exposedField", "inputOutput"},
    };
    const ReadContext ctx{"verbatim", {}, nullptr, nullptr};
    Tokenizer tok(text, ctx);
    std::string out;
    std::size_t copied = 0;
    while (tok.advance() && tok.current().kind != TokenKind::End) {
        const Token& t = tok.current();
        if (t.kind != TokenKind::Identifier) continue;
        for (const auto& [vrml, x3d] : kMap) {
            if (t.text != (to_x3d ? vrml : x3d)) continue;
            out.append(text, copied, t.offset - copied);
            out.append(to_x3d ? x3d : vrml);
            copied = t.end();
            break;
        }
    }
    out.append(text, copied, std::string::npos);
    return out;
}

// A passthrough Shape (Box, Text, ...) without a Material is drawn unlit, as a
// flat silhouette (ECOSYSTEM.md 4): give it `appearance Appearance { material
// Material { } }`, or a Material inside its Appearance.
std::string add_default_material(const std::string& text, bool& changed) {
    changed = false;
    const ReadContext ctx{"verbatim", {}, nullptr, nullptr};
    Tokenizer tok(text, ctx);
    int depth = 0;
    std::size_t shape_open = std::string::npos, appearance_open = std::string::npos;
    bool has_appearance = false, has_material = false, appearance_node = false;
    int after_appearance = 0;  // tokens since `appearance` at depth 1
    while (tok.advance() && tok.current().kind != TokenKind::End) {
        const Token t = tok.current();
        if (after_appearance == 1) {
            after_appearance = 0;
            appearance_node = t.is("Appearance");
            if (!appearance_node) return text;  // USE, DEF or NULL: leave it alone
            if (!tok.advance() || tok.current().kind != TokenKind::LBrace) return text;
            appearance_open = tok.current().end();
            ++depth;
            continue;
        }
        if (t.kind == TokenKind::LBrace || t.kind == TokenKind::LBracket) {
            if (++depth == 1 && shape_open == std::string::npos) shape_open = t.end();
        } else if (t.kind == TokenKind::RBrace || t.kind == TokenKind::RBracket) {
            --depth;
        } else if (depth == 1 && t.is("appearance")) {
            has_appearance = true;
            after_appearance = 1;
        } else if (depth == 2 && appearance_open != std::string::npos && t.is("material")) {
            has_material = true;
        }
    }
    if (shape_open == std::string::npos) return text;  // USE
    if (!has_appearance) {
        changed = true;
        return text.substr(0, shape_open) + " appearance Appearance { material Material { } }" +
               text.substr(shape_open);
    }
    if (appearance_node && !has_material && appearance_open != std::string::npos) {
        changed = true;
        return text.substr(0, appearance_open) + " material Material { }" +
               text.substr(appearance_open);
    }
    return text;
}

// The field names of kept extra fields, in order, each once: classic `name value ...`
// (the identifiers outside brackets, braces and strings that are no value: not TRUE,
// FALSE, NULL, not a DEF/USE/IS operand, not a node type before its `{`) or XML
// `name='value'`. A warning names these, never the raw text.
std::vector<std::string> field_names(std::string_view text, Format syntax) {
    std::vector<std::string> names;
    const bool xml = syntax == Format::X3d;
    int depth = 0;
    std::string_view prev;
    for (std::size_t i = 0; i < text.size();) {
        const char c = text[i];
        if (c == '"' || (xml && c == '\'')) {
            for (++i; i < text.size() && text[i] != c; ++i)
                if (!xml && text[i] == '\\') ++i;
            ++i;
            prev = {};
            continue;
        }
        if (!xml && c == '#') {
            i = std::min(text.size(), text.find('\n', i));
            continue;
        }
        if (c == '[' || c == '{' || (xml && c == '<')) ++depth;
        if (c == ']' || c == '}' || (xml && c == '>')) --depth;
        const unsigned char u = static_cast<unsigned char>(c);
        if (!std::isalpha(u) && c != '_') {
            ++i;
            continue;
        }
        std::size_t e = i;
        while (e < text.size() &&
               (std::isalnum(static_cast<unsigned char>(text[e])) || text[e] == '_' ||
                text[e] == '-' || text[e] == ':' || (!xml && text[e] == '.')))
            ++e;
        const std::string_view word = text.substr(i, e - i);
        std::size_t next = e;
        while (next < text.size() && std::isspace(static_cast<unsigned char>(text[next]))) ++next;
        const char after = next < text.size() ? text[next] : '\0';
        bool field = depth == 0;
        if (xml)
            field = field && after == '=';
        else
            field = field && word != "TRUE" && word != "FALSE" && word != "NULL" && word != "USE" &&
                    word != "DEF" && word != "IS" && prev != "USE" && prev != "DEF" &&
                    prev != "IS" && after != '{';
        if (field && std::find(names.begin(), names.end(), word) == names.end())
            names.emplace_back(word);
        if (depth == 0) prev = word;
        i = e;
    }
    return names;
}

class Writer {
public:
    Writer(const Scene& scene, Format format, const WriteOptions& options, Diagnostics& diagnostics,
           OutputSink& out)
        : scene_(scene),
          format_(format),
          xml_(format == Format::X3d),
          x3d_(format != Format::Vrml),
          options_(options),
          diagnostics_(diagnostics),
          out_(out) {}

    Status run() {
        count_references();
        header();
        const std::vector<std::uint32_t> roots = scene_.roots;
        // Shapes no node reaches are written once at the top level (the Scene policy).
        loose_shapes_ = detail::unplaced_shapes(scene_);
        if (roots.empty() && !loose_shapes_.empty())
            loss("the scene has shapes but no nodes; each shape is written at the top level");
        else if (!loose_shapes_.empty())
            diagnostics_.push_back(
                {Diagnostic::Kind::Note,
                 std::to_string(loose_shapes_.size()) +
                     (loose_shapes_.size() == 1 ? " shape no node reaches is"
                                                : " shapes no node reaches are") +
                     " written at the top level",
                 {}});
        for (const std::uint32_t r : roots) MESHPOST_TRY(node(r, 0));
        for (const std::uint32_t s : loose_shapes_) shape(s, 0);
        write_deferred_routes();
        footer();
        if (const std::string dropped = vrml97_.summary(); !dropped.empty()) loss(dropped);
        for (const auto& [type, lost] : lost_fields_) {
            const bool one = lost.fields.size() == 1;
            std::string names;
            for (const std::string& f : lost.fields) names += (names.empty() ? "" : ", ") + f;
            std::string m = lost.count == 1
                                ? type + (lost.first_name.empty() ? "" : " " + lost.first_name)
                                : std::to_string(lost.count) + " " + type + " nodes";
            m += std::string(one ? ": field " : ": fields ") + names + " cannot be written as " +
                 to_string(format_) + "; dropped";
            if (lost.count > 1 && lost.first.line != 0) m += " (the first here)";
            diagnostics_.push_back(Diagnostic{Diagnostic::Kind::Loss, std::move(m), lost.first});
        }
        return Ok{};
    }

private:
    // ---- output primitives ----------------------------------------------------
    void put(std::string_view s) { out_.append(s); }
    void put(float v) { out_.number(v); }  // std::to_chars, into the sink's buffer
    void put_double(double v) { out_.number(v); }
    void put_int(std::int64_t v) { out_.number(v); }
    void indent(std::uint32_t depth) { out_.append(2 * std::min<std::uint32_t>(depth, 64), ' '); }
    void loss(std::string message, const Verbatim* from = nullptr) {
        // The place in the input where the text that is lost came from (the file
        // is named by the caller, which knows the input).
        SourceLocation at;
        if (from) {
            at.line = from->line;
            at.column = from->column;
        }
        diagnostics_.push_back(Diagnostic{Diagnostic::Kind::Loss, std::move(message), at});
    }
    void put_bool(bool b) { put(xml_ ? (b ? "true" : "false") : (b ? "TRUE" : "FALSE")); }

    void put_escaped_string(std::string_view s) {  // classic SFString body
        for (const char c : s) {
            if (c == '"' || c == '\\') out_.push_back('\\');
            out_.push_back(c);
        }
    }
    void put_xml_escaped(std::string_view s) {
        for (const char c : s) {
            switch (c) {
                case '&':
                    put("&amp;");
                    break;
                case '<':
                    put("&lt;");
                    break;
                case '>':
                    put("&gt;");
                    break;
                case '"':
                    put("&quot;");
                    break;
                case '\'':
                    put("&apos;");
                    break;
                default:
                    out_.push_back(c);
            }
        }
    }

    // Opens a node: classic `DEF n Type {`, XML `<Type DEF='n'`. `field` is the
    // classic field name (or "" in a children list) and the XML containerField.
    void open_node(std::string_view type, const std::string& def, std::uint32_t depth,
                   std::string_view field = {}) {
        indent(depth);
        if (!def.empty()) {
            written_types_[def] = std::string(type);
            names_.reserved.insert(def);
            names_.defined.insert(def);
        }
        if (xml_) {
            put("<");
            put(type);
            if (!def.empty()) {
                put(" DEF='");
                put_xml_escaped(def);
                put("'");
            }
            put_pending_container();
            (void)field;
            return;
        }
        if (!field.empty()) {
            put(field);
            put(" ");
        }
        if (!def.empty()) {
            put("DEF ");
            put(def);
            put(" ");
        }
        put(type);
        put(" {\n");
    }
    // XML: ends the attribute list of an element that has child elements.
    // containerField of the next element, when its parent's field is not the default
    // (an HAnimJoint in an HAnimHumanoid's skeleton).
    void put_pending_container() {
        if (pending_container_.empty()) return;
        put(" containerField='");
        put(pending_container_);
        put("'");
        pending_container_.clear();
    }
    void begin_content() {
        if (xml_) put(">\n");
    }
    void close_node(std::string_view type, std::uint32_t depth, bool has_content) {
        if (xml_) {
            if (has_content) {
                indent(depth);
                put("</");
                put(type);
                put(">\n");
            } else {
                put("/>\n");
            }
            return;
        }
        indent(depth);
        put("}\n");
    }
    void use_node(std::string_view type, const std::string& name, std::uint32_t depth,
                  std::string_view field = {}) {
        indent(depth);
        if (xml_) {
            put("<");
            put(type);
            put(" USE='");
            put_xml_escaped(name);
            put("'");
            put_pending_container();
            put("/>\n");
            return;
        }
        if (!field.empty()) {
            put(field);
            put(" ");
        }
        put("USE ");
        put(name);
        put("\n");
    }

    // A scalar/vector field: classic `name v v v`, XML ` name='v v v'`.
    template <class F>
    void field(std::string_view name, std::uint32_t depth, F&& value) {
        if (xml_) {
            put(" ");
            put(name);
            put("='");
            value();
            put("'");
            return;
        }
        indent(depth);
        put(name);
        put(" ");
        value();
        put("\n");
    }
    void field_doubles(std::string_view name, std::uint32_t depth, const double* v, std::size_t n) {
        field(name, depth, [&] {
            for (std::size_t i = 0; i < n; ++i) {
                if (i) put(" ");
                put_double(v[i]);
            }
        });
    }
    void field_floats(std::string_view name, std::uint32_t depth, const float* v, std::size_t n) {
        field(name, depth, [&] {
            for (std::size_t i = 0; i < n; ++i) {
                if (i) put(" ");
                put(v[i]);
            }
        });
    }

    // An MF field of numbers. Classic: `name [\n a b c,\n ... ]`.
    template <class F>
    void mf_field(std::string_view name, std::uint32_t depth, std::size_t rows, F&& row) {
        if (xml_) {
            put(" ");
            put(name);
            put("='");
            for (std::size_t r = 0; r < rows; ++r) {
                if (r) put(", ");
                row(r);
            }
            put("'");
            return;
        }
        indent(depth);
        put(name);
        put(" [\n");
        for (std::size_t r = 0; r < rows; ++r) {
            indent(depth + 1);
            row(r);
            put(r + 1 < rows ? ",\n" : "\n");
        }
        indent(depth);
        put("]\n");
    }
    void mf_values(std::string_view name, std::uint32_t depth, const std::vector<float>& values,
                   std::size_t components, std::size_t take = 0) {
        const std::size_t rows = values.size() / components;
        take = take ? take : components;
        mf_field(name, depth, rows, [&](std::size_t r) {
            for (std::size_t k = 0; k < take; ++k) {
                if (k) put(" ");
                put(values[r * components + k]);
            }
        });
    }
    // One index list per face, each ended by -1.
    void mf_face_indices(std::string_view name, std::uint32_t depth,
                         const std::vector<std::uint32_t>& idx, std::size_t per_face) {
        const std::size_t rows = per_face ? idx.size() / per_face : 0;
        if (xml_) {
            put(" ");
            put(name);
            put("='");
            for (std::size_t r = 0; r < rows; ++r) {
                if (r) put(" ");
                for (std::size_t k = 0; k < per_face; ++k) {
                    put_int(idx[r * per_face + k]);
                    put(" ");
                }
                put("-1");
            }
            put("'");
            return;
        }
        indent(depth);
        put(name);
        put(" [\n");
        for (std::size_t r = 0; r < rows; ++r) {
            indent(depth + 1);
            for (std::size_t k = 0; k < per_face; ++k) {
                put_int(idx[r * per_face + k]);
                put(" ");
            }
            put("-1\n");
        }
        indent(depth);
        put("]\n");
    }
    // Index list without separators (per-face colorIndex / normalIndex).
    void mf_plain_indices(std::string_view name, std::uint32_t depth,
                          const std::vector<std::uint32_t>& idx) {
        if (xml_) {
            put(" ");
            put(name);
            put("='");
        } else {
            indent(depth);
            put(name);
            put(" [\n");
            indent(depth + 1);
        }
        for (std::size_t i = 0; i < idx.size(); ++i) {
            if (i) put((!xml_ && i % 16 == 0) ? "\n" : " ");
            if (!xml_ && i && i % 16 == 0) indent(depth + 1);
            put_int(idx[i]);
        }
        if (xml_) {
            put("'");
        } else {
            put("\n");
            indent(depth);
            put("]\n");
        }
    }

    // ---- structure ----------------------------------------------------------
    static bool is_header_statement(std::string_view kind) {
        return kind == "PROFILE" || kind == "COMPONENT" || kind == "META" || kind == "UNIT";
    }

    // The input's PROFILE, COMPONENT, UNIT and META statements (top-level verbatim nodes),
    // in the output's encoding: classic lines, or <head> elements. VRML97 has none of
    // them: one loss names what is dropped.
    std::string input_profile() const {
        for (const std::uint32_t r : scene_.roots) {
            if (r >= scene_.nodes.size()) continue;
            const Node& n = scene_.nodes[r];
            if (!n.verbatim || type_name(n) != "PROFILE") continue;
            std::string_view t = n.verbatim->text;
            if (t.starts_with("PROFILE")) t.remove_prefix(7);
            while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
            std::string name;
            for (const char c : t) {
                if (!std::isalnum(static_cast<unsigned char>(c))) break;
                name += c;
            }
            if (!name.empty()) return name;
        }
        return {};
    }

    // Whether a kept META says `content` already (the XML title/description).
    bool has_meta_with(const std::string& content) const {
        for (const std::uint32_t r : scene_.roots) {
            if (r >= scene_.nodes.size()) continue;
            const Node& n = scene_.nodes[r];
            if (n.verbatim && type_name(n) == "META" &&
                n.verbatim->text.find(content) != std::string::npos)
                return true;
        }
        return false;
    }

    void header_statements() {
        std::string dropped;
        for (const std::uint32_t r : scene_.roots) {
            if (r >= scene_.nodes.size()) continue;
            const Node& n = scene_.nodes[r];
            const std::string kind(type_name(n));
            if (!n.verbatim || !is_header_statement(kind) || kind == "PROFILE") continue;
            const Verbatim& v = *n.verbatim;
            if (!x3d_ && kind == "META") {
                // VRML97 has no META: it stays a comment line of the header.
                const auto c = v.syntax == Format::X3d ? xml_to_classic(v.text, false)
                                                       : std::optional<std::string>(v.text);
                put("# ");
                put_comment(c ? *c : v.text);
                put("\n");
                continue;
            }
            if (!x3d_) {
                if (dropped.find(kind) == std::string::npos)
                    dropped += (dropped.empty() ? "" : ", ") + kind;
                continue;
            }
            const bool same = xml_ ? v.syntax == Format::X3d : is_classic_verbatim(v.syntax);
            std::optional<std::string> text;
            if (same)
                text = v.text;
            else if (xml_)
                text = classic_to_xml(v.text);
            else
                text = xml_to_classic(v.text, false);
            if (!text) {
                loss(kind + " '" + v.text.substr(0, 60) + "' cannot be written as " +
                         to_string(format_) + "; dropped",
                     &v);
                continue;
            }
            put(*text);
            put("\n");
        }
        if (!dropped.empty())
            loss("X3D header statements (" + dropped +
                 ") have no VRML97 form; dropped (a UNIT changes what the numbers mean)");
    }

    void header() {
        bool verbatim = false;
        for (const Node& n : scene_.nodes)
            if (n.verbatim) verbatim = true;
        const std::string kept = input_profile();
        const std::string profile = !kept.empty() ? kept : verbatim ? "Immersive" : "Interchange";
        if (xml_) {
            put("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
            put("<X3D profile='");
            put(profile);
            put("' version='3.3'>\n<head>\n");
            header_statements();
            put("<meta name='generator' content='");
            put_xml_escaped(options_.generator);
            put("'/>\n");
            if (!scene_.header_comment.empty() && !has_meta_with(scene_.header_comment)) {
                put("<meta name='description' content='");
                put_xml_escaped(scene_.header_comment);
                put("'/>\n");
            }
            put("</head>\n<Scene>\n");
            return;
        }
        put(x3d_ ? "#X3D V3.3 utf8\n" : "#VRML V2.0 utf8\n");
        put("# written by ");
        put_comment(options_.generator);
        put("\n");
        if (!scene_.header_comment.empty()) {
            put("# ");
            put_comment(scene_.header_comment);
            put("\n");
        }
        if (x3d_) {
            put("PROFILE ");
            put(profile);
            put("\n");
        }
        header_statements();
        put("\n");
    }
    void put_comment(std::string_view s) {
        for (const char c : s) out_.push_back(c == '\n' || c == '\r' ? ' ' : c);
    }
    void footer() {
        if (xml_) put("</Scene>\n</X3D>\n");
    }

    void count_references() {
        node_refs_.assign(scene_.nodes.size(), 0);
        shape_refs_.assign(scene_.shapes.size(), 0);
        material_refs_.assign(scene_.materials.size(), 0);
        for (const std::uint32_t r : scene_.roots)
            if (r < node_refs_.size()) ++node_refs_[r];
        for (const Node& n : scene_.nodes) {
            for (const std::uint32_t c : n.children)
                if (c < node_refs_.size()) ++node_refs_[c];
            for (const std::uint32_t s : n.shapes)
                if (s < shape_refs_.size()) ++shape_refs_[s];
        }
        for (const Shape& s : scene_.shapes)
            if (s.material >= 0 && static_cast<std::size_t>(s.material) < material_refs_.size())
                ++material_refs_[static_cast<std::size_t>(s.material)];
        // Names that kept text DEFs: the writer's own DEFs must not repeat them.
        for (const Node& n : scene_.nodes) {
            if (!x3d_ && n.verbatim && is_classic_verbatim(n.verbatim->syntax))
                note_protos(n.verbatim->text, vrml97_);
            if (n.verbatim) note_kept_defs(n.verbatim->text, names_.reserved);
            if (n.extra_fields) note_kept_defs(n.extra_fields->text, names_.reserved);
        }
        node_names_.assign(scene_.nodes.size(), {});
        shape_names_.assign(scene_.shapes.size(), {});
        material_names_.assign(scene_.materials.size(), {});
        texture_names_.assign(scene_.textures.size(), {});
        node_emitted_.assign(scene_.nodes.size(), false);
        shape_emitted_.assign(scene_.shapes.size(), false);
        material_emitted_.assign(scene_.materials.size(), false);
        texture_emitted_.assign(scene_.textures.size(), false);
    }

    // Kept text, in the output's syntax, as it is written: its DEFs unique (a name the output
    // already defines is renamed), its USEs and ROUTEs naming the nodes as this output does,
    // and its ROUTEs to nodes the output does not define (yet) cut: retried at the end.
    std::string keep(std::string_view text, const Verbatim* from) {
        note_def_types(text);
        KeptText k = rewrite_kept_names(text, xml_, names_);
        for (std::string& r : k.unresolved) deferred_routes_.push_back({std::move(r), at(from)});
        for (std::string& r : k.dropped) dropped_route(std::move(r), at(from));
        if (k.text != text) note_def_types(k.text);
        return std::move(k.text);
    }
    static SourceLocation at(const Verbatim* from) {
        SourceLocation l;
        if (from) {
            l.line = from->line;
            l.column = from->column;
        }
        return l;
    }
    void dropped_route(std::string route, const SourceLocation& where) {
        if (dropped_routes_++ == 0) first_dropped_route_ = where;
        if (dropped_route_names_.size() < 3) dropped_route_names_.push_back(std::move(route));
    }

    // The ROUTEs that named a node not yet written where they stood: written at the end of
    // the scene if the output now defines both nodes, else dropped with one loss that
    // counts them and places the first.
    void write_deferred_routes() {
        for (const auto& [text, where] : deferred_routes_) {
            const KeptText k = rewrite_kept_names(text, xml_, names_);
            if (!k.unresolved.empty()) {
                dropped_route(describe_route(text, xml_), where);
                continue;
            }
            put(k.text);
            put("\n");
        }
        if (!dropped_routes_) return;
        std::string m = dropped_routes_ == 1
                            ? std::string("a ROUTE names a node")
                            : std::to_string(dropped_routes_) + " ROUTEs name nodes";
        m += std::string(" that this ") + to_string(format_) +
             " output does not define (dropped, not convertible, or not in the input): ";
        for (std::size_t i = 0; i < dropped_route_names_.size(); ++i)
            m += (i ? ", " : "") + dropped_route_names_[i];
        if (dropped_routes_ > dropped_route_names_.size()) m += ", ...";
        m += "; dropped";
        if (dropped_routes_ > 1 && first_dropped_route_.line != 0) m += " (the first here)";
        diagnostics_.push_back(
            Diagnostic{Diagnostic::Kind::Loss, std::move(m), first_dropped_route_});
    }

    // The node types kept text DEFs (classic `DEF n Type`, XML `<Type ... DEF='n'`): a
    // later kept node's USE of one converts to XML with that element name.
    void note_def_types(std::string_view text) {
        auto word_at = [&](std::size_t p) {
            while (p < text.size() && std::isspace(static_cast<unsigned char>(text[p]))) ++p;
            std::size_t e = p;
            while (e < text.size() && !std::isspace(static_cast<unsigned char>(text[e])) &&
                   text[e] != '{' && text[e] != '}' && text[e] != '[' && text[e] != ']' &&
                   text[e] != '\'' && text[e] != '"' && text[e] != '/' && text[e] != '>')
                ++e;
            return std::pair{std::string(text.substr(p, e - p)), e};
        };
        for (std::size_t i = text.find("DEF"); i != std::string_view::npos;
             i = text.find("DEF", i + 3)) {
            if (i > 0 && !std::isspace(static_cast<unsigned char>(text[i - 1]))) continue;
            if (xml_) {
                std::size_t p = i + 3;
                while (p < text.size() && (text[p] == ' ' || text[p] == '=')) ++p;
                if (p >= text.size() || (text[p] != '\'' && text[p] != '"')) continue;
                const std::size_t e = text.find(text[p], p + 1);
                const std::size_t lt = text.rfind('<', i);
                if (e == std::string_view::npos || lt == std::string_view::npos) continue;
                const std::string type = word_at(lt + 1).first;
                if (!type.empty())
                    written_types_[std::string(text.substr(p + 1, e - p - 1))] = type;
            } else {
                const auto [name, end] = word_at(i + 3);
                const std::string type = word_at(end).first;
                if (!name.empty() && !type.empty()) written_types_[name] = type;
            }
        }
    }

    // A DEF name, unique in this file (DEF is an XML ID in X3D; a VRML reader warns of a
    // name defined again). An unnamed thing gets one only when shared (it is USE'd). The
    // input's name is kept when nothing before took it; a collision (an OBJ object names
    // both the Transform and its Shape) becomes `name_<kind>`, then `name_<kind>_2`, ...
    std::string def_name(const std::string& name, bool shared, const char* prefix,
                         std::size_t index) {
        const std::string input = vrml_name(name);
        std::string n = input;
        if (n.empty() && shared) n = std::string("meshpost_") + prefix + std::to_string(index);
        if (n.empty()) return n;
        if (names_.reserved.count(n)) {
            const std::string base = (input.empty() ? n : input) + "_" + prefix;
            n = base;
            for (int k = 2; names_.reserved.count(n); ++k) n = base + "_" + std::to_string(k);
        }
        names_.reserved.insert(n);
        note_written(name, n);
        return n;
    }

    // The input's ROUTEs after this point mean this node by its input name (the readers
    // bind a DEF when its node ends, so a Transform's DEF outlasts its Shape's).
    void note_written(const std::string& name, const std::string& written) {
        const std::string input = vrml_name(name);
        if (!input.empty() && !written.empty()) names_.current[input] = written;
    }

    // The graph is check_graph's (write_scene runs it before any writer): no cycles,
    // indices in range. The index test and the depth cap only keep a call on an
    // unchecked scene safe: a cycle there ends at kMaxWriteDepth, not in a loop.
    Status node(std::uint32_t index, std::uint32_t depth) {
        if (index >= scene_.nodes.size())
            return make_error(ErrorCode::Internal,
                              "node index " + std::to_string(index) + " is out of range");
        if (depth > kMaxWriteDepth)
            return make_error(ErrorCode::LimitExceeded,
                              "scene nesting deeper than " + std::to_string(kMaxWriteDepth));
        const Node& n = scene_.nodes[index];
        if (n.verbatim) {
            pending_container_.clear();
            const Verbatim* text_of = &*n.verbatim;
            if (n.extra_fields && text_of->text.starts_with("USE ")) {
                // A USE whose DEF was not written (it sat in text this output drops)
                // becomes the DEF: the reader gave it the DEF'd node's text.
                std::string name = text_of->text.substr(4);
                while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back())))
                    name.pop_back();
                if (!names_.defined.count(names_.output_name(name))) text_of = &*n.extra_fields;
            }
            Verbatim spliced;
            if (!n.shapes.empty() && text_of == &*n.verbatim &&
                is_classic_verbatim(text_of->syntax)) {
                spliced = Verbatim{text_of->syntax, splice_face_sets(n, text_of->text)};
                text_of = &spliced;
            }
            const Verbatim& v = *text_of;
            const std::string kind(type_name(n));
            const bool same = xml_ ? v.syntax == Format::X3d : is_classic_verbatim(v.syntax);
            if (is_header_statement(kind) && depth == 0) return Ok{};  // see header()
            const bool x3d_statement = kind == "IMPORT" || kind == "EXPORT";
            std::optional<std::string> converted;
            if (!same) {
                if (xml_ && is_classic_verbatim(v.syntax))
                    converted = classic_to_xml(v.text, &written_types_);
                if (!xml_ && v.syntax == Format::X3d) converted = xml_to_classic(v.text, !x3d_);
            }
            if ((!same && !converted) || (x3d_statement && !x3d_)) {
                loss(kind + (n.name.empty() ? "" : " " + n.name) + " (" + to_string(v.syntax) +
                         " source) cannot be written as " + to_string(format_) + "; dropped",
                     &*n.verbatim);
                return Ok{};
            }
            if (xml_) {
                const std::string text = keep(converted ? *converted : v.text, &*n.verbatim);
                if (text.find_first_not_of(" \t\r\n") == std::string::npos) return Ok{};
                indent(depth);
                put(text);
            } else {
                std::string text = converted ? *converted
                                   : v.syntax != (x3d_ ? Format::X3dv : Format::Vrml)
                                       ? convert_interface_keywords(v.text, x3d_)
                                       : v.text;
                if (!x3d_) {
                    // X3D nodes and fields VRML97 readers stop at (Metadata, X3D 3/4
                    // nodes, Viewpoint.centerOfRotation, ...): one loss names them.
                    text = vrml97_filter(text, vrml97_);
                }
                text = keep(text, &*n.verbatim);
                if (text.find_first_not_of(" \t\r\n") == std::string::npos) return Ok{};
                indent(depth);
                bool changed = false;
                if (kind == "Background" || kind == "TextureBackground") {
                    text = fix_background(text, changed);
                    if (changed)
                        diagnostics_.push_back(
                            Diagnostic{Diagnostic::Kind::Repair,
                                       kind + " groundColor without groundAngle: angles "
                                              "added (three.js VRMLLoader needs them)",
                                       {}});
                } else if (n.kind == NodeKind::Shape) {
                    text = add_default_material(text, changed);
                    if (changed)
                        diagnostics_.push_back(
                            Diagnostic{Diagnostic::Kind::Repair,
                                       "a passthrough Shape without Material got a default "
                                       "one (viewers draw it unlit otherwise)",
                                       {}});
                }
                put(text);
            }
            put("\n");
            return Ok{};
        }
        if (node_emitted_[index] && !node_names_[index].empty()) {
            use_node(node_type(n), node_names_[index], depth);
            return Ok{};
        }
        // A lone Shape node stands for its shape (DEF/USE decided per shape).
        if (n.kind == NodeKind::Shape && n.shapes.size() == 1 && n.children.empty() &&
            n.transform.is_identity()) {
            shape(n.shapes[0], depth);
            return Ok{};
        }
        const std::string type = node_type(n);
        node_emitted_[index] = true;
        node_names_[index] = def_name(n.name, node_refs_[index] > 1, "node", index);
        const bool hanim = x3d_ && is_hanim_group(type);
        open_node(type, node_names_[index], depth);
        if (type == "Transform" || (hanim && type != "HAnimSegment"))
            transform_fields(n.transform, depth + 1);
        // H-Anim's other fields list joints and segments by USE: in classic output they
        // follow the skeleton, whose DEFs must come first.
        if (n.extra_fields && !(hanim && !xml_)) MESHPOST_TRY(extra_fields(n, type, depth));
        const bool content = !n.shapes.empty() || !n.children.empty();
        begin_content();
        const char* children = "children";
        if (!x3d_ && type == "Switch") children = "choice";
        if (!x3d_ && type == "LOD") children = "level";
        if (hanim) children = type == "HAnimHumanoid" ? "skeleton" : "children";
        // Kept XML children of another field (an H-Anim joints list, a skin): in classic
        // output they are written as that field, after the children.
        // In the order the input gave them: a field whose kept elements DEF what another
        // USEs (JoeDemo5 DEFs its joints in the joints list, the skeleton USEs them) first.
        std::vector<std::pair<std::string, std::vector<std::uint32_t>>> groups;
        auto group = [&](const std::string& f) -> std::vector<std::uint32_t>& {
            for (auto& g : groups)
                if (g.first == f) return g.second;
            groups.emplace_back(f, std::vector<std::uint32_t>{});
            return groups.back().second;
        };
        if (!n.shapes.empty()) group(children);
        std::size_t dropped = 0;
        std::string dropped_field;
        for (const std::uint32_t c : n.children) {
            std::string f =
                xml_ || c >= scene_.nodes.size() ? std::string() : xml_container(scene_.nodes[c]);
            if (f.empty()) f = children;
            if (!x3d_ && f != children) {
                if (dropped_field.empty()) dropped_field = f;
                ++dropped;
                continue;
            }
            group(f).push_back(c);
        }
        // Counted in the one VRML97 loss: nodes of H-Anim fields other than the skeleton.
        if (dropped) vrml97_.dropped[std::string(type_name(n)) + "." + dropped_field] += dropped;
        for (const auto& [f, members] : groups) {
            if (!xml_) {
                indent(depth + 1);
                put(f);
                put(" [\n");
            }
            if (f == children)
                for (const std::uint32_t sh : n.shapes) shape(sh, depth + 2);
            for (const std::uint32_t c : members) {
                if (xml_ && type == "HAnimHumanoid") pending_container_ = "skeleton";
                const Status st = node(c, depth + 2);
                pending_container_.clear();
                if (!st) return st;
            }
            if (!xml_) {
                indent(depth + 1);
                put("]\n");
            }
        }
        if (n.extra_fields && hanim && !xml_) MESHPOST_TRY(extra_fields(n, type, depth));
        (void)content;
        close_node(type, depth, true);
        note_written(n.name, node_names_[index]);
        return Ok{};
    }

    // The containerField of a kept XML element other than children ("" if none).
    static std::string xml_container(const Node& c) {
        if (!c.verbatim || c.verbatim->syntax != Format::X3d) return {};
        const std::string& t = c.verbatim->text;
        const std::size_t k = t.find("containerField=");
        if (k == std::string::npos || k + 16 >= t.size()) return {};
        const char q = t[k + 15];
        const std::size_t e = t.find(q, k + 16);
        if (e == std::string::npos) return {};
        // Only the element's own attribute: before the end of its start tag.
        if (t.find('>') < k) return {};
        return t.substr(k + 16, e - k - 16);
    }

    Status extra_fields(const Node& n, const std::string& type, std::uint32_t depth) {
        {
            const Verbatim& x = *n.extra_fields;
            const bool own_type = type == type_name(n);
            if (!xml_ && is_classic_verbatim(x.syntax) && own_type) {
                const std::string text =
                    keep(x3d_ ? x.text : vrml97_filter_fields(type, x.text, vrml97_), &x);
                indent(depth + 1);
                put(text);
                put("\n");
            } else if (xml_ && x.syntax == Format::X3d && own_type) {
                put(" ");
                put(x.text);
            } else if (const auto moved = convert_extra_fields(n, type); moved && own_type) {
                if (!xml_) indent(depth + 1);
                const std::string text =
                    x3d_ ? *moved : vrml97_filter_fields(type, *moved, vrml97_);
                put(xml_ ? text : keep(text, &x));
                if (!xml_) put("\n");
            } else {
                lost_fields(n, x);
            }
        }
        return Ok{};
    }

    // Extra fields the output cannot carry: one loss per node type at the end of the
    // run (an H-Anim body has a hundred joints), naming the fields, counting the nodes
    // and placing the first.
    void lost_fields(const Node& n, const Verbatim& x) {
        LostFields& lost = lost_fields_[std::string(type_name(n))];
        if (lost.count++ == 0) {
            lost.first.line = x.line;
            lost.first.column = x.column;
            lost.first_name = n.name;
        }
        for (std::string& f : field_names(x.text, x.syntax))
            if (std::find(lost.fields.begin(), lost.fields.end(), f) == lost.fields.end())
                lost.fields.push_back(std::move(f));
    }

    // Extra fields in the other encoding, converted through a one-node document.
    std::optional<std::string> convert_extra_fields(const Node& n, const std::string& type) const {
        if (!n.extra_fields) return std::nullopt;
        const Verbatim& fields = *n.extra_fields;
        if (xml_ && is_classic_verbatim(fields.syntax)) {
            const auto x = classic_to_xml(type + " { " + fields.text + " }", &written_types_);
            if (!x || !x->ends_with("/>") || x->size() < type.size() + 3) return std::nullopt;
            return x->substr(type.size() + 1, x->size() - type.size() - 3);  // " a='v' ..."
        }
        if (!xml_ && fields.syntax == Format::X3d) {
            const auto c = xml_to_classic("<" + type + " " + fields.text + "/>", !x3d_);
            if (!c || !c->ends_with(" }") || c->size() < type.size() + 4) return std::nullopt;
            return c->substr(type.size() + 3, c->size() - type.size() - 5);  // "a v ..."
        }
        return std::nullopt;
    }

    std::string node_type(const Node& n) const {
        const std::string k(type_name(n));
        const bool identity = n.transform.is_identity();
        if (k == "Group" || k == "StaticGroup") return identity ? "Group" : "Transform";
        if (k == "Collision" || k == "Anchor" || k == "Billboard" || k == "Switch" || k == "LOD") {
            if (!identity) return "Transform";
            const bool fields_ok = !n.extra_fields ||
                                   (!xml_ && is_classic_verbatim(n.extra_fields->syntax)) ||
                                   (xml_ && n.extra_fields->syntax == Format::X3d) ||
                                   convert_extra_fields(n, k).has_value();
            return fields_ok ? k : "Group";
        }
        if (is_hanim_group(k)) return x3d_ ? k : "Transform";
        return "Transform";
    }

    void transform_fields(const Transform& t, std::uint32_t depth) {
        Transform tr = t;
        if (t.matrix) tr = decompose(*t.matrix);
        if (tr.translation != std::array<double, 3>{0, 0, 0})
            field_doubles("translation", depth, tr.translation.data(), 3);
        if (!is_identity_rotation(tr.rotation)) {
            const auto aa = quaternion_to_axis_angle(tr.rotation);
            field_doubles("rotation", depth, aa.data(), 4);
        }
        if (tr.scale != std::array<double, 3>{1, 1, 1})
            field_doubles("scale", depth, tr.scale.data(), 3);
        if (!is_identity_rotation(tr.scale_orientation)) {
            const auto aa = quaternion_to_axis_angle(tr.scale_orientation);
            field_doubles("scaleOrientation", depth, aa.data(), 4);
        }
        if (tr.center != std::array<double, 3>{0, 0, 0})
            field_doubles("center", depth, tr.center.data(), 3);
    }

    // T * R * S from a column-major matrix (no shear); reports what does not fit.
    Transform decompose(const std::array<double, 16>& m) {
        Transform t;
        t.translation = {m[12], m[13], m[14]};
        double s[3];
        for (int c = 0; c < 3; ++c)
            s[c] = std::sqrt(m[4 * c] * m[4 * c] + m[4 * c + 1] * m[4 * c + 1] +
                             m[4 * c + 2] * m[4 * c + 2]);
        if (det3(m) < 0) s[0] = -s[0];
        t.scale = {s[0], s[1], s[2]};
        if (s[0] == 0 || s[1] == 0 || s[2] == 0) {
            loss("a singular transform matrix is written as translation and scale only");
            return t;
        }
        double r[9];
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k) r[3 * c + k] = m[4 * c + k] / s[c];
        // Rotation matrix (column-major r[3c+k] = R(k,c)) to quaternion.
        const double tr = r[0] + r[4] + r[8];
        double x, y, z, w;
        if (tr > 0) {
            const double q = std::sqrt(tr + 1) * 2;
            w = q / 4, x = (r[5] - r[7]) / q, y = (r[6] - r[2]) / q, z = (r[1] - r[3]) / q;
        } else if (r[0] > r[4] && r[0] > r[8]) {
            const double q = std::sqrt(1 + r[0] - r[4] - r[8]) * 2;
            w = (r[5] - r[7]) / q, x = q / 4, y = (r[3] + r[1]) / q, z = (r[6] + r[2]) / q;
        } else if (r[4] > r[8]) {
            const double q = std::sqrt(1 + r[4] - r[0] - r[8]) * 2;
            w = (r[6] - r[2]) / q, x = (r[3] + r[1]) / q, y = q / 4, z = (r[7] + r[5]) / q;
        } else {
            const double q = std::sqrt(1 + r[8] - r[0] - r[4]) * 2;
            w = (r[1] - r[3]) / q, x = (r[6] + r[2]) / q, y = (r[7] + r[5]) / q, z = q / 4;
        }
        t.rotation = {x, y, z, w};
        const auto back = t.to_matrix();
        double err = 0, mag = 0;
        for (int i = 0; i < 16; ++i)
            err = std::max(err, std::abs(back[i] - m[i])), mag = std::max(mag, std::abs(m[i]));
        if (err > 1e-6 * std::max(1.0, mag))
            loss("a sheared transform matrix is approximated by translation, rotation and scale");
        return t;
    }

    // ---- shapes -------------------------------------------------------------
    void shape(std::uint32_t index, std::uint32_t depth) {
        if (index >= scene_.shapes.size()) return;
        const Shape& s = scene_.shapes[index];
        if (shape_emitted_[index]) {
            use_node("Shape", shape_names_[index], depth);
            return;
        }
        shape_emitted_[index] = true;
        shape_names_[index] = def_name(s.name, shape_refs_[index] > 1, "shape", index);
        open_node("Shape", shape_names_[index], depth);
        begin_content();
        appearance(s, depth + 1);
        geometry(s, depth + 1);
        close_node("Shape", depth, true);
        note_written(s.name, shape_names_[index]);
    }

    bool same_vrml_material(const Material& a, const Material& b) const {
        return a.base_color == b.base_color && a.emissive == b.emissive &&
               a.specular == b.specular && a.ambient_intensity == b.ambient_intensity &&
               a.shininess == b.shininess;
    }

    void appearance(const Shape& s, std::uint32_t depth) {
        open_node("Appearance", {}, depth, "appearance");
        begin_content();
        static const Material kDefault{};
        const bool has =
            s.material >= 0 && static_cast<std::size_t>(s.material) < scene_.materials.size();
        const std::size_t mi = has ? static_cast<std::size_t>(s.material) : 0;
        const Material& m = has ? scene_.materials[mi] : kDefault;
        material(m, has ? static_cast<std::int64_t>(mi) : -1, depth + 1);
        if (m.base_color_texture >= 0 &&
            static_cast<std::size_t>(m.base_color_texture) < scene_.textures.size())
            texture(static_cast<std::size_t>(m.base_color_texture), depth + 1);
        if (m.texture_transform) texture_transform(*m.texture_transform, depth + 1);
        close_node("Appearance", depth, true);
    }

    void material(const Material& m, std::int64_t index, std::uint32_t depth) {
        if (index >= 0) {
            const std::size_t i = static_cast<std::size_t>(index);
            if (material_emitted_[i] && !material_names_[i].empty()) {
                use_node("Material", material_names_[i], depth, "material");
                return;
            }
            // A copy of an already written Material (same DEF name and values): USE it.
            const std::string name = vrml_name(m.name);
            if (!name.empty()) {
                const auto it = material_by_name_.find(name);
                if (it != material_by_name_.end() &&
                    same_vrml_material(scene_.materials[it->second], m)) {
                    use_node("Material", material_names_[it->second], depth, "material");
                    return;
                }
            }
            material_emitted_[i] = true;
            const bool first = name.empty() || !material_by_name_.count(name);
            material_names_[i] =
                first ? def_name(m.name, material_refs_[i] > 1, "material", i) : std::string();
            if (first && !material_names_[i].empty()) material_by_name_[material_names_[i]] = i;
        }
        open_node("Material",
                  index >= 0 ? material_names_[static_cast<std::size_t>(index)] : std::string(),
                  depth, "material");
        field_floats("diffuseColor", depth + 1, m.base_color.data(), 3);
        if (m.base_color[3] != 1.0f) {
            const float t = 1.0f - m.base_color[3];
            field_floats("transparency", depth + 1, &t, 1);
        }
        if (m.emissive != std::array<float, 3>{0, 0, 0})
            field_floats("emissiveColor", depth + 1, m.emissive.data(), 3);
        if (m.specular != std::array<float, 3>{0, 0, 0})
            field_floats("specularColor", depth + 1, m.specular.data(), 3);
        if (m.ambient_intensity != 0.2f)
            field_floats("ambientIntensity", depth + 1, &m.ambient_intensity, 1);
        if (m.shininess != 0.2f) field_floats("shininess", depth + 1, &m.shininess, 1);
        close_node("Material", depth, false);
    }

    void texture(std::size_t index, std::uint32_t depth) {
        const Texture& t = scene_.textures[index];
        if (texture_emitted_[index] && !texture_names_[index].empty()) {
            use_node("ImageTexture", texture_names_[index], depth, "texture");
            return;
        }
        if (t.uri.empty()) {
            loss("texture " + t.name + " is embedded (no uri) and cannot be referenced from " +
                 to_string(format_));
            return;
        }
        texture_emitted_[index] = true;
        texture_names_[index] = def_name(t.name, true, "texture", index);
        open_node("ImageTexture", texture_names_[index], depth, "texture");
        field("url", depth + 1, [&] {
            put("\"");
            if (xml_)
                put_xml_escaped(t.uri);
            else
                put_escaped_string(t.uri);
            put("\"");
        });
        if (!t.repeat_s) field("repeatS", depth + 1, [&] { put_bool(false); });
        if (!t.repeat_t) field("repeatT", depth + 1, [&] { put_bool(false); });
        close_node("ImageTexture", depth, false);
    }

    // Matrix (column-major 3x3) -> VRML TextureTransform with center 0:
    // M = S * R * T  (VRML97 6.53 with C = 0).
    void texture_transform(const std::array<float, 9>& m, std::uint32_t depth) {
        const double l00 = m[0], l10 = m[1], l01 = m[3], l11 = m[4], tx = m[6], ty = m[7];
        const double sx = std::hypot(l00, l01), sy = std::hypot(l10, l11);
        if (sx == 0 || sy == 0) {
            loss("a singular texture transform cannot be written");
            return;
        }
        const double angle = std::atan2(-l01, l00);
        const double c = std::cos(angle), s = std::sin(angle);
        // Check the form S * R (rows orthogonal and matching the angle).
        if (std::abs(l10 - sy * s) > 1e-5 * sy || std::abs(l11 - sy * c) > 1e-5 * sy)
            loss("a texture transform with shear is approximated");
        const double det = l00 * l11 - l01 * l10;
        const double t0 = (l11 * tx - l01 * ty) / det, t1 = (-l10 * tx + l00 * ty) / det;
        open_node("TextureTransform", {}, depth, "textureTransform");
        const double tr[2] = {t0, t1}, sc[2] = {sx, sy};
        if (tr[0] != 0 || tr[1] != 0) field_doubles("translation", depth + 1, tr, 2);
        if (angle != 0) field_doubles("rotation", depth + 1, &angle, 1);
        if (sx != 1 || sy != 1) field_doubles("scale", depth + 1, sc, 2);
        close_node("TextureTransform", depth, false);
    }

    void coordinate(const Shape& s, std::uint32_t depth) {
        const std::string name = vrml_name(s.coord_name);
        if (!name.empty()) {
            const auto it = coord_by_name_.find(name);
            if (it != coord_by_name_.end()) {
                if (*it->second == s.mesh.positions) {
                    use_node("Coordinate", name, depth, "coord");
                    return;
                }
            }
        }
        const bool def =
            !name.empty() && !coord_by_name_.count(name) && !names_.reserved.count(name);
        if (def) {
            coord_by_name_[name] = &s.mesh.positions;
            names_.current[name] = name;
        }
        open_node("Coordinate", def ? name : std::string(), depth, "coord");
        const auto& p = s.mesh.positions;
        mf_field("point", depth + 1, p.size(), [&](std::size_t i) {
            put(p[i].x);
            put(" ");
            put(p[i].y);
            put(" ");
            put(p[i].z);
        });
        close_node("Coordinate", depth, false);
    }

    // The DEF name the input gave a Normal, Color or TextureCoordinate node (ROUTEs from
    // interpolators name it): DEF'd where it is first written, USE'd by a later shape with
    // the same values. True if it was written as a USE; else `def` is the name to DEF ("").
    bool channel_use(const Shape& s, const char* field, const char* type,
                     const std::vector<float>& values, std::uint32_t depth, std::string& def) {
        def.clear();
        const std::string name = vrml_name(channel_def(s.extras_json, field));
        if (name.empty()) return false;
        const auto it = channel_by_name_.find(name);
        if (it != channel_by_name_.end()) {
            if (*it->second != values) return false;
            use_node(type, name, depth, field);
            return true;
        }
        if (names_.reserved.count(name)) return false;
        channel_by_name_[name] = &values;
        names_.reserved.insert(name);
        names_.current[name] = name;
        def = name;
        return false;
    }

    void geometry(const Shape& s, std::uint32_t depth) {
        const Mesh& mesh = s.mesh;
        if (s.mode == PrimitiveMode::Points) {
            open_node("PointSet", {}, depth, "geometry");
            begin_content();
            coordinate(s, depth + 1);
            close_node("PointSet", depth, true);
            if (!mesh.attributes.empty())
                loss("attributes of point shape " + s.name + " are not written");
            return;
        }
        if (s.mode == PrimitiveMode::Lines) {
            open_node("IndexedLineSet", {}, depth, "geometry");
            mf_face_indices("coordIndex", depth + 1, mesh.indices, 2);
            begin_content();
            coordinate(s, depth + 1);
            close_node("IndexedLineSet", depth, true);
            if (!mesh.attributes.empty())
                loss("attributes of line shape " + s.name + " are not written");
            return;
        }
        open_node("IndexedFaceSet", {}, depth, "geometry");
        field("ccw", depth + 1, [&] { put_bool(true); });
        field("solid", depth + 1, [&] { put_bool(s.solid); });
        if (s.crease_angle) field_floats("creaseAngle", depth + 1, &*s.crease_angle, 1);
        const AttributeChannel* normal = nullptr;
        const AttributeChannel* color = nullptr;
        const AttributeChannel* texcoord = nullptr;
        for (const AttributeChannel& a : mesh.attributes) {
            if (a.kind == AttributeKind::Normal && !normal && a.components == 3)
                normal = &a;
            else if (a.kind == AttributeKind::Color && !color &&
                     (a.components == 3 || a.components == 4))
                color = &a;
            else if (a.kind == AttributeKind::TexCoord && !texcoord && a.components == 2)
                texcoord = &a;
            else
                loss("attribute " + a.name + " of shape " + s.name + " has no place in " +
                     to_string(format_));
        }
        // In XML the index fields are attributes: write them before the child elements.
        std::vector<std::uint32_t> expanded;
        if (texcoord && texcoord->binding == Binding::PerFace) {
            expanded.reserve(3 * texcoord->indices.size());
            for (const std::uint32_t v : texcoord->indices)
                expanded.insert(expanded.end(), {v, v, v});
        }
        auto index_fields = [&](const AttributeChannel* a, const char* index_name,
                                const char* per_vertex_name) {
            if (!a) return;
            if (per_vertex_name)
                field(per_vertex_name, depth + 1,
                      [&] { put_bool(a->binding != Binding::PerFace); });
            if (a->binding == Binding::PerCorner)
                mf_face_indices(index_name, depth + 1, a->indices, 3);
            else if (a->binding == Binding::PerFace) {
                if (per_vertex_name)
                    mf_plain_indices(index_name, depth + 1, a->indices);
                else
                    mf_face_indices(index_name, depth + 1, expanded, 3);
            }
        };
        if (xml_) {
            mf_face_indices("coordIndex", depth + 1, mesh.indices, 3);
            index_fields(normal, "normalIndex", "normalPerVertex");
            index_fields(color, "colorIndex", "colorPerVertex");
            index_fields(texcoord, "texCoordIndex", nullptr);
            begin_content();
            coordinate(s, depth + 1);
        } else {
            coordinate(s, depth + 1);
            mf_face_indices("coordIndex", depth + 1, mesh.indices, 3);
            index_fields(normal, "normalIndex", "normalPerVertex");
            index_fields(color, "colorIndex", "colorPerVertex");
            index_fields(texcoord, "texCoordIndex", nullptr);
        }
        std::string def;
        if (normal && !channel_use(s, "normal", "Normal", normal->values, depth + 1, def)) {
            open_node("Normal", def, depth + 1, "normal");
            mf_values("vector", depth + 2, normal->values, 3);
            close_node("Normal", depth + 1, false);
        }
        if (color) {
            const bool rgba = color->components == 4 && x3d_;
            if (color->components == 4 && !x3d_)
                loss("colour alpha of shape " + s.name + " is not written in VRML97");
            const char* type = rgba ? "ColorRGBA" : "Color";
            if (!channel_use(s, "color", type, color->values, depth + 1, def)) {
                open_node(type, def, depth + 1, "color");
                mf_values("color", depth + 2, color->values, color->components, rgba ? 4 : 3);
                close_node(type, depth + 1, false);
            }
        }
        if (texcoord &&
            !channel_use(s, "texCoord", "TextureCoordinate", texcoord->values, depth + 1, def)) {
            open_node("TextureCoordinate", def, depth + 1, "texCoord");
            mf_values("point", depth + 2, texcoord->values, 2);
            close_node("TextureCoordinate", depth + 1, false);
        }
        close_node("IndexedFaceSet", depth, true);
    }

    // The kept classic text of a PROTO declaration or instance with its literal face sets
    // (the reader's Node::extras_json "x3d_ifs_spans", one [offset, length] per entry of
    // Node::shapes) replaced by the shapes as they are now, written in that classic syntax.
    std::string splice_face_sets(const Node& n, const std::string& text) {
        std::vector<std::pair<std::size_t, std::size_t>> spans;
        std::string_view j = n.extras_json;
        const std::size_t key = j.find("\"x3d_ifs_spans\"");
        if (key == std::string_view::npos) return text;
        j.remove_prefix(key);
        std::size_t numbers[2] = {0, 0};
        int k = -1;
        for (const char c : j.substr(j.find('[') + 1)) {
            if (c == '[') {
                k = 0;
                numbers[0] = numbers[1] = 0;
            } else if (c >= '0' && c <= '9' && k >= 0) {
                numbers[k] = numbers[k] * 10 + static_cast<std::size_t>(c - '0');
            } else if (c == ',' && k == 0) {
                k = 1;
            } else if (c == ']') {
                if (k < 0) break;
                spans.emplace_back(numbers[0], numbers[1]);
                k = -1;
            }
        }
        if (spans.size() != n.shapes.size()) return text;
        std::string out;
        std::size_t at = 0;
        for (std::size_t i = 0; i < spans.size(); ++i) {
            const auto [offset, length] = spans[i];
            if (offset < at || offset + length > text.size() || n.shapes[i] >= scene_.shapes.size())
                return text;
            out.append(text, at, offset - at);
            std::vector<std::uint8_t> bytes;
            {
                VectorSink sink(bytes);
                Writer classic(scene_, text_syntax(n), options_, diagnostics_, sink);
                classic.geometry(scene_.shapes[n.shapes[i]], 0);
                sink.flush();
            }
            std::string g(bytes.begin(), bytes.end());
            while (!g.empty() && (g.back() == '\n' || g.back() == ' ')) g.pop_back();
            // The writer names the node's container first ("geometry IndexedFaceSet"): the
            // kept text already has its field name.
            if (const std::size_t ifs = g.find("IndexedFaceSet"); ifs != std::string::npos)
                g.erase(0, ifs);
            // Indented as the line the face set starts on.
            const std::size_t line = text.rfind('\n', offset);
            const std::size_t from = line == std::string::npos ? 0 : line + 1;
            const std::string lead = text.substr(from, text.find_first_not_of(" \t", from) - from);
            for (const char c : g) {
                out += c;
                if (c == '\n') out += lead;
            }
            at = offset + length;
        }
        out.append(text, at, std::string::npos);
        return out;
    }

    static Format text_syntax(const Node& n) {
        return n.verbatim && n.verbatim->syntax == Format::X3dv ? Format::X3dv : Format::Vrml;
    }

    const Scene& scene_;
    Format format_;
    bool xml_, x3d_;
    const WriteOptions& options_;
    Diagnostics& diagnostics_;
    OutputSink& out_;
    std::vector<std::uint32_t> loose_shapes_;
    std::vector<std::uint32_t> node_refs_, shape_refs_, material_refs_;
    std::vector<std::string> node_names_, shape_names_, material_names_, texture_names_;
    std::vector<bool> node_emitted_, shape_emitted_, material_emitted_, texture_emitted_;
    std::string pending_container_;  // see put_pending_container
    OutputNames names_;              // DEF names: reserved, written, input -> output
    struct DeferredRoute {
        std::string text;  // in the output's syntax, input names
        SourceLocation where;
    };
    std::vector<DeferredRoute> deferred_routes_;  // see write_deferred_routes
    std::size_t dropped_routes_ = 0;
    std::vector<std::string> dropped_route_names_;  // the first few, "ROUTE a.f TO b.g"
    SourceLocation first_dropped_route_;
    DefTypes written_types_;  // DEF name -> node type, of everything written so far
    struct LostFields {
        std::size_t count = 0;            // nodes of the type that lost fields
        std::vector<std::string> fields;  // their names, in the order first met
        SourceLocation first;             // the first node's fields in the input
        std::string first_name;           // its DEF name
    };
    std::map<std::string, LostFields> lost_fields_;  // node type -> see lost_fields
    Vrml97Filter vrml97_;  // what VRML97 output drops of kept text (vrml97_filter)
    std::map<std::string, std::size_t> material_by_name_;
    std::map<std::string, const std::vector<Vec3f>*> coord_by_name_;
    std::map<std::string, const std::vector<float>*> channel_by_name_;  // see channel_use
};

}  // namespace

Status write_vrml_to(const Scene& scene, Format format, const WriteOptions& options,
                     Diagnostics& diagnostics, OutputSink& out) {
    if (format != Format::Vrml && format != Format::X3d && format != Format::X3dv)
        return make_error(ErrorCode::Usage, "write_vrml needs a VRML or X3D format");
    return guard_exceptions({.out_of_memory = "out of memory while writing"}, SourceLocation{},
                            [&]() -> Status {
                                Writer writer(scene, format, options, diagnostics, out);
                                return writer.run();
                            });
}

Result<std::vector<EncodedFile>> write_vrml(const Scene& scene, Format format,
                                            const WriteOptions& options,
                                            const std::string& main_name,
                                            Diagnostics& diagnostics) {
    (void)main_name;
    std::vector<EncodedFile> files(1);
    {
        VectorSink sink(files[0].bytes);
        MESHPOST_TRY(write_vrml_to(scene, format, options, diagnostics, sink));
        sink.flush();
    }
    return files;
}

}  // namespace meshpost::detail
