// SPDX-License-Identifier: Apache-2.0
// The scene-building steps both X3D readers share (see scene_builder.h).
#include "io/x3d/scene_builder.h"

#include <cmath>
#include <utility>

namespace meshpost::detail {

Vectors::Vectors(std::string node_type, std::string def)
    : type(std::move(node_type)),
      name(std::move(def)),
      components(type == "ColorRGBA"           ? 4
                 : type == "TextureCoordinate" ? 2
                                               : 3) {}

const char* Vectors::field() const {
    return type == "Normal"                           ? "vector"
           : (type == "Color" || type == "ColorRGBA") ? "color"
                                                      : "point";
}

std::uint32_t SceneBuilder::add_node(Node node) {
    scene_.nodes.push_back(std::move(node));
    return static_cast<std::uint32_t>(scene_.nodes.size() - 1);
}

bool SceneBuilder::add_child(const Parsed& p, std::vector<std::uint32_t>& into) {
    switch (p.kind) {
        case DefKind::Null:
            return true;
        case DefKind::SceneNode:
        case DefKind::Verbatim:
            into.push_back(p.index);
            return true;
        case DefKind::ShapeNode: {
            Node node;
            node.kind = NodeKind::Shape;
            node.name = p.name;
            node.shapes.push_back(p.index);
            into.push_back(add_node(std::move(node)));
            return true;
        }
        default:
            return false;
    }
}

Result<Parsed> SceneBuilder::resolve_use(const std::string& name, const SourceLocation& at,
                                         bool xml) const {
    const std::string use = xml ? "USE='" + name + "'" : "USE " + name;
    if (open_defs_.count(name))
        return make_error(ErrorCode::Parse,
                          use + " inside the node " + (xml ? "DEF='" + name + "'" : "DEF " + name) +
                              " makes a DEF/USE cycle",
                          at);
    const auto it = defs_.find(name);
    if (it == defs_.end())
        return make_error(ErrorCode::Parse, "USE of undefined name '" + name + "'", at);
    return it->second;
}

Parsed SceneBuilder::add_vectors(Vectors v) {
    const std::string& type = v.type;
    const DefKind kind = type == "Normal"                           ? DefKind::Normal
                         : (type == "Color" || type == "ColorRGBA") ? DefKind::Color
                         : type == "TextureCoordinate"              ? DefKind::TexCoord
                                                                    : DefKind::Coordinate;
    Parsed p{kind, static_cast<std::uint32_t>(vectors_.size()), v.type, v.name};
    vectors_.push_back(std::move(v));
    return p;
}

void SceneBuilder::attach_channel(IfsInput& in, const Parsed& p) const {
    IfsChannel& ch = p.kind == DefKind::Normal  ? in.normal
                     : p.kind == DefKind::Color ? in.color
                                                : in.texcoord;
    const Vectors& v = vectors_[p.index];
    ch.present = true;
    ch.node_type = v.type;
    ch.node_name = v.name;
    ch.components = v.components;
    ch.values = v.values;
}

std::uint32_t SceneBuilder::add_appearance(std::int32_t material_node, std::int32_t texture,
                                           const std::optional<std::array<float, 9>>& transform) {
    std::int32_t scene_material = -1;
    if (material_node >= 0 && texture < 0 && !transform) {
        auto& cached = material_scene_index_[static_cast<std::size_t>(material_node)];
        if (cached < 0) {
            scene_.materials.push_back(material_nodes_[static_cast<std::size_t>(material_node)]);
            cached = static_cast<std::int32_t>(scene_.materials.size() - 1);
        }
        scene_material = cached;
    } else if (material_node >= 0 || texture >= 0 || transform) {
        Material m = material_node >= 0 ? material_nodes_[static_cast<std::size_t>(material_node)]
                                        : Material{};
        m.base_color_texture = texture;
        m.texture_transform = transform;
        scene_.materials.push_back(std::move(m));
        scene_material = static_cast<std::int32_t>(scene_.materials.size() - 1);
    }
    appearances_.push_back(scene_material);
    return static_cast<std::uint32_t>(appearances_.size() - 1);
}

std::uint32_t SceneBuilder::add_texture_transform(const std::array<double, 2>& center,
                                                  double rotation,
                                                  const std::array<double, 2>& scale,
                                                  const std::array<double, 2>& translation) {
    const double c = std::cos(rotation), s = std::sin(rotation);
    // L = S * R
    const double l00 = scale[0] * c, l01 = -scale[0] * s, l10 = scale[1] * s, l11 = scale[1] * c;
    // translation part: -C + L * (C + T)
    const double px = center[0] + translation[0], py = center[1] + translation[1];
    const double tx = -center[0] + l00 * px + l01 * py;
    const double ty = -center[1] + l10 * px + l11 * py;
    texture_transforms_.push_back(
        {float(l00), float(l10), 0, float(l01), float(l11), 0, float(tx), float(ty), 1});
    return static_cast<std::uint32_t>(texture_transforms_.size() - 1);
}

Result<std::uint32_t> SceneBuilder::add_geometry(Geometry g, const IfsInput& in,
                                                 const ReadContext& ctx) {
    if (!in.has_coord) {
        g.ok = false;
        g.why = "whose " + g.type + " has no coord";
    } else {
        auto mesh = build_ifs_mesh(in, ctx);
        if (!mesh) {
            Error e = std::move(mesh).error();
            if (e.where.file.empty() && e.where.line == 0) e.where = in.where;
            if (e.where.file.empty()) e.where.file = ctx.name;
            return e;
        }
        g.ok = true;
        g.mesh = std::move(mesh).value();
        g.coord_name = in.coord_name;
        g.channel_defs = channel_defs_json(in);
    }
    geometries_.push_back(std::move(g));
    return static_cast<std::uint32_t>(geometries_.size() - 1);
}

std::uint32_t SceneBuilder::add_shape(const Parsed& geometry, bool is_use, const std::string& name,
                                      std::int32_t material, const ReadContext& ctx,
                                      const SourceLocation& at, bool xml) {
    const bool shared = is_use || !geometry.name.empty();
    if (is_use)
        ctx.report(
            Diagnostic::Kind::Note,
            (xml ? "geometry USE='" + geometry.name + "'" : "geometry USE " + geometry.name) +
                " is copied into a separate shape",
            at);
    Geometry& g = geometries_[geometry.index];
    Shape s;
    s.name = name;
    s.material = material;
    s.solid = g.solid;
    s.crease_angle = g.crease_angle;
    s.source_node = g.type;
    s.coord_name = g.coord_name;
    s.extras_json = g.channel_defs;
    s.mesh = shared ? g.mesh : std::move(g.mesh);
    scene_.shapes.push_back(std::move(s));
    return static_cast<std::uint32_t>(scene_.shapes.size() - 1);
}

void SceneBuilder::texture_url(Texture& t, const std::vector<std::string>& urls,
                               const ReadContext& ctx, const SourceLocation& at) {
    if (!urls.empty()) t.uri = urls[0];
    if (urls.size() > 1)
        ctx.report(Diagnostic::Kind::Loss,
                   "ImageTexture keeps only its first url of " + std::to_string(urls.size()), at);
}

void SceneBuilder::report_notes(const ReadContext& ctx) const {
    for (const auto& [type, e] : notes_)
        ctx.report(e.kind, std::to_string(e.count) + "x " + type + " " + e.what, e.where);
    for (const auto& [type, u] : unrefined_)
        ctx.report(Diagnostic::Kind::Warning, unrefined_message(type, u), u.where);
}

}  // namespace meshpost::detail
