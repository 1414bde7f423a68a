// SPDX-License-Identifier: Apache-2.0
// VRML97 (ISO/IEC 14772-1) and X3D classic encoding (ISO/IEC 19776-2) reader.
// Recursive descent over the tokenizer, with a nesting limit
// (Limits::max_depth) so no input can overflow the stack.
#include "io/x3d/vrml_parser.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/math.h"
#include "core/result_guard.h"
#include "io/x3d/ifs_builder.h"
#include "io/x3d/scene_builder.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace {

struct FieldStart {
    std::size_t offset;
    std::uint32_t line, column;
};

// Standard node types passed through without a "unknown node" loss.
bool is_standard_passthrough(std::string_view t) {
    static const std::unordered_set<std::string_view> kKnown = {"Viewpoint",
                                                                "OrthoViewpoint",
                                                                "NavigationInfo",
                                                                "Background",
                                                                "TextureBackground",
                                                                "Fog",
                                                                "DirectionalLight",
                                                                "PointLight",
                                                                "SpotLight",
                                                                "WorldInfo",
                                                                "Script",
                                                                "Sound",
                                                                "AudioClip",
                                                                "TimeSensor",
                                                                "TouchSensor",
                                                                "PlaneSensor",
                                                                "SphereSensor",
                                                                "CylinderSensor",
                                                                "ProximitySensor",
                                                                "VisibilitySensor",
                                                                "KeySensor",
                                                                "StringSensor",
                                                                "PositionInterpolator",
                                                                "OrientationInterpolator",
                                                                "ScalarInterpolator",
                                                                "ColorInterpolator",
                                                                "CoordinateInterpolator",
                                                                "NormalInterpolator",
                                                                "Inline",
                                                                "Box",
                                                                "Sphere",
                                                                "Cone",
                                                                "Cylinder",
                                                                "Text",
                                                                "FontStyle",
                                                                "ElevationGrid",
                                                                "Extrusion",
                                                                "IndexedLineSet",
                                                                "LineSet",
                                                                "PointSet",
                                                                "Shape",
                                                                "MovieTexture",
                                                                "PixelTexture",
                                                                "MultiTexture",
                                                                "ViewpointGroup",
                                                                "BooleanFilter",
                                                                "BooleanToggle",
                                                                "BooleanTrigger",
                                                                "IntegerSequencer",
                                                                "BooleanSequencer",
                                                                "MetadataString",
                                                                "MetadataFloat",
                                                                "MetadataInteger",
                                                                "MetadataDouble",
                                                                "MetadataSet"};
    return kKnown.count(t) != 0;
}

// X3D classic block comments `#/* ... */#` removed from kept text (outside strings):
// readers of older X3D classic (and every VRML97 reader) do not know them.
void strip_block_comments(std::string& text) {
    if (text.find("#/*") == std::string::npos) return;
    std::string out;
    out.reserve(text.size());
    bool in_string = false, in_line_comment = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (in_string) {
            out.push_back(c);
            if (c == '\\' && i + 1 < text.size())
                out.push_back(text[++i]);
            else if (c == '"')
                in_string = false;
            continue;
        }
        if (in_line_comment) {
            out.push_back(c);
            if (c == '\n') in_line_comment = false;
            continue;
        }
        if (c == '"') {
            in_string = true;
        } else if (c == '#' && text.compare(i, 3, "#/*") == 0) {
            const std::size_t end = text.find("*/#", i + 3);
            i = end == std::string::npos ? text.size() : end + 2;
            out.push_back(' ');
            continue;
        } else if (c == '#') {
            in_line_comment = true;
        }
        out.push_back(c);
    }
    text = std::move(out);
}

template <class T>
Status discard(Result<T> r) {
    if (!r) return std::move(r).error();
    return Ok{};
}

constexpr std::uint32_t kNoCapture = ~0u;

class Parser : private SceneBuilder {
public:
    Parser(ByteSource& source, Format format, const ReadContext& ctx, std::size_t window,
           std::size_t start)
        : source_(source),
          format_(format),
          ctx_(ctx),
          tok_(source, ctx, window, start),
          limits_(ctx.options ? ctx.options->limits : Limits{}) {
        tok_.set_block_comments(format == Format::X3dv);
    }

    const Tokenizer& tokenizer() const noexcept { return tok_; }

    Result<Scene> run() {
        MESHPOST_TRY(tok_.advance());
        while (cur().kind != TokenKind::End) {
            const std::size_t at = scene_.roots.size();
            MESHPOST_TRY(parse_statement(scene_.roots, true));
            flush_hoisted(at);
        }
        report_notes(ctx_);
        return std::move(scene_);
    }

private:
    const Token& cur() const { return tok_.current(); }
    SourceLocation where(const Token& t) const { return tok_.where(t); }
    SourceLocation here() const { return tok_.where(cur()); }
    Format verbatim_syntax() const { return format_ == Format::X3dv ? Format::X3dv : Format::Vrml; }

    [[gnu::noinline]] Error error_here(std::string message) const {
        return make_error(ErrorCode::Parse, std::move(message), here());
    }

    [[gnu::noinline]] Status expect(TokenKind kind, const char* what) {
        if (cur().kind != kind)
            return error_here(std::string("expected ") + what + ", got " + describe(cur()));
        return tok_.advance();
    }

    [[gnu::noinline]] Result<std::string> expect_identifier(const char* what) {
        if (cur().kind != TokenKind::Identifier)
            return error_here(std::string("expected ") + what + ", got " + describe(cur()));
        std::string s(cur().text);
        MESHPOST_TRY(tok_.advance());
        return s;
    }

    [[gnu::noinline]] void note_passthrough(const std::string& type, Diagnostic::Kind kind,
                                            std::string what, const SourceLocation& at) {
        auto [it, inserted] = notes_.try_emplace(type);
        if (inserted) {
            it->second.kind = kind;
            it->second.what = std::move(what);
            it->second.where = at;
        }
        ++it->second.count;
    }

    // ---- field values -------------------------------------------------------

    static bool ends_list(const Token& t) {
        return t.kind == TokenKind::End || t.kind == TokenKind::RBrace ||
               t.kind == TokenKind::LBrace;
    }
    // An MF list cut short: reported at its '[' (ROBUSTNESS.md V3).
    [[gnu::noinline]] Error unclosed(const Token& open, const char* field) const {
        return make_error(ErrorCode::Parse,
                          std::string("'[' of field ") + field + " is never closed (found " +
                              describe(cur()) + " at " + std::to_string(cur().line) + ":" +
                              std::to_string(cur().column) + ")",
                          where(open));
    }

    Result<bool> parse_bool() {
        if (cur().is("TRUE") || cur().is("FALSE")) {
            const bool v = cur().is("TRUE");
            MESHPOST_TRY(tok_.advance());
            return v;
        }
        return error_here("expected TRUE or FALSE, got " + describe(cur()));
    }

    Result<float> parse_float() {
        MESHPOST_ASSIGN_OR_RETURN(const float v, to_float(cur(), tok_));
        MESHPOST_TRY(tok_.advance());
        return v;
    }

    Result<double> parse_double() {
        MESHPOST_ASSIGN_OR_RETURN(const double v, to_double(cur(), tok_));
        MESHPOST_TRY(tok_.advance());
        return v;
    }

    template <std::size_t N>
    Result<std::array<double, N>> parse_doubles() {
        std::array<double, N> v{};
        for (std::size_t i = 0; i < N; ++i) {
            MESHPOST_ASSIGN_OR_RETURN(v[i], parse_double());
        }
        return v;
    }

    template <std::size_t N>
    Result<std::array<float, N>> parse_floats() {
        std::array<float, N> v{};
        for (std::size_t i = 0; i < N; ++i) {
            MESHPOST_ASSIGN_OR_RETURN(v[i], parse_float());
        }
        return v;
    }

    std::uint64_t max_values() const {
        return 4 * std::max<std::uint64_t>(limits_.max_vertices, limits_.max_faces) + 16;
    }

    // MFFloat / MFVec2f / MFVec3f / MFColor: `[ ... ]` or one value.
    [[gnu::noinline]] Status parse_mf_floats(std::vector<float>& out, std::size_t components,
                                             const char* field) {
        out.clear();
        const Token open = cur();
        if (cur().kind == TokenKind::LBracket) {
            MESHPOST_TRY(tok_.advance());
            while (cur().kind != TokenKind::RBracket) {
                if (ends_list(cur())) return unclosed(open, field);
                MESHPOST_ASSIGN_OR_RETURN(const float v, to_float(cur(), tok_));
                if (out.size() >= max_values())
                    return make_error(ErrorCode::LimitExceeded,
                                      std::string("field ") + field + " has more than " +
                                          std::to_string(max_values()) + " values",
                                      here());
                out.push_back(v);
                MESHPOST_TRY(tok_.advance());
            }
            MESHPOST_TRY(tok_.advance());
        } else {
            for (std::size_t i = 0; i < components; ++i) {
                MESHPOST_ASSIGN_OR_RETURN(const float v, parse_float());
                out.push_back(v);
            }
        }
        if (out.size() % components != 0)
            return make_error(ErrorCode::Parse,
                              std::string("field ") + field + " has " + std::to_string(out.size()) +
                                  " numbers, not a multiple of " + std::to_string(components),
                              where(open));
        return Ok{};
    }

    [[gnu::noinline]] Status parse_mf_int32(std::vector<std::int32_t>& out, const char* field,
                                            FieldStart* start = nullptr) {
        out.clear();
        const Token open = cur();
        if (start) *start = FieldStart{open.offset, open.line, open.column};
        if (cur().kind == TokenKind::LBracket) {
            MESHPOST_TRY(tok_.advance());
            while (cur().kind != TokenKind::RBracket) {
                if (ends_list(cur())) return unclosed(open, field);
                MESHPOST_ASSIGN_OR_RETURN(const std::int32_t v, to_int32(cur(), tok_));
                if (out.size() >= max_values())
                    return make_error(ErrorCode::LimitExceeded,
                                      std::string("field ") + field + " has more than " +
                                          std::to_string(max_values()) + " values",
                                      here());
                out.push_back(v);
                MESHPOST_TRY(tok_.advance());
            }
            return tok_.advance();
        }
        MESHPOST_ASSIGN_OR_RETURN(const std::int32_t v, to_int32(cur(), tok_));
        out.push_back(v);
        return tok_.advance();
    }

    [[gnu::noinline]] Result<std::vector<std::string>> parse_mf_string() {
        std::vector<std::string> out;
        const Token open = cur();
        if (cur().kind == TokenKind::String) {
            out.push_back(decode_string(cur()));
            MESHPOST_TRY(tok_.advance());
            return out;
        }
        MESHPOST_TRY(expect(TokenKind::LBracket, "a string or '['"));
        while (cur().kind != TokenKind::RBracket) {
            if (ends_list(cur())) return unclosed(open, "(strings)");
            if (cur().kind != TokenKind::String)
                return error_here("expected a string, got " + describe(cur()));
            out.push_back(decode_string(cur()));
            MESHPOST_TRY(tok_.advance());
        }
        MESHPOST_TRY(tok_.advance());
        return out;
    }

    // Skips `{ ... }` or `[ ... ]` balanced, iteratively. DEF names inside are
    // registered as passthrough names (so a later USE finds them) unless in a PROTO.
    [[gnu::noinline]] Status skip_balanced(bool register_defs, const std::string& node_type) {
        std::vector<Token> open;
        // A DEF name whose node type is the next token. A DEF'd Coordinate, Normal, Color or
        // TextureCoordinate is read for real (FreeCAD DEFs the Coordinate in an
        // IndexedLineSet that is kept as text and USEs it in the IndexedFaceSet that follows).
        std::optional<std::pair<std::string, SourceLocation>> pending_def;
        struct DefText {
            std::uint32_t capture;
            std::string name;
            std::size_t depth;
        };
        std::vector<DefText> def_texts;
        auto register_pending = [&] {
            if (!pending_def) return;
            Parsed p;
            p.kind = DefKind::Verbatim;
            p.name = pending_def->first;
            define(std::move(p), pending_def->second);
            pending_def.reset();
        };
        do {
            const Token& t = cur();
            if (pending_def && t.kind == TokenKind::Identifier && is_vectors_type(t.text)) {
                const auto [name, at] = *pending_def;
                pending_def.reset();
                if (!def_texts.empty()) {  // read as data: its USEs need no text
                    tok_.cancel_capture(def_texts.back().capture);
                    def_texts.pop_back();
                }
                MESHPOST_TRY(parse_kept_vectors(name, at, open.size()));
                continue;  // the node is read up to its '}'
            }
            register_pending();
            switch (t.kind) {
                case TokenKind::LBrace:
                case TokenKind::LBracket:
                    if (open.size() + depth_ >= limits_.max_depth)
                        return make_error(ErrorCode::LimitExceeded,
                                          "nesting deeper than " +
                                              std::to_string(limits_.max_depth) +
                                              " (raise it with --max-depth)",
                                          where(t));
                    open.push_back(t);
                    break;
                case TokenKind::RBrace:
                case TokenKind::RBracket: {
                    if (open.empty()) return error_here("unexpected " + describe(t));
                    const bool match =
                        (t.kind == TokenKind::RBrace) == (open.back().kind == TokenKind::LBrace);
                    if (!match)
                        return error_here(describe(t) + " closes the " + describe(open.back()) +
                                          " opened at line " + std::to_string(open.back().line));
                    open.pop_back();
                    break;
                }
                case TokenKind::End: {
                    const Token& o = open.empty() ? t : open.front();
                    return make_error(ErrorCode::Parse,
                                      "end of file inside " + node_type + ": " + describe(o) +
                                          " opened at line " + std::to_string(o.line) +
                                          " is never closed",
                                      where(o));
                }
                case TokenKind::Identifier:
                    if (is_mesh_geometry(t.text)) ++geometry_seen_;
                    // 19776-2 / 19775-1 4.9.3.4: EXPORT only at the top of a file, never in a
                    // PROTO body (the PROTO's own scope has nothing to export from).
                    if (!register_defs && t.is("EXPORT") && node_type.starts_with("PROTO "))
                        return error_here("EXPORT inside the body of " + node_type +
                                          " (EXPORT is allowed only at the top level of a file)");
                    if (register_defs && t.is("DEF")) {
                        // The DEF'd node's text is kept too: if the text holding it is not
                        // written, its first USE is written as the DEF (see parse_use).
                        def_texts.push_back({tok_.begin_capture(), {}, open.size()});
                        MESHPOST_TRY(tok_.advance());
                        if (cur().kind != TokenKind::Identifier)
                            return error_here("expected a name after DEF, got " + describe(cur()));
                        def_texts.back().name = std::string(cur().text);
                        pending_def.emplace(std::string(cur().text), where(cur()));
                    }
                    break;
                default:
                    break;
            }
            const bool closes_def =
                !def_texts.empty() &&
                (t.kind == TokenKind::RBrace || t.kind == TokenKind::RBracket) &&
                def_texts.back().depth == open.size();
            MESHPOST_TRY(tok_.advance());
            if (closes_def) {
                std::string text;
                if (tok_.end_capture(def_texts.back().capture, tok_.previous_end(), text))
                    def_text_[def_texts.back().name] = std::move(text);
                def_texts.pop_back();
            }
        } while (!open.empty());
        for (const DefText& d : def_texts) tok_.cancel_capture(d.capture);
        register_pending();
        return Ok{};
    }

    static bool is_vectors_type(std::string_view t) {
        return t == "Coordinate" || t == "CoordinateDouble" || t == "Normal" || t == "Color" ||
               t == "ColorRGBA" || t == "TextureCoordinate";
    }

    // `Type { ... }` of a DEF'd vectors node inside kept text: read and defined (its text is
    // still captured with the node that holds it).
    [[gnu::noinline]] Status parse_kept_vectors(const std::string& name, const SourceLocation& at,
                                                std::size_t open_depth) {
        NodeHead h;
        h.start = cur();
        h.type_token = cur();
        h.def_name = name;
        h.type = std::string(cur().text);
        MESHPOST_TRY(tok_.advance());
        if (cur().kind != TokenKind::LBrace)
            return error_here("expected '{' after " + h.type + ", got " + describe(cur()));
        if (depth_ + open_depth + 1 > limits_.max_depth)
            return make_error(ErrorCode::LimitExceeded,
                              "nodes nested deeper than " + std::to_string(limits_.max_depth) +
                                  " (raise it with --max-depth)",
                              where(h.type_token));
        depth_ += open_depth + 1;
        open_defs_.insert(name);
        Result<Parsed> r = parse_node_body(h.type, name, h.start, h.type_token, false, kNoCapture);
        open_defs_.erase(name);
        depth_ -= open_depth + 1;
        if (!r) return std::move(r).error();
        Parsed p = std::move(r).value();
        p.type = h.type;
        p.name = name;
        define(std::move(p), at);
        return Ok{};
    }

    // A field value of a type meshpost does not interpret: numbers, strings,
    // booleans, a bracketed list, or a node.
    [[gnu::noinline]] Status skip_value() {
        const Token t = cur();
        if (t.kind == TokenKind::LBracket) return skip_balanced(true, "a field value");
        if (t.is("TRUE") || t.is("FALSE")) return tok_.advance();
        if (t.kind == TokenKind::Identifier) {
            MESHPOST_ASSIGN_OR_RETURN(const Parsed p, parse_node(false));
            (void)p;
            return Ok{};
        }
        if (t.kind != TokenKind::Number && t.kind != TokenKind::String)
            return error_here("expected a field value, got " + describe(t));
        while (cur().kind == TokenKind::Number || cur().kind == TokenKind::String) {
            MESHPOST_TRY(tok_.advance());
        }
        return Ok{};
    }

    // A field value kept as text: like skip_value, but a node is skipped as text too (so a
    // Shape in an H-Anim skin is not read as a shape); a DEF'd vectors node is still read.
    [[gnu::noinline]] Status skip_kept_value() {
        const Token t = cur();
        if (t.kind != TokenKind::Identifier || t.is("TRUE") || t.is("FALSE")) return skip_value();
        if (t.is("NULL")) return tok_.advance();
        if (t.is("USE")) {
            MESHPOST_TRY(tok_.advance());
            return discard(expect_identifier("a name after USE"));
        }
        std::string name;
        SourceLocation at;
        if (t.is("DEF")) {
            MESHPOST_TRY(tok_.advance());
            at = here();
            MESHPOST_ASSIGN_OR_RETURN(name, expect_identifier("a name after DEF"));
            if (cur().kind == TokenKind::Identifier && is_vectors_type(cur().text))
                return parse_kept_vectors(name, at, 0);
        }
        MESHPOST_ASSIGN_OR_RETURN(const std::string type, expect_identifier("a node type"));
        if (cur().kind != TokenKind::LBrace)
            return error_here("expected '{' after " + type + ", got " + describe(cur()));
        if (!name.empty()) {
            Parsed p;
            p.kind = DefKind::Verbatim;
            p.type = type;
            p.name = name;
            define(std::move(p), at);
        }
        return skip_balanced(true, type);
    }

    // Where element i of an index field is: re-scan the field from its start.
    // Streaming: the bytes are read again when the source can be reopened (files,
    // memory); otherwise (stdin, pipes) the field's start is the location.
    SourceLocation locate_index(const FieldStart& start, std::size_t i) const {
        const SourceLocation field{ctx_.name, start.line, start.column, start.offset, true};
        const std::unique_ptr<ByteSource> again = source_.reopen();
        if (!again) return field;
        Tokenizer t(*again, ctx_, kDefaultWindowBytes, start.offset, start.line, start.column);
        t.set_block_comments(format_ == Format::X3dv);
        if (!t.advance()) return field;
        if (t.current().kind == TokenKind::LBracket && !t.advance()) return field;
        for (std::size_t k = 0; k < i; ++k)
            if (!t.advance() || t.current().kind != TokenKind::Number) break;
        return t.where(t.current());
    }

    // ---- statements ---------------------------------------------------------

    // One statement at top level or inside a children list.
    Status parse_statement(std::vector<std::uint32_t>& into, bool top_level) {
        const Token t = cur();
        if (t.kind != TokenKind::Identifier)
            return error_here("expected a node or statement, got " + describe(t));
        if (t.is("PROTO") || t.is("EXTERNPROTO")) return parse_proto(into);
        if (t.is("ROUTE")) return parse_route(into);
        if (t.is("IMPORT") || t.is("EXPORT")) return parse_import_export(into);
        if (top_level && (t.is("PROFILE") || t.is("COMPONENT") || t.is("META") || t.is("UNIT")))
            return parse_x3d_header_statement(into);
        MESHPOST_ASSIGN_OR_RETURN(const Parsed p, parse_node(true));
        return add_child(p, into, t);
    }

    // VRML97 A.3 nodeBodyElement: ROUTE, PROTO and EXTERNPROTO statements may stand among
    // a node's fields. They are kept at the top level: each PROTO before the top-level
    // statement that held it (so it precedes its instances), each ROUTE after it (so
    // both of its nodes are defined first).
    static bool is_body_statement(const Token& t) {
        return t.is("ROUTE") || t.is("PROTO") || t.is("EXTERNPROTO");
    }

    [[gnu::noinline]] Status parse_body_statement() {
        if (cur().is("ROUTE")) return parse_route(hoisted_routes_);
        return parse_proto(hoisted_protos_);
    }

    void flush_hoisted(std::size_t statement_start) {
        auto& roots = scene_.roots;
        const auto at = roots.begin() + static_cast<std::ptrdiff_t>(statement_start);
        roots.insert(at, hoisted_protos_.begin(), hoisted_protos_.end());
        roots.insert(roots.end(), hoisted_routes_.begin(), hoisted_routes_.end());
        hoisted_protos_.clear();
        hoisted_routes_.clear();
    }

    [[gnu::noinline]] Status add_child(const Parsed& p, std::vector<std::uint32_t>& into,
                                       const Token& at) {
        if (!SceneBuilder::add_child(p, into))
            ctx_.report(Diagnostic::Kind::Loss, p.type + " is not a child node; dropped",
                        where(at));
        return Ok{};
    }

    [[gnu::noinline]] std::uint32_t add_verbatim(const std::string& type, const std::string& name,
                                                 std::string text, const Token& at) {
        Node node;
        set_type(node, type);
        node.name = name;
        if (format_ == Format::X3dv) strip_block_comments(text);
        const SourceLocation l = where(at);
        node.verbatim = Verbatim{verbatim_syntax(), std::move(text), l.line, l.column};
        return add_node(std::move(node));
    }

    // The face sets (IndexedFaceSet, the X3D triangle and quad sets) written literally in
    // the kept text of node `node` (a PROTO declaration, or a PROTO instance): each one
    // whose text holds no IS, DEF or USE is read as a shape of that node, so it is refined
    // where its data lives (in the PROTO body once for every instance, or in the
    // instance's field values). The writers put it back at its place in the text, as an
    // IndexedFaceSet (Node::extras_json "x3d_ifs_spans": the byte range of each, in the
    // order of Node::shapes). One that does not read stays as written. Returns how many
    // were taken.
    [[gnu::noinline]] Result<std::size_t> take_literal_face_sets(std::uint32_t node) {
        const std::string text = scene_.nodes[node].verbatim->text;
        Diagnostics local;
        const ReadContext quiet{ctx_.name, {}, nullptr, &local};
        Tokenizer look(text, quiet);
        std::string spans;
        std::size_t taken = 0;
        std::string previous;
        if (!look.advance()) return taken;
        while (look.current().kind != TokenKind::End) {
            const Token t = look.current();
            if (!look.advance()) return taken;
            if (t.kind != TokenKind::Identifier || !is_mesh_geometry(t.text) || previous == "USE" ||
                look.current().kind != TokenKind::LBrace) {
                previous = t.text;
                continue;
            }
            previous.clear();
            std::size_t depth = 0;
            bool literal = true;
            std::size_t end = 0;
            do {
                const Token& u = look.current();
                if (u.kind == TokenKind::End) return taken;
                if (u.kind == TokenKind::LBrace || u.kind == TokenKind::LBracket) ++depth;
                if (u.kind == TokenKind::RBrace || u.kind == TokenKind::RBracket) --depth;
                if (u.is("IS") || u.is("DEF") || u.is("USE") || u.is("PROTO") || u.is("ROUTE"))
                    literal = false;
                end = u.end();
                if (!look.advance()) return taken;
            } while (depth > 0);
            if (!literal) continue;
            const std::string_view ifs = std::string_view(text).substr(t.offset, end - t.offset);
            std::string doc = format_ == Format::X3dv ? "#X3D V3.0 utf8\n" : "#VRML V2.0 utf8\n";
            doc.append("Shape { geometry ").append(ifs).append(" }\n");
            Result<Scene> one = parse_vrml(doc, format_, quiet);
            if (!one || one->shapes.size() != 1 ||
                one->shapes[0].mode != PrimitiveMode::Triangles ||
                one->shapes[0].mesh.indices.empty())
                continue;
            Shape shape = std::move(one->shapes[0]);
            shape.name.clear();
            shape.coord_name.clear();
            shape.extras_json.clear();
            shape.material = -1;
            const auto index = static_cast<std::uint32_t>(scene_.shapes.size());
            scene_.shapes.push_back(std::move(shape));
            scene_.nodes[node].shapes.push_back(index);
            spans += (spans.empty() ? "" : ",") + std::string("[") + std::to_string(t.offset) +
                     "," + std::to_string(end - t.offset) + "]";
            ++taken;
            MESHPOST_TRY(shape_done(index));
        }
        if (taken > 0) scene_.nodes[node].extras_json = "{\"x3d_ifs_spans\":[" + spans + "]}";
        return taken;
    }

    // Ends a capture begun at a statement's first token, up to the last token read.
    [[gnu::noinline]] std::string captured(std::uint32_t id) {
        std::string text;
        tok_.end_capture(id, tok_.previous_end(), text);
        return text;
    }

    [[gnu::noinline]] Status parse_proto(std::vector<std::uint32_t>& into) {
        const Token start = cur();
        const std::uint32_t cap = tok_.begin_capture();
        const bool external = start.is("EXTERNPROTO");
        std::size_t geometry = 0;
        MESHPOST_TRY(tok_.advance());
        MESHPOST_ASSIGN_OR_RETURN(const std::string name, expect_identifier("a PROTO name"));
        if (cur().kind != TokenKind::LBracket)
            return error_here("expected '[' of the PROTO interface, got " + describe(cur()));
        MESHPOST_TRY(skip_balanced(false, std::string(start.text) + " " + name));
        if (external) {
            MESHPOST_TRY(discard(parse_mf_string()));
        } else {
            if (cur().kind != TokenKind::LBrace)
                return error_here("expected '{' of the PROTO body, got " + describe(cur()));
            const std::size_t seen = geometry_seen_;
            MESHPOST_TRY(skip_balanced(false, "PROTO " + name));
            geometry = geometry_seen_ - seen;
        }
        protos_.insert(name);
        into.push_back(add_verbatim(start.text, name, captured(cap), start));
        if (!external) {
            MESHPOST_ASSIGN_OR_RETURN(const std::size_t taken, take_literal_face_sets(into.back()));
            count_unrefined("PROTO " + name, geometry - std::min(geometry, taken), where(start));
        }
        note_passthrough(std::string(start.text), Diagnostic::Kind::Note,
                         external ? "passed through verbatim (url not fetched)"
                                  : "passed through verbatim (not expanded)",
                         where(start));
        return Ok{};
    }

    [[gnu::noinline]] Status parse_route(std::vector<std::uint32_t>& into) {
        const Token start = cur();
        const std::uint32_t cap = tok_.begin_capture();
        MESHPOST_TRY(tok_.advance());
        for (int side = 0; side < 2; ++side) {
            MESHPOST_TRY(discard(expect_identifier("a node name in ROUTE")));
            MESHPOST_TRY(expect(TokenKind::Period, "'.' in ROUTE"));
            MESHPOST_TRY(discard(expect_identifier("a field name in ROUTE")));
            if (side == 0) {
                if (!cur().is("TO"))
                    return error_here("expected TO in ROUTE, got " + describe(cur()));
                MESHPOST_TRY(tok_.advance());
            }
        }
        into.push_back(add_verbatim("ROUTE", "", captured(cap), start));
        note_passthrough("ROUTE", Diagnostic::Kind::Note, "passed through verbatim", where(start));
        return Ok{};
    }

    [[gnu::noinline]] Status parse_import_export(std::vector<std::uint32_t>& into) {
        const Token start = cur();
        const std::uint32_t cap = tok_.begin_capture();
        const bool import = start.is("IMPORT");
        MESHPOST_TRY(tok_.advance());
        MESHPOST_TRY(discard(expect_identifier("a name")));
        if (import) {
            MESHPOST_TRY(expect(TokenKind::Period, "'.' in IMPORT"));
            MESHPOST_TRY(discard(expect_identifier("an exported name")));
        }
        if (cur().is("AS")) {
            MESHPOST_TRY(tok_.advance());
            MESHPOST_TRY(discard(expect_identifier("a name after AS")));
        }
        into.push_back(add_verbatim(start.text, "", captured(cap), start));
        note_passthrough(std::string(start.text), Diagnostic::Kind::Note, "passed through verbatim",
                         where(start));
        return Ok{};
    }

    [[gnu::noinline]] Status parse_x3d_header_statement(std::vector<std::uint32_t>& into) {
        const Token start = cur();
        if (format_ != Format::X3dv)
            return error_here(std::string(start.text) + " is an X3D statement, not VRML97");
        const std::uint32_t cap = tok_.begin_capture();
        MESHPOST_TRY(tok_.advance());
        if (start.is("PROFILE")) {
            MESHPOST_TRY(discard(expect_identifier("a profile name")));
        } else if (start.is("COMPONENT")) {
            MESHPOST_ASSIGN_OR_RETURN(const std::string name,
                                      expect_identifier("a component name"));
            MESHPOST_TRY(component_level(name));
        } else if (start.is("META")) {
            MESHPOST_TRY(expect(TokenKind::String, "a META name string"));
            MESHPOST_TRY(expect(TokenKind::String, "a META content string"));
        } else {  // UNIT category name factor
            MESHPOST_TRY(discard(expect_identifier("a unit category")));
            MESHPOST_TRY(discard(expect_identifier("a unit name")));
            MESHPOST_TRY(discard(parse_double()));
        }
        into.push_back(add_verbatim(start.text, "", captured(cap), start));
        return Ok{};
    }

    // `COMPONENT Name:1`: ':' is an identifier character, so the tokens may be `Name:1`,
    // `Name:` `1`, `Name` `:1` or `Name` `:` `1` (19776-2 6.3.2 allows space around ':').
    [[gnu::noinline]] Status component_level(const std::string& name) {
        const auto colon = name.find(':');
        if (colon != std::string::npos) {
            if (colon + 1 < name.size()) return Ok{};  // Name:1
            if (cur().kind != TokenKind::Number)
                return error_here("expected the level of COMPONENT " + name + ", got " +
                                  describe(cur()));
            return tok_.advance();
        }
        if (cur().is(":")) {
            MESHPOST_TRY(tok_.advance());
            if (cur().kind != TokenKind::Number)
                return error_here("expected the level of COMPONENT " + name + ", got " +
                                  describe(cur()));
            return tok_.advance();
        }
        if (cur().kind == TokenKind::Identifier && cur().text.size() > 1 && cur().text[0] == ':' &&
            std::all_of(cur().text.begin() + 1, cur().text.end(),
                        [](char c) { return c >= '0' && c <= '9'; }))
            return tok_.advance();  // Name :1
        return Ok{};                // no level (level 1)
    }

    // ---- nodes ----------------------------------------------------------------

    // USE name: the same node (grouping), a new Node for the same shape, or passthrough text.
    [[gnu::noinline]] Result<Parsed> parse_use(bool as_child) {
        const std::uint32_t cap = tok_.begin_capture();
        const Token use_token = cur();
        MESHPOST_TRY(tok_.advance());
        const Token name_token = cur();
        MESHPOST_ASSIGN_OR_RETURN(const std::string name, expect_identifier("a name after USE"));
        MESHPOST_ASSIGN_OR_RETURN(Parsed p, resolve_use(name, where(name_token), false));
        if (p.kind == DefKind::Verbatim && as_child) {
            p.index = add_verbatim(p.type.empty() ? "USE" : p.type, "", captured(cap), use_token);
            // The DEF'd node's own text rides along: the writer puts it in place of this
            // USE when the text that held the DEF was not written (a dropped metadata
            // field, a node the output encoding has no form for).
            const auto d = def_text_.find(name);
            if (d != def_text_.end())
                scene_.nodes[p.index].extra_fields = Verbatim{verbatim_syntax(), d->second};
        } else
            tok_.cancel_capture(cap);
        return p;
    }

    // A node, DEF/USE or NULL. `as_child`: create scene nodes for passthrough
    // nodes (children lists) rather than only skipping them (other fields).
    struct NodeHead {
        Token start, type_token;
        std::string def_name, type;
    };

    // `[DEF name] Type {` up to the brace, with the depth check.
    [[gnu::noinline]] Status parse_node_head(NodeHead& h) {
        h.start = cur();
        if (h.start.is("DEF")) {
            MESHPOST_TRY(tok_.advance());
            MESHPOST_ASSIGN_OR_RETURN(h.def_name, expect_identifier("a name after DEF"));
        }
        h.type_token = cur();
        MESHPOST_ASSIGN_OR_RETURN(h.type, expect_identifier("a node type"));
        if (cur().kind != TokenKind::LBrace)
            return error_here("expected '{' after " + h.type + ", got " + describe(cur()));
        if (depth_ + 1 > limits_.max_depth)
            return make_error(ErrorCode::LimitExceeded,
                              "nodes nested deeper than " + std::to_string(limits_.max_depth) +
                                  " (raise it with --max-depth)",
                              where(h.type_token));
        return Ok{};
    }

    [[gnu::noinline]] Result<Parsed> finish_node(Result<Parsed>&& r, const NodeHead& h) {
        if (!r) return std::move(r).error();
        Parsed p = std::move(r).value();
        p.type = h.type;
        p.name = h.def_name;
        if (!h.def_name.empty()) define(p, where(h.start));
        return p;
    }

    // ROBUSTNESS.md X11: a name defined again shadows the earlier node for the USEs
    // that follow (VRML97 4.6.2); that is legal but usually a mistake, so it is said.
    [[gnu::noinline]] void define(Parsed p, SourceLocation at) {
        auto [it, inserted] = defs_.try_emplace(p.name);
        if (!inserted)
            ctx_.report(Diagnostic::Kind::Warning,
                        "DEF " + p.name +
                            " is defined again; the USEs after this point refer "
                            "to the new node",
                        std::move(at));
        it->second = std::move(p);
    }

    [[gnu::noinline]] Result<Parsed> parse_null() {
        MESHPOST_TRY(tok_.advance());
        return Parsed{};
    }

    // The recursive step: kept small (ROBUSTNESS.md V7), the work is out of line.
    Result<Parsed> parse_node(bool as_child) {
        if (cur().is("NULL")) return parse_null();
        if (cur().is("USE")) return parse_use(as_child);
        NodeHead h;
        // Kept only for nodes that may be passed through as text (see wants_text).
        const std::uint32_t cap = tok_.begin_capture();
        MESHPOST_TRY(parse_node_head(h));
        if (!wants_text(h.type, as_child)) tok_.cancel_capture(cap);
        ++depth_;
        if (!h.def_name.empty()) open_defs_.insert(h.def_name);
        Result<Parsed> r =
            parse_node_body(h.type, h.def_name, h.start, h.type_token, as_child, cap);
        if (!h.def_name.empty()) open_defs_.erase(h.def_name);
        --depth_;
        return finish_node(std::move(r), h);
    }

    static bool is_interpreted(const std::string& type) {
        return is_grouping(type) || is_hanim_group(type) || type == "Shape" ||
               type == "Appearance" || type == "Material" || type == "ImageTexture" ||
               type == "TextureTransform" || type == "Coordinate" || type == "CoordinateDouble" ||
               type == "Normal" || type == "Color" || type == "ColorRGBA" ||
               type == "TextureCoordinate" || is_mesh_geometry(type);
    }

    // Whether a node's source text may be needed: passthrough children (and
    // WorldInfo, for its title), and child Shapes that may turn out not refinable.
    bool wants_text(const std::string& type, bool as_child) const {
        if (type == "Shape" && !protos_.count(type)) return as_child;
        if (is_interpreted(type) && !protos_.count(type)) return false;
        return as_child || type == "WorldInfo";
    }

    [[gnu::noinline]] Result<Parsed> parse_node_body(const std::string& type,
                                                     const std::string& def_name,
                                                     const Token& start, const Token& type_token,
                                                     bool as_child, std::uint32_t cap) {
        const Token open = cur();
        // A PROTO of a built-in node's name (X3dToVrml97 declares HAnimHumanoid, HAnimJoint,
        // ...) is an instance of the PROTO, not the built-in node.
        if (!is_interpreted(type) || protos_.count(type))
            return parse_passthrough(type, def_name, start, open, as_child, cap);
        MESHPOST_TRY(tok_.advance());  // '{'
        if (is_grouping(type) || is_hanim_group(type)) return parse_grouping(type, def_name, open);
        if (type == "Shape") return parse_shape(def_name, start, open, as_child, cap);
        if (type == "Appearance") return parse_appearance(open);
        if (type == "Material") return parse_material(def_name, open);
        if (type == "ImageTexture") return parse_image_texture(def_name, open);
        if (type == "TextureTransform") return parse_texture_transform(open);
        if (is_mesh_geometry(type)) return parse_geometry(type, open, type_token);
        return parse_vectors(type, def_name, open);
    }

    [[gnu::noinline]] Result<Parsed> parse_passthrough(const std::string& type,
                                                       const std::string& def_name,
                                                       const Token& start, const Token& open,
                                                       bool as_child, std::uint32_t cap) {
        (void)open;
        const std::size_t seen = geometry_seen_;
        MESHPOST_TRY(skip_balanced(true, type));
        std::size_t geometry = geometry_seen_ - seen;
        std::string text;
        if (wants_text(type, as_child)) tok_.end_capture(cap, tok_.previous_end(), text);
        const bool instance = protos_.count(type) != 0;
        if (type == "WorldInfo" && scene_.header_comment.empty()) {
            // Its title also becomes the scene's header comment.
            Tokenizer look(text, ctx_);
            bool after_title = false;
            while (look.advance() && look.current().kind != TokenKind::End) {
                if (after_title && look.current().kind == TokenKind::String) {
                    scene_.header_comment = decode_string(look.current());
                    break;
                }
                after_title = look.current().is("title");
            }
        }
        Parsed p;
        p.kind = DefKind::Verbatim;
        p.type = type;
        if (as_child) p.index = add_verbatim(type, def_name, std::move(text), start);
        if (as_child && instance && geometry > 0) {
            // Face sets given literally in the instance's field values (an SFNode field
            // holding an IndexedFaceSet) are refined there.
            MESHPOST_ASSIGN_OR_RETURN(const std::size_t taken, take_literal_face_sets(p.index));
            geometry -= std::min(geometry, taken);
        }
        count_unrefined(instance ? "PROTO instance " + type : type, geometry, where(start));
        if (type == "Inline")
            note_passthrough(type, Diagnostic::Kind::Note,
                             "passed through verbatim (url not followed)", where(start));
        else if (protos_.count(type))
            note_passthrough(type, Diagnostic::Kind::Note,
                             "(PROTO instances) passed through verbatim, not expanded",
                             where(start));
        else if (is_standard_passthrough(type) || type == "WorldInfo") {
            // Inside other fields the caller reports what it could not use.
            if (as_child)
                note_passthrough(type, Diagnostic::Kind::Note,
                                 "passed through verbatim (not interpreted)", where(start));
        } else
            note_passthrough(type, Diagnostic::Kind::Loss,
                             "of unknown type passed through verbatim", where(start));
        return p;
    }

    [[gnu::noinline]] Error unknown_field(const Token& field, const std::string& type) const {
        return make_error(ErrorCode::Parse,
                          "unknown field '" + std::string(field.text) + "' in " + type,
                          where(field));
    }

    [[gnu::noinline]] Status end_of_node(const Token& open, const std::string& type) {
        if (cur().kind == TokenKind::End)
            return make_error(ErrorCode::Parse,
                              "end of file inside " + type + ": '{' opened at line " +
                                  std::to_string(open.line) + " is never closed",
                              where(open));
        return Ok{};
    }

    // Loops over `name value` pairs until '}'; `field` handles one and returns
    // false for an unknown name.
    template <class F>
    Status parse_fields(const Token& open, const std::string& type, F&& field) {
        std::vector<std::string> seen;
        while (cur().kind != TokenKind::RBrace) {
            MESHPOST_TRY(end_of_node(open, type));
            if (is_body_statement(cur())) {
                MESHPOST_TRY(parse_body_statement());
                continue;
            }
            const Token name = cur();
            MESHPOST_TRY(field_name(name, type, seen));
            MESHPOST_ASSIGN_OR_RETURN(const bool known, field(name));
            if (!known) return unknown_field(name, type);
        }
        return tok_.advance();
    }

    // Checks and consumes a field name (ROBUSTNESS.md V14: a repeated field is
    // reported; the last value wins, children lists are concatenated).
    [[gnu::noinline]] Status field_name(const Token& name, const std::string& type,
                                        std::vector<std::string>& seen) {
        if (name.kind != TokenKind::Identifier)
            return error_here("expected a field name or '}' in " + type + ", got " +
                              describe(name));
        if (std::find(seen.begin(), seen.end(), name.text) != seen.end())
            ctx_.report(Diagnostic::Kind::Repair,
                        "field '" + std::string(name.text) + "' of " + type + " is given twice",
                        where(name));
        else
            seen.push_back(name.text);
        return tok_.advance();
    }

    static bool is_common_ignored(std::string_view f) {
        return f == "metadata" || f == "bboxCenter" || f == "bboxSize" || f == "visible" ||
               f == "bboxDisplay";
    }

    [[gnu::noinline]] Status parse_children(std::uint32_t node_index, const Token& field) {
        std::vector<std::uint32_t> children;
        if (cur().kind == TokenKind::LBracket) {
            const Token open = cur();
            MESHPOST_TRY(tok_.advance());
            while (cur().kind != TokenKind::RBracket) {
                if (ends_list(cur())) return unclosed(open, std::string(field.text).c_str());
                MESHPOST_TRY(parse_statement(children, false));
            }
            MESHPOST_TRY(tok_.advance());
        } else {
            MESHPOST_TRY(parse_statement(children, false));
        }
        auto& dst = scene_.nodes[node_index].children;
        dst.insert(dst.end(), children.begin(), children.end());
        return Ok{};
    }

    struct GroupState {
        std::uint32_t index = 0;
        std::array<double, 4> rotation{0, 0, 1, 0}, scale_orientation{0, 0, 1, 0};
        bool has_rotation = false, has_so = false;
        std::string extra;
        std::uint32_t extra_line = 0, extra_column = 0;  // where the first kept field starts
    };

    [[gnu::noinline]] std::uint32_t new_group_node(const std::string& type,
                                                   const std::string& name) {
        scene_.nodes.emplace_back();
        set_type(scene_.nodes.back(), type);
        scene_.nodes.back().name = name;
        return static_cast<std::uint32_t>(scene_.nodes.size() - 1);
    }

    static bool is_children_field(const std::string& type, const Token& f) {
        if (is_hanim_group(type)) return f.is(hanim_children_field(type));
        return f.is("children") || (type == "Switch" && f.is("choice")) ||
               (type == "LOD" && f.is("level"));
    }

    // Grouping nodes recurse through `children` only; every other field is read in
    // grouping_field, out of line, so each nesting level costs a small stack frame.
    [[gnu::noinline]] Result<Parsed> parse_grouping(const std::string& type,
                                                    const std::string& def_name,
                                                    const Token& open) {
        GroupState g;
        g.index = new_group_node(type, def_name);
        std::vector<std::string> seen;
        while (cur().kind != TokenKind::RBrace) {
            MESHPOST_TRY(end_of_node(open, type));
            if (is_body_statement(cur())) {
                MESHPOST_TRY(parse_body_statement());
                continue;
            }
            const Token f = cur();
            // Switch/LOD/... fields are kept as text (extra_fields) from their name on.
            const std::uint32_t cap = tok_.begin_capture();
            MESHPOST_TRY(field_name(f, type, seen));
            if (is_children_field(type, f)) {
                tok_.cancel_capture(cap);
                MESHPOST_TRY(parse_children(g.index, f));
                continue;
            }
            const bool first_extra = g.extra.empty();
            MESHPOST_TRY(grouping_field(type, f, g, cap));
            tok_.cancel_capture(cap);
            if (first_extra && !g.extra.empty()) {
                const SourceLocation at = where(f);
                g.extra_line = at.line;
                g.extra_column = at.column;
            }
        }
        MESHPOST_TRY(tok_.advance());
        Node& n = scene_.nodes[g.index];
        if (g.has_rotation) n.transform.rotation = axis_angle_to_quaternion(g.rotation);
        if (g.has_so) n.transform.scale_orientation = axis_angle_to_quaternion(g.scale_orientation);
        if (!g.extra.empty()) {
            if (format_ == Format::X3dv) strip_block_comments(g.extra);
            n.extra_fields =
                Verbatim{verbatim_syntax(), std::move(g.extra), g.extra_line, g.extra_column};
        }
        return Parsed{DefKind::SceneNode, g.index, type, def_name};
    }

    [[gnu::noinline]] Status grouping_field(const std::string& type, const Token& f, GroupState& g,
                                            std::uint32_t cap) {
        auto known = [&]() -> Result<bool> {
            Transform& tr = scene_.nodes[g.index].transform;
            if (is_common_ignored(f.text) || f.is("addChildren") || f.is("removeChildren")) {
                MESHPOST_TRY(skip_value());
                return true;
            }
            const bool hanim = is_hanim_group(type);
            if (type == "Transform" || (hanim && type != "HAnimSegment")) {
                if (f.is("translation")) {
                    MESHPOST_ASSIGN_OR_RETURN(tr.translation, parse_doubles<3>());
                    return true;
                }
                if (f.is("center")) {
                    MESHPOST_ASSIGN_OR_RETURN(tr.center, parse_doubles<3>());
                    return true;
                }
                if (f.is("scale")) {
                    MESHPOST_ASSIGN_OR_RETURN(tr.scale, parse_doubles<3>());
                    return true;
                }
                if (f.is("rotation")) {
                    MESHPOST_ASSIGN_OR_RETURN(g.rotation, parse_doubles<4>());
                    g.has_rotation = true;
                    return true;
                }
                if (f.is("scaleOrientation")) {
                    MESHPOST_ASSIGN_OR_RETURN(g.scale_orientation, parse_doubles<4>());
                    g.has_so = true;
                    return true;
                }
                if (!hanim) return false;
            }
            if (hanim) {
                // Every other H-Anim field is kept as text (a skin stays unrefined, said).
                const std::size_t seen = geometry_seen_;
                const Token at = cur();
                MESHPOST_TRY(skip_kept_value());
                count_unrefined(type + "." + std::string(f.text), geometry_seen_ - seen, where(at));
                if (!g.extra.empty()) g.extra += ' ';
                g.extra += captured(cap);
                return true;
            }
            static const std::map<std::string_view, std::set<std::string_view>> kExtra = {
                {"Collision", {"collide", "proxy", "enabled"}},
                {"Anchor",
                 {"url", "description", "parameter", "autoRefresh", "autoRefreshTimeLimit",
                  "load"}},
                {"Billboard", {"axisOfRotation"}},
                {"Switch", {"whichChoice"}},
                {"LOD", {"center", "range", "forceTransitions"}},
            };
            const auto it = kExtra.find(type);
            if (it == kExtra.end() || !it->second.count(f.text)) return false;
            MESHPOST_TRY(skip_value());
            if (!g.extra.empty()) g.extra += ' ';
            g.extra += captured(cap);
            return true;
        };
        MESHPOST_ASSIGN_OR_RETURN(const bool ok, known());
        if (!ok) return unknown_field(f, type);
        return Ok{};
    }

    [[gnu::noinline]] Result<Parsed> parse_shape(const std::string& def_name, const Token& start,
                                                 const Token& open, bool as_child,
                                                 std::uint32_t cap) {
        // The text is kept until the geometry has its coord (then the Shape will be
        // refined, or the read fails): memory stays bounded by the window.
        const std::uint32_t saved_capture =
            std::exchange(shape_capture_, as_child ? cap : kNoCapture);
        std::int32_t material = -1;
        std::optional<Parsed> geometry;
        std::string geometry_type;
        bool geometry_is_use = false;
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is("appearance")) {
                const Token at = cur();
                MESHPOST_ASSIGN_OR_RETURN(const Parsed p, parse_node(false));
                if (p.kind == DefKind::Appearance) {
                    material = appearances_[p.index];
                } else if (p.kind != DefKind::Null) {
                    ctx_.report(Diagnostic::Kind::Loss,
                                "appearance " + p.type + " is not an Appearance; ignored",
                                where(at));
                }
                return true;
            }
            if (f.is("geometry")) {
                geometry_is_use = cur().is("USE");
                MESHPOST_ASSIGN_OR_RETURN(geometry, parse_node(false));
                geometry_type = geometry->type;
                return true;
            }
            if (is_common_ignored(f.text) || f.is("castShadow")) {
                MESHPOST_TRY(skip_value());
                return true;
            }
            return false;
        };
        MESHPOST_TRY(parse_fields(open, "Shape", on_field));
        shape_capture_ = saved_capture;
        const bool ok =
            geometry && geometry->kind == DefKind::Geometry && geometries_[geometry->index].ok;
        if (!ok) {
            // Not a mesh we refine (Box, Text, IndexedLineSet, no geometry...): keep it whole.
            const std::string why =
                !geometry || geometry->kind == DefKind::Null ? std::string("without geometry")
                : geometry->kind == DefKind::Geometry
                    ? geometries_[geometry->index].why
                    : "with " +
                          (geometry_type.empty() ? std::string("unsupported") : geometry_type) +
                          " geometry";
            Parsed p;
            p.kind = DefKind::Verbatim;
            p.type = "Shape";
            if (as_child) {
                std::string text;
                if (!tok_.end_capture(cap, tok_.previous_end(), text))
                    return make_error(ErrorCode::Unsupported,
                                      "Shape " + why +
                                          " cannot be passed through: its text was released when "
                                          "an earlier geometry field had coordinates",
                                      where(start));
                p.index = add_verbatim("Shape", def_name, std::move(text), start);
            }
            note_passthrough("Shape " + why, Diagnostic::Kind::Note,
                             "passed through verbatim (not refined)", where(start));
            return p;
        }
        tok_.cancel_capture(cap);
        const std::uint32_t added =
            add_shape(*geometry, geometry_is_use, def_name, material, ctx_, where(start), false);
        MESHPOST_TRY(shape_done(added));
        return Parsed{DefKind::ShapeNode, added, "Shape", def_name};
    }

    // ReadOptions::on_shape, then the mesh is released unless kept.
    [[gnu::noinline]] Status shape_done(std::uint32_t index) {
        const ReadOptions* o = ctx_.options;
        if (!o || !o->on_shape) return Ok{};
        MESHPOST_TRY(o->on_shape(scene_, index));
        if (!o->keep_shape_meshes) scene_.shapes[index].mesh = Mesh{};
        return Ok{};
    }

    [[gnu::noinline]] Result<Parsed> parse_appearance(const Token& open) {
        std::int32_t material_node = -1, texture = -1;
        std::optional<std::array<float, 9>> transform;
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is("material") || f.is("texture") || f.is("textureTransform")) {
                const Token at = cur();
                MESHPOST_ASSIGN_OR_RETURN(const Parsed p, parse_node(false));
                if (p.kind == DefKind::Null) return true;
                if (f.is("material") && p.kind == DefKind::Material)
                    material_node = static_cast<std::int32_t>(p.index);
                else if (f.is("texture") && p.kind == DefKind::Texture)
                    texture = static_cast<std::int32_t>(p.index);
                else if (f.is("textureTransform") && p.kind == DefKind::TextureTransform)
                    transform = texture_transforms_[p.index];
                else
                    ctx_.report(Diagnostic::Kind::Loss,
                                std::string(f.text) + " " + p.type + " is not carried", where(at));
                return true;
            }
            if (f.is("metadata")) {
                MESHPOST_TRY(skip_value());
                return true;
            }
            // effects: Castle Game Engine's extension (Effect nodes, GLSL added to the
            // shading), as in castle-model-viewer's water_final_using_noise_from_shaders.
            if (f.is("fillProperties") || f.is("lineProperties") || f.is("shaders") ||
                f.is("pointProperties") || f.is("backMaterial") || f.is("alphaMode") ||
                f.is("alphaCutoff") || f.is("effects")) {
                ctx_.report(Diagnostic::Kind::Loss,
                            "Appearance " + std::string(f.text) + " is not carried", where(f));
                MESHPOST_TRY(skip_value());
                return true;
            }
            return false;
        };
        MESHPOST_TRY(parse_fields(open, "Appearance", on_field));
        return Parsed{DefKind::Appearance,
                      add_appearance(material_node, texture, transform),
                      "Appearance",
                      {}};
    }

    [[gnu::noinline]] Result<Parsed> parse_material(const std::string& def_name,
                                                    const Token& open) {
        Material m;
        m.name = def_name;
        m.base_color = {0.8f, 0.8f, 0.8f, 1.0f};
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is("diffuseColor")) {
                MESHPOST_ASSIGN_OR_RETURN(const auto c, parse_floats<3>());
                m.base_color[0] = c[0], m.base_color[1] = c[1], m.base_color[2] = c[2];
            } else if (f.is("transparency")) {
                MESHPOST_ASSIGN_OR_RETURN(const float t, parse_float());
                m.base_color[3] = 1.0f - t;
            } else if (f.is("emissiveColor")) {
                MESHPOST_ASSIGN_OR_RETURN(m.emissive, parse_floats<3>());
            } else if (f.is("specularColor")) {
                MESHPOST_ASSIGN_OR_RETURN(m.specular, parse_floats<3>());
            } else if (f.is("ambientIntensity")) {
                MESHPOST_ASSIGN_OR_RETURN(m.ambient_intensity, parse_float());
            } else if (f.is("shininess")) {
                MESHPOST_ASSIGN_OR_RETURN(m.shininess, parse_float());
            } else if (f.is("metadata")) {
                MESHPOST_TRY(skip_value());
            } else {
                return false;
            }
            return true;
        };
        MESHPOST_TRY(parse_fields(open, "Material", on_field));
        material_nodes_.push_back(std::move(m));
        material_scene_index_.push_back(-1);
        return Parsed{DefKind::Material, static_cast<std::uint32_t>(material_nodes_.size() - 1),
                      "Material", def_name};
    }

    [[gnu::noinline]] Result<Parsed> parse_image_texture(const std::string& def_name,
                                                         const Token& open) {
        Texture t;
        t.name = def_name;
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is("url")) {
                MESHPOST_ASSIGN_OR_RETURN(const auto urls, parse_mf_string());
                texture_url(t, urls, ctx_, where(f));
            } else if (f.is("repeatS")) {
                MESHPOST_ASSIGN_OR_RETURN(t.repeat_s, parse_bool());
            } else if (f.is("repeatT")) {
                MESHPOST_ASSIGN_OR_RETURN(t.repeat_t, parse_bool());
            } else if (f.is("metadata") || f.is("textureProperties") || f.is("description")) {
                MESHPOST_TRY(skip_value());
            } else {
                return false;
            }
            return true;
        };
        MESHPOST_TRY(parse_fields(open, "ImageTexture", on_field));
        scene_.textures.push_back(std::move(t));
        return Parsed{DefKind::Texture, static_cast<std::uint32_t>(scene_.textures.size() - 1),
                      "ImageTexture", def_name};
    }

    [[gnu::noinline]] Result<Parsed> parse_texture_transform(const Token& open) {
        std::array<double, 2> center{0, 0}, scale{1, 1}, translation{0, 0};
        double rotation = 0;
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is("center")) {
                MESHPOST_ASSIGN_OR_RETURN(center, parse_doubles<2>());
            } else if (f.is("scale")) {
                MESHPOST_ASSIGN_OR_RETURN(scale, parse_doubles<2>());
            } else if (f.is("translation")) {
                MESHPOST_ASSIGN_OR_RETURN(translation, parse_doubles<2>());
            } else if (f.is("rotation")) {
                MESHPOST_ASSIGN_OR_RETURN(rotation, parse_double());
            } else if (f.is("metadata")) {
                MESHPOST_TRY(skip_value());
            } else {
                return false;
            }
            return true;
        };
        MESHPOST_TRY(parse_fields(open, "TextureTransform", on_field));
        return Parsed{DefKind::TextureTransform,
                      add_texture_transform(center, rotation, scale, translation),
                      "TextureTransform",
                      {}};
    }

    [[gnu::noinline]] Result<Parsed> parse_vectors(const std::string& type,
                                                   const std::string& def_name, const Token& open) {
        if (type == "Coordinate" || type == "CoordinateDouble") {
            // The Shape will be refined (or the read fails): its text is not needed.
            tok_.cancel_capture(std::exchange(coord_capture_, kNoCapture));
        }
        Vectors v(type, def_name);
        const char* field = v.field();
        auto on_field = [&](const Token& f) -> Result<bool> {
            if (f.is(field)) {
                MESHPOST_TRY(parse_mf_floats(v.values, v.components, field));
                if (v.values.size() / v.components > limits_.max_vertices)
                    return make_error(
                        ErrorCode::LimitExceeded,
                        type + " has " + std::to_string(v.values.size() / v.components) +
                            " values, over the limit of " + std::to_string(limits_.max_vertices) +
                            " (--max-vertices)",
                        where(f));
                return true;
            }
            if (f.is("metadata")) {
                MESHPOST_TRY(skip_value());
                return true;
            }
            return false;
        };
        MESHPOST_TRY(parse_fields(open, type, on_field));
        return add_vectors(std::move(v));
    }

    [[gnu::noinline]] Result<Parsed> parse_geometry(const std::string& type, const Token& open,
                                                    const Token& type_token) {
        IfsInput in;
        in.node_type = type;
        in.where = where(type_token);
        const std::uint32_t shape_capture = std::exchange(shape_capture_, kNoCapture);
        Geometry g;
        g.type = type;
        const bool ifs = type == "IndexedFaceSet";
        std::vector<std::int32_t> index, counts;
        std::map<std::string, FieldStart, std::less<>> starts;
        auto on_field = [&](const Token& f) -> Result<bool> {
            const std::string_view n = f.text;
            if (n == "coord" || n == "normal" || n == "color" || n == "texCoord") {
                const Token at = cur();
                if (n == "coord") coord_capture_ = shape_capture;
                Result<Parsed> node = parse_node(false);
                coord_capture_ = kNoCapture;
                MESHPOST_ASSIGN_OR_RETURN(const Parsed p, std::move(node));
                if (p.kind == DefKind::Null) return true;
                const DefKind want = n == "coord"    ? DefKind::Coordinate
                                     : n == "normal" ? DefKind::Normal
                                     : n == "color"  ? DefKind::Color
                                                     : DefKind::TexCoord;
                if (p.kind != want) {
                    ctx_.report(Diagnostic::Kind::Loss,
                                type + " " + std::string(n) + " " + p.type + " is not carried",
                                where(at));
                    return true;
                }
                if (n == "coord") {
                    const Vectors& v = vectors_[p.index];
                    in.has_coord = true;
                    tok_.cancel_capture(shape_capture);
                    in.coord_name = v.name;
                    in.points.resize(v.values.size() / 3);
                    for (std::size_t i = 0; i < in.points.size(); ++i)
                        in.points[i] =
                            Vec3f{v.values[3 * i], v.values[3 * i + 1], v.values[3 * i + 2]};
                } else {
                    attach_channel(in, p);
                }
                return true;
            }
            if (n == "ccw") {
                MESHPOST_ASSIGN_OR_RETURN(in.ccw, parse_bool());
                return true;
            }
            if (n == "solid") {
                MESHPOST_ASSIGN_OR_RETURN(g.solid, parse_bool());
                return true;
            }
            if (n == "normalPerVertex") {
                MESHPOST_ASSIGN_OR_RETURN(in.normal.per_vertex, parse_bool());
                return true;
            }
            if (n == "colorPerVertex") {
                MESHPOST_ASSIGN_OR_RETURN(in.color.per_vertex, parse_bool());
                return true;
            }
            if (ifs && n == "convex") {
                MESHPOST_ASSIGN_OR_RETURN(in.convex, parse_bool());
                return true;
            }
            if (ifs && n == "creaseAngle") {
                MESHPOST_ASSIGN_OR_RETURN(const float a, parse_float());
                g.crease_angle = a;
                return true;
            }
            if (ifs && (n == "coordIndex" || n == "normalIndex" || n == "colorIndex" ||
                        n == "texCoordIndex")) {
                auto& dst = n == "coordIndex"    ? in.coord_index
                            : n == "normalIndex" ? in.normal.index
                            : n == "colorIndex"  ? in.color.index
                                                 : in.texcoord.index;
                FieldStart s{};
                MESHPOST_TRY(parse_mf_int32(dst, std::string(n).c_str(), &s));
                starts[std::string(n)] = s;
                return true;
            }
            if (!ifs && n == "index" && type.starts_with("Indexed")) {
                FieldStart s{};
                MESHPOST_TRY(parse_mf_int32(index, "index", &s));
                starts["index"] = s;
                return true;
            }
            if ((type == "TriangleFanSet" && n == "fanCount") ||
                (type == "TriangleStripSet" && n == "stripCount")) {
                FieldStart s{};
                MESHPOST_TRY(parse_mf_int32(counts, std::string(n).c_str(), &s));
                starts[std::string(n)] = s;
                return true;
            }
            if (n == "attrib" || n == "fogCoord") {
                ctx_.report(Diagnostic::Kind::Loss, type + " " + std::string(n) + " is not carried",
                            where(f));
                MESHPOST_TRY(skip_value());
                return true;
            }
            if (n == "metadata" || n.starts_with("set_")) {
                MESHPOST_TRY(skip_value());
                return true;
            }
            return false;
        };
        MESHPOST_TRY(parse_fields(open, type, on_field));
        std::vector<std::size_t> index_map;
        if (!ifs)
            MESHPOST_TRY(
                convert_triangle_set(type, in, index, counts, where(type_token), index_map, ctx_));
        in.locate = [this, starts, type, map = std::move(index_map)](
                        std::string_view field, std::size_t i) -> SourceLocation {
            // Non-IFS nodes were converted: their own index field is what the user wrote.
            std::string key(field);
            if (type != "IndexedFaceSet") key = type.starts_with("Indexed") ? "index" : "";
            const auto it = starts.find(key);
            if (it == starts.end()) return SourceLocation{};
            std::size_t element = i;
            if (type != "IndexedFaceSet" && type.starts_with("Indexed"))
                element = i < map.size() ? map[i] : 0;
            return locate_index(it->second, element);
        };
        MESHPOST_ASSIGN_OR_RETURN(const std::uint32_t added, add_geometry(std::move(g), in, ctx_));
        return Parsed{DefKind::Geometry, added, type, {}};
    }

    ByteSource& source_;
    Format format_;
    const ReadContext& ctx_;
    Tokenizer tok_;
    Limits limits_;
    std::uint32_t depth_ = 0;
    std::uint32_t coord_capture_ = kNoCapture;  // the same, while its coord field is read
    std::uint32_t shape_capture_ = kNoCapture;  // the Shape whose geometry is being read
    std::unordered_set<std::string> protos_;
    std::vector<std::uint32_t> hoisted_protos_, hoisted_routes_;  // see is_body_statement
    std::size_t geometry_seen_ = 0;  // geometry node types met in skipped (kept) text
    std::unordered_map<std::string, std::string> def_text_;  // DEF name -> its node's text

    void count_unrefined(const std::string& container, std::size_t geometry,
                         const SourceLocation& at) {
        if (geometry == 0) return;
        auto [it, inserted] = unrefined_.try_emplace(container);
        if (inserted) it->second.where = at;
        ++it->second.containers;
        it->second.geometry += geometry;
    }
};

// Checks the header line (ROBUSTNESS.md V1) and returns where the body starts.
Result<Format> check_header(std::string_view text, Format format, const ReadContext& ctx) {
    const std::string_view line = text.substr(0, text.find('\n'));
    if (line.starts_with("#VRML V2.0 utf8")) return Format::Vrml;
    {
        // "#VRML  V2.0\tutf8": the words of the header with other white space between them.
        std::string words;
        bool space = false;
        for (const char c : line.substr(0, 40)) {
            if (c == ' ' || c == '\t') {
                space = true;
                continue;
            }
            if (space && !words.empty()) words += ' ';
            space = false;
            words += c;
        }
        if (words.starts_with("#VRML V2.0 utf8")) {
            ctx.report(Diagnostic::Kind::Repair,
                       "header '" + std::string(line.substr(0, 40)) +
                           "' has extra white space between its words; read as #VRML V2.0 utf8",
                       ctx.at(1, 1));
            return Format::Vrml;
        }
    }
    if (line.starts_with("#VRML V1.0"))
        return make_error(ErrorCode::Unsupported,
                          "VRML 1.0 is a different grammar; only VRML97 (#VRML V2.0 utf8) is read",
                          ctx.at(1, 1));
    if (line.starts_with("#X3D V")) {
        const std::string_view v = line.substr(6);
        const bool ok = v.size() >= 8 && (v[0] == '3' || v[0] == '4') && v[1] == '.' &&
                        v[2] >= '0' && v[2] <= '9' && v.substr(3).starts_with(" utf8");
        if (!ok)
            return make_error(ErrorCode::Parse,
                              "bad X3D header '" + std::string(line.substr(0, 40)) +
                                  "' (expected #X3D V3.x utf8 or V4.x utf8)",
                              ctx.at(1, 1));
        return Format::X3dv;
    }
    (void)format;
    const bool le = text.starts_with("\xFF\xFE") || text.starts_with(std::string_view("#\0", 2));
    const bool be = text.starts_with("\xFE\xFF") || text.starts_with(std::string_view("\0#", 2));
    if (le || be)
        return make_error(ErrorCode::Parse,
                          std::string("the file is UTF-16") + (le ? "LE" : "BE") +
                              "; VRML97 and X3D classic files are UTF-8 (convert it, for "
                              "example with iconv -f UTF-16 -t UTF-8)",
                          ctx.at(1, 1));
    return make_error(ErrorCode::Parse,
                      "missing header: expected '#VRML V2.0 utf8' or '#X3D V3.x utf8'",
                      ctx.at(1, 1));
}

}  // namespace

Result<Scene> parse_vrml_stream(ByteSource& source, Format format, const ReadContext& ctx,
                                std::size_t window_bytes, VrmlStreamStats* stats) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while reading", .threw = "reader failed: "}, ctx.at(),
        [&]() -> Result<Scene> {
            // The header line decides the grammar; it is read ahead and replayed.
            std::unique_ptr<ByteSource> replay;
            std::string head;
            ByteSource* input = &source;
            if (const auto whole = source.whole()) {
                head = std::string(whole->substr(0, 64));
            } else {
                MESHPOST_ASSIGN_OR_RETURN(head, read_up_to(source, 64));
                replay = prefixed_source(head, source);
                input = replay.get();
            }
            std::size_t start = 0;
            if (std::string_view(head).starts_with("\xEF\xBB\xBF")) start = 3;
            MESHPOST_ASSIGN_OR_RETURN(
                const Format actual,
                check_header(std::string_view(head).substr(start), format, ctx));
            Parser parser(*input, actual, ctx, window_bytes, start);
            Result<Scene> r = parser.run();
            if (stats) {
                stats->bytes_read = parser.tokenizer().bytes_read();
                stats->max_window_bytes = parser.tokenizer().max_window_bytes();
                stats->max_captured_bytes = parser.tokenizer().max_captured_bytes();
            }
            return r;
        });
}

Result<Scene> parse_vrml(std::string_view text, Format format, const ReadContext& ctx) {
    const std::unique_ptr<ByteSource> source = memory_source(text);
    return parse_vrml_stream(*source, format, ctx);
}

Result<Scene> read_vrml(std::span<const std::uint8_t> bytes, Format format,
                        const ReadContext& ctx) {
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return parse_vrml(text, format, ctx);
}

}  // namespace meshpost::detail
