// SPDX-License-Identifier: Apache-2.0
// X3D XML encoding reader (ISO/IEC 19776-1) via pugixml. The same nodes as the
// classic reader, and the same IFS builder. The DOCTYPE is accepted and never
// fetched; entity declarations are rejected (ROBUSTNESS.md X1/X2). The document
// is parsed in place in our own copy so that every element and attribute pointer
// gives its byte offset, turned into line:column only when an error needs it.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <pugixml.hpp>
#include <sstream>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/math.h"
#include "core/result_guard.h"
#include "io/formats.h"
#include "io/x3d/ifs_builder.h"
#include "io/x3d/scene_builder.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ','; }

class XmlReader : private SceneBuilder {
public:
    XmlReader(std::span<const std::uint8_t> bytes, const ReadContext& ctx)
        : buffer_(bytes.begin(), bytes.end()),
          ctx_(ctx),
          limits_(ctx.options ? ctx.options->limits : Limits{}) {}

    Result<Scene> run() {
        const unsigned options = pugi::parse_default | pugi::parse_doctype;
        const pugi::xml_parse_result r =
            doc_.load_buffer_inplace(buffer_.data(), buffer_.size(), options, pugi::encoding_auto);
        if (!r)
            return make_error(ErrorCode::Parse, std::string("XML: ") + r.description(),
                              location_of_offset(
                                  static_cast<std::size_t>(std::max<std::ptrdiff_t>(r.offset, 0))));
        for (pugi::xml_node n = doc_.first_child(); n; n = n.next_sibling()) {
            if (n.type() == pugi::node_doctype) {
                const std::string_view v = n.value();
                if (v.find("<!ENTITY") != std::string_view::npos)
                    return make_error(
                        ErrorCode::Parse,
                        "X3D_DTD_ENTITY: entity declarations in the DOCTYPE are not accepted",
                        location_of(n.value() + v.find("<!ENTITY")));
            }
        }
        const pugi::xml_node x3d = doc_.document_element();
        if (std::string_view(x3d.name()) != "X3D")
            return make_error(ErrorCode::Parse,
                              "the root element is <" + std::string(x3d.name()) + ">, not <X3D>",
                              where(x3d));
        pugi::xml_node scene_el;
        std::vector<std::uint32_t> head;
        int scenes = 0;
        for (pugi::xml_node c = x3d.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_element) continue;
            const std::string_view name = c.name();
            if (name == "Scene") {
                if (++scenes == 2)
                    return make_error(ErrorCode::Parse,
                                      "a second <Scene> element (only one is allowed)", where(c));
                scene_el = c;
            } else if (name == "head") {
                for (pugi::xml_node m = c.child("meta"); m; m = m.next_sibling("meta")) {
                    const std::string_view key = m.attribute("name").value();
                    if ((key == "title" || key == "description") && scene_.header_comment.empty())
                        scene_.header_comment = m.attribute("content").value();
                }
                // component, unit and meta are kept (the writer puts them in its header);
                // the generator meta is the writer's own.
                for (pugi::xml_node h = c.first_child(); h; h = h.next_sibling()) {
                    const std::string_view hn = h.name();
                    if (hn == "meta" &&
                        std::string_view(h.attribute("name").value()) == "generator")
                        continue;
                    if (hn == "component" || hn == "unit" || hn == "meta")
                        head.push_back(add_verbatim(h,
                                                    hn == "component" ? "COMPONENT"
                                                    : hn == "unit"    ? "UNIT"
                                                                      : "META",
                                                    ""));
                }
            }
        }
        if (const char* profile = x3d.attribute("profile").value(); *profile) {
            Node node;
            set_type(node, "PROFILE");
            node.verbatim = Verbatim{Format::X3dv, std::string("PROFILE ") + profile};
            scene_.roots.push_back(add_node(std::move(node)));
        }
        scene_.roots.insert(scene_.roots.end(), head.begin(), head.end());
        if (scenes == 0)
            return make_error(ErrorCode::Parse, "no <Scene> element in <X3D>", where(x3d));
        MESHPOST_TRY(children(scene_el, scene_.roots, 1));
        report_notes(ctx_);
        return std::move(scene_);
    }

private:
    // ---- locations ------------------------------------------------------------
    SourceLocation location_of_offset(std::size_t offset) const {
        std::uint32_t line = 1, column = 1;
        const std::size_t end = std::min(offset, buffer_.size());
        for (std::size_t i = 0; i < end; ++i) {
            if (buffer_[i] == '\n') {
                ++line;
                column = 1;
            } else {
                ++column;
            }
        }
        return ctx_.at(line, column);
    }
    SourceLocation location_of(const char* p) const {
        const char* b = buffer_.data();
        if (p >= b && p < b + buffer_.size())
            return location_of_offset(static_cast<std::size_t>(p - b));
        return ctx_.at();
    }
    SourceLocation where(pugi::xml_node n) const {
        // The name sits just after '<'.
        const SourceLocation l = location_of(n.name());
        if (l.column > 1) return ctx_.at(l.line, l.column - 1);
        return l;
    }
    SourceLocation where(pugi::xml_attribute a) const { return location_of(a.value()); }

    void note(const std::string& key, Diagnostic::Kind kind, std::string what, SourceLocation at) {
        auto [it, inserted] = notes_.try_emplace(key);
        if (inserted) {
            it->second.kind = kind;
            it->second.what = std::move(what);
            it->second.where = std::move(at);
        }
        ++it->second.count;
    }

    // ---- attribute values -------------------------------------------------------
    // Splits a value into number tokens, calling f(text, pointer) for each.
    template <class F>
    Status each_token(pugi::xml_attribute a, F&& f) {
        const char* p = a.value();
        while (*p) {
            while (*p && is_space(*p)) ++p;
            if (!*p) break;
            const char* start = p;
            while (*p && !is_space(*p)) ++p;
            MESHPOST_TRY(f(std::string_view(start, static_cast<std::size_t>(p - start)), start));
        }
        return Ok{};
    }

    Error bad_number(pugi::xml_attribute a, std::string_view text, const char* at,
                     NumberError e) const {
        const std::string t(text.substr(0, 40));
        return make_error(ErrorCode::Parse,
                          std::string("attribute ") + a.name() + ": '" + t + "' " + describe(e),
                          location_of(at));
    }

    std::uint64_t max_values() const {
        return 4 * std::max<std::uint64_t>(limits_.max_vertices, limits_.max_faces) + 16;
    }

    Status floats(pugi::xml_attribute a, std::vector<float>& out, std::size_t components) {
        out.clear();
        MESHPOST_TRY(each_token(a, [&](std::string_view t, const char* at) -> Status {
            float v = 0;
            const NumberError e = parse_float(t, v);
            if (e != NumberError::None) return bad_number(a, t, at, e);
            if (out.size() >= max_values())
                return make_error(ErrorCode::LimitExceeded,
                                  std::string("attribute ") + a.name() + " has more than " +
                                      std::to_string(max_values()) + " values",
                                  location_of(at));
            out.push_back(v);
            return Ok{};
        }));
        if (out.size() % components != 0)
            return make_error(ErrorCode::Parse,
                              std::string("attribute ") + a.name() + " has " +
                                  std::to_string(out.size()) + " numbers, not a multiple of " +
                                  std::to_string(components),
                              where(a));
        return Ok{};
    }

    Status ints(pugi::xml_attribute a, std::vector<std::int32_t>& out) {
        out.clear();
        return each_token(a, [&](std::string_view t, const char* at) -> Status {
            std::int32_t v = 0;
            const NumberError e = parse_int32(t, v);
            if (e != NumberError::None) return bad_number(a, t, at, e);
            if (out.size() >= max_values())
                return make_error(ErrorCode::LimitExceeded,
                                  std::string("attribute ") + a.name() + " has more than " +
                                      std::to_string(max_values()) + " values",
                                  location_of(at));
            out.push_back(v);
            return Ok{};
        });
    }

    template <std::size_t N>
    Result<std::array<double, N>> doubles(pugi::xml_attribute a) {
        std::array<double, N> v{};
        std::size_t i = 0;
        MESHPOST_TRY(each_token(a, [&](std::string_view t, const char* at) -> Status {
            if (i >= N)
                return make_error(ErrorCode::Parse,
                                  std::string("attribute ") + a.name() + " has more than " +
                                      std::to_string(N) + " numbers",
                                  location_of(at));
            const NumberError e = parse_double(t, v[i]);
            if (e != NumberError::None) return bad_number(a, t, at, e);
            ++i;
            return Ok{};
        }));
        if (i != N)
            return make_error(ErrorCode::Parse,
                              std::string("attribute ") + a.name() + " has " + std::to_string(i) +
                                  " numbers, expected " + std::to_string(N),
                              where(a));
        return v;
    }

    Result<float> single_float(pugi::xml_attribute a) {
        std::string_view t = a.value();
        while (!t.empty() && is_space(t.front())) t.remove_prefix(1);
        while (!t.empty() && is_space(t.back())) t.remove_suffix(1);
        float v = 0;
        const NumberError e = parse_float(t, v);
        if (e != NumberError::None) return bad_number(a, t, a.value(), e);
        return v;
    }

    Result<bool> boolean(pugi::xml_attribute a) {
        std::string_view t = a.value();
        while (!t.empty() && is_space(t.front())) t.remove_prefix(1);
        while (!t.empty() && is_space(t.back())) t.remove_suffix(1);
        if (t == "true" || t == "TRUE") return true;
        if (t == "false" || t == "FALSE") return false;
        return make_error(ErrorCode::Parse,
                          std::string("attribute ") + a.name() + ": '" +
                              std::string(t.substr(0, 40)) + "' is not true or false",
                          where(a));
    }

    // MFString: '"a" "b"' (quoted, \" escapes) or a bare value.
    static std::vector<std::string> strings(pugi::xml_attribute a) {
        const std::string_view v = a.value();
        std::vector<std::string> out;
        if (v.find('"') == std::string_view::npos) {
            std::string_view t = v;
            while (!t.empty() && is_space(t.front())) t.remove_prefix(1);
            while (!t.empty() && is_space(t.back())) t.remove_suffix(1);
            if (!t.empty()) out.emplace_back(t);
            return out;
        }
        for (std::size_t i = 0; i < v.size(); ++i) {
            if (v[i] != '"') continue;
            std::string s;
            for (++i; i < v.size() && v[i] != '"'; ++i) {
                if (v[i] == '\\' && i + 1 < v.size()) ++i;
                s.push_back(v[i]);
            }
            out.push_back(std::move(s));
        }
        return out;
    }

    // ---- nodes ------------------------------------------------------------------

    std::uint32_t add_verbatim(pugi::xml_node n, const std::string& type, const std::string& name) {
        std::ostringstream s;
        n.print(s, "  ", pugi::format_raw);
        Node node;
        set_type(node, type);
        node.name = name;
        const SourceLocation l = where(n);
        node.verbatim = Verbatim{Format::X3d, s.str(), l.line, l.column};
        return add_node(std::move(node));
    }

    // The recursive step over child elements; the rest is out of line so that each
    // nesting level costs a small stack frame (ROBUSTNESS.md X3).
    Status children(pugi::xml_node parent, std::vector<std::uint32_t>& into, std::uint32_t depth) {
        const bool hanim = is_hanim_group(parent.name());
        for (pugi::xml_node c = parent.first_child(); c; c = c.next_sibling()) {
            if (hanim && c.type() == pugi::node_element &&
                !std::string_view(c.name()).starts_with("Metadata")) {
                const std::string_view container = c.attribute("containerField").value();
                if (!container.empty() && container != hanim_children_field(parent.name())) {
                    MESHPOST_TRY(keep_field_element(parent, c, container, into, depth));
                    continue;
                }
            } else if (!is_child_element(parent, c)) {
                continue;
            }
            MESHPOST_ASSIGN_OR_RETURN(const Parsed p, element(c, true, depth));
            add_child(p, c, into);
        }
        return Ok{};
    }

    // An element of an H-Anim node's other fields (joints/segments lists of USEs, a skin,
    // skinCoord, viewpoints): kept as written, in order, after the DEFs it may USE.
    [[gnu::noinline]] Status keep_field_element(pugi::xml_node parent, pugi::xml_node c,
                                                std::string_view container,
                                                std::vector<std::uint32_t>& into,
                                                std::uint32_t depth) {
        MESHPOST_TRY(check_depth(c, depth));
        const std::string def = c.attribute("DEF").value();
        if (!def.empty()) {
            Parsed p;
            p.kind = DefKind::Verbatim;
            p.type = c.name();
            p.name = def;
            defs_[p.name] = p;
        }
        register_inner_defs(c);
        count_unrefined(c, std::string(parent.name()) + "." + std::string(container));
        into.push_back(add_verbatim(c, c.name(), def));
        return Ok{};
    }

    [[gnu::noinline]] bool is_child_element(pugi::xml_node parent, pugi::xml_node c) {
        if (c.type() != pugi::node_element) return false;
        const std::string_view type = c.name();
        if (type.starts_with("Metadata")) return false;
        const std::string_view container = c.attribute("containerField").value();
        if (!container.empty() && container != "children" &&
            parent.name() != std::string_view("Scene")) {
            note(std::string(type) + " containerField='" + std::string(container) + "'",
                 Diagnostic::Kind::Loss, "in a grouping node is not carried", where(c));
            return false;
        }
        return true;
    }

    [[gnu::noinline]] void add_child(const Parsed& p, pugi::xml_node c,
                                     std::vector<std::uint32_t>& into) {
        if (!SceneBuilder::add_child(p, into))
            ctx_.report(Diagnostic::Kind::Loss, p.type + " is not a child node; dropped", where(c));
    }

    // The recursive step: structure only; checks, USE and DEF bookkeeping out of line.
    Result<Parsed> element(pugi::xml_node n, bool as_child, std::uint32_t depth) {
        if (depth > limits_.max_depth) return depth_error(n);
        if (n.attribute("USE")) return use(n, as_child);
        check_container_field(n);
        const std::string def = n.attribute("DEF").value();
        if (!def.empty()) open_defs_.insert(def);
        Result<Parsed> r = element_body(n, n.name(), def, as_child, depth);
        if (!def.empty()) open_defs_.erase(def);
        return finish(std::move(r), n, def);
    }

    [[gnu::noinline]] Error depth_error(pugi::xml_node n) const {
        return make_error(ErrorCode::LimitExceeded,
                          "elements nested deeper than " + std::to_string(limits_.max_depth) +
                              " (raise it with --max-depth)",
                          where(n));
    }

    // ROBUSTNESS.md X8. The field a node of a known type fills when containerField
    // is absent (X3D 4.3.2); empty for children nodes, which is_child_element checks.
    static std::string_view default_container(std::string_view type) {
        if (type == "Coordinate" || type == "CoordinateDouble") return "coord";
        if (type == "Normal") return "normal";
        if (type == "Color" || type == "ColorRGBA") return "color";
        if (type == "TextureCoordinate") return "texCoord";
        if (type == "Appearance") return "appearance";
        if (type == "Material") return "material";
        if (type == "ImageTexture") return "texture";
        if (type == "TextureTransform") return "textureTransform";
        if (is_mesh_geometry(type)) return "geometry";
        return {};
    }

    // A containerField that names another field than the one the node is used as:
    // meshpost places nodes by their type, and says so.
    [[gnu::noinline]] void check_container_field(pugi::xml_node n) {
        const pugi::xml_attribute a = n.attribute("containerField");
        if (!a) return;
        const std::string_view want = default_container(n.name());
        if (want.empty() || want == a.value()) return;
        ctx_.report(Diagnostic::Kind::Warning,
                    std::string("<") + n.name() + " containerField='" + a.value() +
                        "'> does not fit; it is used as its type's field '" + std::string(want) +
                        "'",
                    where(a));
    }

    [[gnu::noinline]] Result<Parsed> use(pugi::xml_node n, bool as_child) {
        const pugi::xml_attribute attr = n.attribute("USE");
        // X3D 4.4.3.3: a USE element carries nothing but USE and containerField (and
        // class/id); other attributes are ignored, which may not be what was meant.
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view an = a.name();
            if (an == "USE" || an == "containerField" || an == "class" || an == "id" ||
                an.starts_with("xmlns"))
                continue;
            ctx_.report(Diagnostic::Kind::Warning,
                        std::string("<") + n.name() + " USE='" + attr.value() +
                            "'> also has the attribute " + std::string(an) +
                            ", which a USE ignores",
                        where(a));
        }
        const std::string name = attr.value();
        MESHPOST_ASSIGN_OR_RETURN(Parsed p, resolve_use(name, where(attr), true));
        if (p.kind == DefKind::Verbatim && as_child) p.index = add_verbatim(n, n.name(), "");
        return p;
    }

    [[gnu::noinline]] Result<Parsed> finish(Result<Parsed>&& r, pugi::xml_node n,
                                            const std::string& def) {
        if (!r) return std::move(r).error();
        Parsed p = std::move(r).value();
        p.type = n.name();
        p.name = def;
        if (!def.empty()) {
            if (defs_.count(def))
                ctx_.report(Diagnostic::Kind::Warning,
                            "DEF='" + def +
                                "' is defined again; the USEs after this point refer to the new "
                                "node",
                            where(n));
            defs_[def] = p;
        }
        return p;
    }

    void register_inner_defs(pugi::xml_node n) {
        // DEF names inside a passthrough subtree, so later USEs of them resolve.
        for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_element) continue;
            if (std::string_view(c.name()) == "ProtoBody") continue;  // its own scope
            if (const pugi::xml_attribute d = c.attribute("DEF")) {
                Parsed p;
                p.kind = DefKind::Verbatim;
                p.type = c.name();
                p.name = d.value();
                defs_[p.name] = p;
            }
            register_inner_defs(c);
        }
    }

    [[gnu::noinline]] Result<Parsed> element_body(pugi::xml_node n, const std::string& type,
                                                  const std::string& def, bool as_child,
                                                  std::uint32_t depth) {
        if (is_grouping(type) || is_hanim_group(type)) return grouping(n, type, def, depth);
        if (type == "Shape") return shape(n, def, as_child, depth);
        if (type == "Appearance") return appearance(n, depth);
        if (type == "Material") return material(n, def);
        if (type == "ImageTexture") return image_texture(n, def);
        if (type == "TextureTransform") return texture_transform(n);
        if (type == "Coordinate" || type == "CoordinateDouble" || type == "Normal" ||
            type == "Color" || type == "ColorRGBA" || type == "TextureCoordinate")
            return vectors(n, type, def);
        if (is_mesh_geometry(type)) return geometry(n, type, depth);
        return passthrough(n, type, def, as_child, depth);
    }

    [[gnu::noinline]] Result<Parsed> passthrough(pugi::xml_node n, const std::string& type,
                                                 const std::string& def, bool as_child,
                                                 std::uint32_t depth) {
        // Passthrough. Bound the depth of what we keep too (pugixml itself is iterative).
        MESHPOST_TRY(check_depth(n, depth));
        if (def.empty() || type != "ProtoDeclare") register_inner_defs(n);
        count_unrefined(n, type);
        if (type == "WorldInfo" && scene_.header_comment.empty())
            scene_.header_comment = n.attribute("title").value();
        Parsed p;
        p.kind = DefKind::Verbatim;
        p.type = type;
        if (as_child) {
            p.index = add_verbatim(n, type, def);
            const bool proto =
                type == "ProtoDeclare" || type == "ExternProtoDeclare" || type == "ProtoInstance";
            note(type, Diagnostic::Kind::Note,
                 type == "Inline" ? "passed through verbatim (url not followed)"
                 : proto          ? "passed through verbatim (not expanded)"
                                  : "passed through verbatim (not interpreted)",
                 where(n));
        }
        return p;
    }

    // Geometry nodes inside a kept element (iterative: depth is checked, not trusted).
    void count_unrefined(pugi::xml_node n, const std::string& type) {
        std::size_t geometry = 0;
        std::vector<pugi::xml_node> stack{n};
        while (!stack.empty()) {
            const pugi::xml_node e = stack.back();
            stack.pop_back();
            for (pugi::xml_node c = e.first_child(); c; c = c.next_sibling()) {
                if (c.type() != pugi::node_element) continue;
                if (is_mesh_geometry(c.name()) && !c.attribute("USE")) ++geometry;
                stack.push_back(c);
            }
        }
        if (geometry == 0) return;
        const std::string key =
            type == "ProtoDeclare"    ? "PROTO " + std::string(n.attribute("name").value())
            : type == "ProtoInstance" ? "PROTO instance " + std::string(n.attribute("name").value())
                                      : type;
        auto [it, inserted] = unrefined_.try_emplace(key);
        if (inserted) it->second.where = where(n);
        ++it->second.containers;
        it->second.geometry += geometry;
    }

    Status check_depth(pugi::xml_node n, std::uint32_t depth) {
        // Iterative walk: no recursion on untrusted depth.
        std::vector<std::pair<pugi::xml_node, std::uint32_t>> stack{{n, depth}};
        while (!stack.empty()) {
            auto [e, d] = stack.back();
            stack.pop_back();
            if (d > limits_.max_depth)
                return make_error(ErrorCode::LimitExceeded,
                                  "elements nested deeper than " +
                                      std::to_string(limits_.max_depth) +
                                      " (raise it with --max-depth)",
                                  where(e));
            for (pugi::xml_node c = e.first_child(); c; c = c.next_sibling())
                if (c.type() == pugi::node_element) stack.emplace_back(c, d + 1);
        }
        return Ok{};
    }

    void unknown_attribute(pugi::xml_attribute a, const std::string& type) {
        note(type + " attribute " + a.name(), Diagnostic::Kind::Loss, "ignored (not carried)",
             where(a));
    }

    static bool is_common_attribute(std::string_view a) {
        return a == "DEF" || a == "USE" || a == "containerField" || a == "class" || a == "id" ||
               a == "style" || a == "bboxCenter" || a == "bboxSize" || a == "visible" ||
               a == "bboxDisplay" || a.starts_with("xmlns") || a.starts_with("xsd:");
    }

    [[gnu::noinline]] Result<std::uint32_t> grouping_node(pugi::xml_node n, const std::string& type,
                                                          const std::string& def) {
        Node node;
        set_type(node, type);
        node.name = def;
        std::string extra;
        static const std::map<std::string_view, std::vector<std::string_view>> kExtra = {
            {"Collision", {"collide", "enabled"}},
            {"Anchor",
             {"url", "description", "parameter", "autoRefresh", "autoRefreshTimeLimit", "load"}},
            {"Billboard", {"axisOfRotation"}},
            {"Switch", {"whichChoice"}},
            {"LOD", {"center", "range", "forceTransitions"}},
        };
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name)) continue;
            Transform& t = node.transform;
            const bool hanim = is_hanim_group(type);
            if (type == "Transform" || (hanim && type != "HAnimSegment")) {
                if (name == "translation") {
                    MESHPOST_ASSIGN_OR_RETURN(t.translation, doubles<3>(a));
                    continue;
                }
                if (name == "center") {
                    MESHPOST_ASSIGN_OR_RETURN(t.center, doubles<3>(a));
                    continue;
                }
                if (name == "scale") {
                    MESHPOST_ASSIGN_OR_RETURN(t.scale, doubles<3>(a));
                    continue;
                }
                if (name == "rotation" || name == "scaleOrientation") {
                    MESHPOST_ASSIGN_OR_RETURN(const auto r, doubles<4>(a));
                    (name == "rotation" ? t.rotation : t.scale_orientation) =
                        axis_angle_to_quaternion(r);
                    continue;
                }
            }
            const auto it = kExtra.find(type);
            if (hanim || (it != kExtra.end() && std::find(it->second.begin(), it->second.end(),
                                                          name) != it->second.end())) {
                std::ostringstream s;
                s << name << "='";
                for (const char* p = a.value(); *p; ++p) {
                    if (*p == '\'')
                        s << "&apos;";
                    else if (*p == '&')
                        s << "&amp;";
                    else if (*p == '<')
                        s << "&lt;";
                    else
                        s << *p;
                }
                s << "'";
                if (!extra.empty()) extra += ' ';
                extra += s.str();
                continue;
            }
            unknown_attribute(a, type);
        }
        if (!extra.empty()) {
            const SourceLocation at = where(n);
            node.extra_fields = Verbatim{Format::X3d, std::move(extra), at.line, at.column};
        }
        return add_node(std::move(node));
    }

    Result<Parsed> grouping(pugi::xml_node n, const std::string& type, const std::string& def,
                            std::uint32_t depth) {
        MESHPOST_ASSIGN_OR_RETURN(const std::uint32_t index, grouping_node(n, type, def));
        std::vector<std::uint32_t> kids;
        MESHPOST_TRY(children(n, kids, depth + 1));
        scene_.nodes[index].children = std::move(kids);
        return Parsed{DefKind::SceneNode, index, type, def};
    }

    [[gnu::noinline]] Result<Parsed> shape(pugi::xml_node n, const std::string& def, bool as_child,
                                           std::uint32_t depth) {
        std::int32_t material_index = -1;
        std::optional<Parsed> geom;
        bool geometry_is_use = false;
        std::string geometry_type;
        for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_element) continue;
            const std::string_view t = c.name();
            if (t.starts_with("Metadata")) continue;
            const std::string_view container = c.attribute("containerField").value();
            if (t == "Appearance" || container == "appearance") {
                MESHPOST_ASSIGN_OR_RETURN(const Parsed p, element(c, false, depth + 1));
                if (p.kind == DefKind::Appearance)
                    material_index = appearances_[p.index];
                else if (p.kind != DefKind::Null)
                    ctx_.report(Diagnostic::Kind::Loss, "appearance " + p.type + " is not carried",
                                where(c));
                continue;
            }
            if (geom) {
                ctx_.report(Diagnostic::Kind::Loss,
                            "Shape has a second geometry <" + std::string(t) + ">; ignored",
                            where(c));
                continue;
            }
            geometry_is_use = static_cast<bool>(c.attribute("USE"));
            geometry_type = std::string(t);
            MESHPOST_ASSIGN_OR_RETURN(geom, element(c, false, depth + 1));
        }
        const bool ok = geom && geom->kind == DefKind::Geometry && geometries_[geom->index].ok;
        if (!ok) {
            const std::string why = !geom ? std::string("without geometry")
                                    : geom->kind == DefKind::Geometry
                                        ? geometries_[geom->index].why
                                        : "with " + geometry_type + " geometry";
            Parsed p;
            p.kind = DefKind::Verbatim;
            p.type = "Shape";
            if (as_child) p.index = add_verbatim(n, "Shape", def);
            note("Shape " + why, Diagnostic::Kind::Note, "passed through verbatim (not refined)",
                 where(n));
            return p;
        }
        const std::uint32_t added =
            add_shape(*geom, geometry_is_use, def, material_index, ctx_, where(n), true);
        return Parsed{DefKind::ShapeNode, added, "Shape", def};
    }

    [[gnu::noinline]] Result<Parsed> appearance(pugi::xml_node n, std::uint32_t depth) {
        std::int32_t material_node = -1, texture = -1;
        std::optional<std::array<float, 9>> transform;
        for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_element) continue;
            const std::string_view t = c.name();
            if (t.starts_with("Metadata")) continue;
            MESHPOST_ASSIGN_OR_RETURN(const Parsed p, element(c, false, depth + 1));
            if (p.kind == DefKind::Material)
                material_node = static_cast<std::int32_t>(p.index);
            else if (p.kind == DefKind::Texture)
                texture = static_cast<std::int32_t>(p.index);
            else if (p.kind == DefKind::TextureTransform)
                transform = texture_transforms_[p.index];
            else if (p.kind != DefKind::Null)
                ctx_.report(Diagnostic::Kind::Loss,
                            "Appearance " + std::string(t) + " is not carried", where(c));
        }
        return Parsed{DefKind::Appearance,
                      add_appearance(material_node, texture, transform),
                      "Appearance",
                      {}};
    }

    [[gnu::noinline]] Result<Parsed> material(pugi::xml_node n, const std::string& def) {
        Material m;
        m.name = def;
        m.base_color = {0.8f, 0.8f, 0.8f, 1.0f};
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name)) continue;
            if (name == "diffuseColor") {
                MESHPOST_ASSIGN_OR_RETURN(const auto c, color3(a));
                m.base_color[0] = c[0], m.base_color[1] = c[1], m.base_color[2] = c[2];
            } else if (name == "transparency") {
                MESHPOST_ASSIGN_OR_RETURN(const float t, single_float(a));
                m.base_color[3] = 1.0f - t;
            } else if (name == "emissiveColor") {
                MESHPOST_ASSIGN_OR_RETURN(m.emissive, color3(a));
            } else if (name == "specularColor") {
                MESHPOST_ASSIGN_OR_RETURN(m.specular, color3(a));
            } else if (name == "ambientIntensity") {
                MESHPOST_ASSIGN_OR_RETURN(m.ambient_intensity, single_float(a));
            } else if (name == "shininess") {
                MESHPOST_ASSIGN_OR_RETURN(m.shininess, single_float(a));
            } else {
                unknown_attribute(a, "Material");
            }
        }
        material_nodes_.push_back(std::move(m));
        material_scene_index_.push_back(-1);
        return Parsed{DefKind::Material, static_cast<std::uint32_t>(material_nodes_.size() - 1),
                      "Material", def};
    }

    Result<std::array<float, 3>> color3(pugi::xml_attribute a) {
        std::vector<float> v;
        MESHPOST_TRY(floats(a, v, 3));
        if (v.size() != 3)
            return make_error(ErrorCode::Parse,
                              std::string("attribute ") + a.name() + " has " +
                                  std::to_string(v.size()) + " numbers, expected 3",
                              where(a));
        return std::array<float, 3>{v[0], v[1], v[2]};
    }

    [[gnu::noinline]] Result<Parsed> image_texture(pugi::xml_node n, const std::string& def) {
        Texture t;
        t.name = def;
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name) || name == "description") continue;
            if (name == "url") {
                texture_url(t, strings(a), ctx_, where(a));
            } else if (name == "repeatS") {
                MESHPOST_ASSIGN_OR_RETURN(t.repeat_s, boolean(a));
            } else if (name == "repeatT") {
                MESHPOST_ASSIGN_OR_RETURN(t.repeat_t, boolean(a));
            } else {
                unknown_attribute(a, "ImageTexture");
            }
        }
        scene_.textures.push_back(std::move(t));
        return Parsed{DefKind::Texture, static_cast<std::uint32_t>(scene_.textures.size() - 1),
                      "ImageTexture", def};
    }

    [[gnu::noinline]] Result<Parsed> texture_transform(pugi::xml_node n) {
        std::array<double, 2> center{0, 0}, scale{1, 1}, translation{0, 0};
        double rotation = 0;
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name)) continue;
            if (name == "center") {
                MESHPOST_ASSIGN_OR_RETURN(center, doubles<2>(a));
            } else if (name == "scale") {
                MESHPOST_ASSIGN_OR_RETURN(scale, doubles<2>(a));
            } else if (name == "translation") {
                MESHPOST_ASSIGN_OR_RETURN(translation, doubles<2>(a));
            } else if (name == "rotation") {
                MESHPOST_ASSIGN_OR_RETURN(const auto r, doubles<1>(a));
                rotation = r[0];
            } else {
                unknown_attribute(a, "TextureTransform");
            }
        }
        return Parsed{DefKind::TextureTransform,
                      add_texture_transform(center, rotation, scale, translation),
                      "TextureTransform",
                      {}};
    }

    [[gnu::noinline]] Result<Parsed> vectors(pugi::xml_node n, const std::string& type,
                                             const std::string& def) {
        Vectors v(type, def);
        const char* field = v.field();
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name)) continue;
            if (name == field) {
                MESHPOST_TRY(floats(a, v.values, v.components));
            } else {
                unknown_attribute(a, type);
            }
        }
        return add_vectors(std::move(v));
    }

    [[gnu::noinline]] Result<Parsed> geometry(pugi::xml_node n, const std::string& type,
                                              std::uint32_t depth) {
        IfsInput in;
        in.node_type = type;
        in.where = where(n);
        Geometry g;
        g.type = type;
        const bool ifs = type == "IndexedFaceSet";
        std::vector<std::int32_t> index, counts;
        std::map<std::string, pugi::xml_attribute, std::less<>> index_attrs;
        for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
            const std::string_view name = a.name();
            if (is_common_attribute(name)) continue;
            if (name == "ccw") {
                MESHPOST_ASSIGN_OR_RETURN(in.ccw, boolean(a));
            } else if (name == "solid") {
                MESHPOST_ASSIGN_OR_RETURN(g.solid, boolean(a));
            } else if (name == "normalPerVertex") {
                MESHPOST_ASSIGN_OR_RETURN(in.normal.per_vertex, boolean(a));
            } else if (name == "colorPerVertex") {
                MESHPOST_ASSIGN_OR_RETURN(in.color.per_vertex, boolean(a));
            } else if (ifs && name == "convex") {
                MESHPOST_ASSIGN_OR_RETURN(in.convex, boolean(a));
            } else if (ifs && name == "creaseAngle") {
                MESHPOST_ASSIGN_OR_RETURN(const float c, single_float(a));
                g.crease_angle = c;
            } else if (ifs && (name == "coordIndex" || name == "normalIndex" ||
                               name == "colorIndex" || name == "texCoordIndex")) {
                auto& dst = name == "coordIndex"    ? in.coord_index
                            : name == "normalIndex" ? in.normal.index
                            : name == "colorIndex"  ? in.color.index
                                                    : in.texcoord.index;
                MESHPOST_TRY(ints(a, dst));
                index_attrs[std::string(name)] = a;
            } else if (!ifs && name == "index" && type.starts_with("Indexed")) {
                MESHPOST_TRY(ints(a, index));
                index_attrs["index"] = a;
            } else if ((type == "TriangleFanSet" && name == "fanCount") ||
                       (type == "TriangleStripSet" && name == "stripCount")) {
                MESHPOST_TRY(ints(a, counts));
            } else {
                unknown_attribute(a, type);
            }
        }
        for (pugi::xml_node c = n.first_child(); c; c = c.next_sibling()) {
            if (c.type() != pugi::node_element) continue;
            const std::string_view t = c.name();
            if (t.starts_with("Metadata")) continue;
            MESHPOST_ASSIGN_OR_RETURN(const Parsed p, element(c, false, depth + 1));
            if (p.kind == DefKind::Coordinate) {
                const Vectors& v = vectors_[p.index];
                in.has_coord = true;
                in.coord_name = v.name;
                in.points.resize(v.values.size() / 3);
                for (std::size_t i = 0; i < in.points.size(); ++i)
                    in.points[i] = Vec3f{v.values[3 * i], v.values[3 * i + 1], v.values[3 * i + 2]};
            } else if (p.kind == DefKind::Normal || p.kind == DefKind::Color ||
                       p.kind == DefKind::TexCoord) {
                attach_channel(in, p);
            } else if (p.kind != DefKind::Null) {
                ctx_.report(Diagnostic::Kind::Loss,
                            type + " child <" + std::string(t) + "> is not carried", where(c));
            }
        }
        std::vector<std::size_t> map;
        if (!ifs) MESHPOST_TRY(convert_triangle_set(type, in, index, counts, where(n), map, ctx_));
        in.locate = [this, index_attrs, ifs, map = std::move(map)](
                        std::string_view field, std::size_t i) -> SourceLocation {
            const auto it = index_attrs.find(ifs ? field : std::string_view("index"));
            if (it == index_attrs.end()) return SourceLocation{};
            const std::size_t element_i = ifs ? i : (i < map.size() ? map[i] : 0);
            // Find the element_i-th token of the attribute.
            const char* p = it->second.value();
            std::size_t k = 0;
            while (*p) {
                while (*p && is_space(*p)) ++p;
                if (!*p) break;
                if (k++ == element_i) return location_of(p);
                while (*p && !is_space(*p)) ++p;
            }
            return where(it->second);
        };
        MESHPOST_ASSIGN_OR_RETURN(const std::uint32_t added, add_geometry(std::move(g), in, ctx_));
        return Parsed{DefKind::Geometry, added, type, {}};
    }

    std::vector<char> buffer_;
    const ReadContext& ctx_;
    Limits limits_;
    pugi::xml_document doc_;
};

}  // namespace

Result<Scene> read_x3d_xml(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    return guard_exceptions({.out_of_memory = "out of memory while reading X3D XML",
                             .threw = "X3D XML reader failed: "},
                            ctx.at(), [&]() -> Result<Scene> {
                                XmlReader reader(bytes, ctx);
                                return reader.run();
                            });
}

}  // namespace meshpost::detail
