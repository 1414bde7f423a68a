// SPDX-License-Identifier: Apache-2.0
// Scene -> one mesh: the one flattener, for the single-mesh writers and for compare
// (issue 23: two flatteners with different rules made a mirrored copy inside out).
#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <string>
#include <vector>

#include "core/channel.h"
#include "core/math.h"
#include "core/scene_graph.h"
#include "meshpost/scene.h"

namespace meshpost {
namespace {

using detail::Mat4;

struct Instance {
    std::uint32_t shape;
    Mat4 matrix;
};

std::string num(std::size_t v) { return std::to_string(v); }

void append_normals(AttributeChannel& dst, const AttributeChannel& src, const Mat4& m) {
    // The inverse transpose is the cofactor matrix divided by det: only det's sign
    // matters after renormalising, and it keeps a mirrored copy's normals outward.
    const detail::Mat3 nm = detail::normal_matrix(m);
    const double sign = detail::det3(m) < 0 ? -1.0 : 1.0;
    for (std::size_t v = 0; v + 2 < src.values.size(); v += 3) {
        const detail::Vec3d n = detail::apply_normal(
            nm, {src.values[v] * sign, src.values[v + 1] * sign, src.values[v + 2] * sign});
        const double len = detail::norm(n);
        if (len > 0)
            for (const double c : {n.x / len, n.y / len, n.z / len})
                dst.values.push_back(static_cast<float>(c));
        else
            dst.values.insert(dst.values.end(), src.values.begin() + static_cast<std::ptrdiff_t>(v),
                              src.values.begin() + static_cast<std::ptrdiff_t>(v + 3));
    }
}

// The position quantization that still holds for the merged mesh (issue #21): the
// shapes' own when there is one instance at the identity or all instances are at the
// identity with the same grid; only the cell size when every instance's transform is a
// uniform axis scale (a translation included) giving the same step; none otherwise
// (a rotated grid has no axis-aligned cells).
Quantization merged_quantization(const Scene& scene, const std::vector<Instance>& tris) {
    if (tris.empty()) return {};
    const Quantization& q0 = scene.shapes[tris[0].shape].mesh.quantization;
    bool same_grid = true;
    double step = -1;
    for (const Instance& inst : tris) {
        const Quantization& q = scene.shapes[inst.shape].mesh.quantization;
        if (!q.is_set()) return {};
        const Mat4& m = inst.matrix;
        same_grid = same_grid && m == detail::kIdentity4 && q.step == q0.step &&
                    q.bits == q0.bits && q.has_grid == q0.has_grid && q.range == q0.range &&
                    std::equal(std::begin(q.origin), std::end(q.origin), std::begin(q0.origin));
        const double s = std::abs(m[0]);
        const bool axis_scale = m[1] == 0 && m[2] == 0 && m[4] == 0 && m[6] == 0 && m[8] == 0 &&
                                m[9] == 0 && std::abs(m[5]) == s && std::abs(m[10]) == s && s > 0;
        if (!axis_scale) return {};
        const double si = q.step * s;
        if (step >= 0 && std::abs(si - step) > 1e-12 * std::max(si, step)) return {};
        step = si;
    }
    if (same_grid) return q0;
    Quantization out;
    out.step = step;
    return out;
}

}  // namespace

Result<Mesh> flatten(const Scene& scene, const FlattenOptions& options, Diagnostics* losses) {
    auto note = [&](Diagnostic::Kind kind, std::string msg) {
        if (losses) losses->push_back(Diagnostic{kind, std::move(msg), {}});
    };
    MESHPOST_TRY(detail::check_graph(scene));
    const detail::InstanceCount count = detail::count_instances(scene);
    if (count.nodes > detail::kMaxUnsharedNodes || count.faces > detail::kMaxFlattenedFaces)
        return make_error(ErrorCode::LimitExceeded,
                          "flattening the scene's shared (DEF/USE) nodes would make " +
                              num(count.nodes) + " node instances and " + num(count.faces) +
                              " faces (limits " + num(detail::kMaxUnsharedNodes) + " and " +
                              num(detail::kMaxFlattenedFaces) + ")");
    std::vector<Instance> tris;
    std::size_t skipped = 0, in_source_text = 0;
    const std::vector<bool> source_text = detail::shapes_in_source_text(scene);
    detail::for_each_instance(scene, [&](std::uint32_t s, const Mat4& world) {
        if (source_text[s])
            ++in_source_text;
        else if (scene.shapes[s].mode == PrimitiveMode::Triangles)
            tris.push_back({s, world});
        else
            ++skipped;
    });
    if (!scene.nodes.empty())
        if (const auto unplaced = detail::unplaced_shapes(scene); !unplaced.empty())
            note(Diagnostic::Kind::Note,
                 num(unplaced.size()) + (unplaced.size() == 1 ? " shape" : " shapes") +
                     " no node reaches " + (unplaced.size() == 1 ? "is" : "are") +
                     " placed once at the identity");
    if (skipped > 0)
        note(Diagnostic::Kind::Loss, num(skipped) +
                                         (skipped == 1 ? " point/line shape instance is"
                                                       : " point/line shape instances are") +
                                         " not written (only triangles)");
    if (in_source_text > 0)
        note(Diagnostic::Kind::Loss,
             num(in_source_text) + (in_source_text == 1 ? " shape instance" : " shape instances") +
                 " inside PROTO text (bodies and instance fields, refined in VRML/X3D output) " +
                 (in_source_text == 1 ? "is" : "are") +
                 " not written: PROTO instances are not expanded");
    // Shapes meshpost keeps as VRML/X3D source text (geometry it does not read:
    // Box, Text, PointSet, ...) have no mesh to flatten.
    std::size_t text_shapes = 0;
    for (const Node& n : scene.nodes) text_shapes += n.verbatim && type_name(n) == "Shape";
    if (text_shapes > 0)
        note(Diagnostic::Kind::Loss,
             num(text_shapes) + (text_shapes == 1 ? " Shape node" : " Shape nodes") +
                 " of geometry meshpost does not read (Box, Text, PointSet, ...; kept in "
                 "VRML/X3D output) " +
                 (text_shapes == 1 ? "is" : "are") + " not written");
    if (!scene.materials.empty() || !scene.textures.empty())
        note(Diagnostic::Kind::Loss, "materials (" + num(scene.materials.size()) +
                                         ") and textures (" + num(scene.textures.size()) +
                                         ") are not written");
    if (tris.empty()) return Mesh{};
    if (tris.size() == 1 && tris[0].matrix == detail::kIdentity4) {
        const Mesh& only = scene.shapes[tris[0].shape].mesh;
        if (options.keep_attributes) return only;
        Mesh out;
        out.positions = only.positions;
        out.indices = only.indices;
        out.quantization = only.quantization;
        out.source_error = only.source_error;
        return out;
    }
    if (tris.size() > 1)
        note(Diagnostic::Kind::Loss,
             "scene structure flattened: " + num(tris.size()) +
                 " shape instances merged into one mesh with transforms applied");

    // Channels every merged shape has, with the same components and kind.
    std::vector<const AttributeChannel*> keep;
    if (options.keep_attributes)
        for (const AttributeChannel& ch : scene.shapes[tris[0].shape].mesh.attributes) {
            bool all = true;
            for (const Instance& i : tris) {
                const AttributeChannel* o =
                    scene.shapes[i.shape].mesh.find(std::string_view(ch.name));
                all = all && o && o->components == ch.components && o->kind == ch.kind;
            }
            if (all)
                keep.push_back(&ch);
            else
                note(Diagnostic::Kind::Loss,
                     "attribute " + ch.name + " is not in every merged shape and is dropped");
        }
    Mesh out;
    out.quantization = merged_quantization(scene, tris);
    for (const AttributeChannel* ch : keep) {
        AttributeChannel c;
        c.name = ch->name;
        c.kind = ch->kind;
        c.components = ch->components;
        c.binding = Binding::PerCorner;
        out.attributes.push_back(std::move(c));
    }
    for (const Instance& inst : tris) {
        const Mesh& m = scene.shapes[inst.shape].mesh;
        MESHPOST_TRY(validate(m));
        const bool identity = inst.matrix == detail::kIdentity4;
        const bool mirrored = detail::det3(inst.matrix) < 0;
        detail::append_instance(out, m, inst.matrix);
        for (std::size_t k = 0; k < keep.size(); ++k) {
            const AttributeChannel& src = *m.find(std::string_view(keep[k]->name));
            AttributeChannel& dst = out.attributes[k];
            const auto vbase = static_cast<std::uint32_t>(dst.value_count());
            if (src.kind == AttributeKind::Normal && src.components == 3 && !identity)
                append_normals(dst, src, inst.matrix);
            else
                dst.values.insert(dst.values.end(), src.values.begin(), src.values.end());
            for (std::size_t c = 0; c < m.indices.size(); ++c)
                dst.indices.push_back(
                    vbase +
                    detail::value_index(m, src, detail::instance_source_corner(c, mirrored)));
        }
    }
    return out;
}

namespace detail {

void append_instance(Mesh& out, const Mesh& mesh, const Mat4& world) {
    // Corner order within a face: a mirroring transform reverses the winding.
    const std::array<std::size_t, 3> order =
        det3(world) < 0 ? std::array<std::size_t, 3>{0, 2, 1} : std::array<std::size_t, 3>{0, 1, 2};
    const auto base = static_cast<std::uint32_t>(out.positions.size());
    out.positions.reserve(out.positions.size() + mesh.positions.size());
    for (const Vec3f& p : mesh.positions)
        out.positions.push_back(to_f(apply_point(world, to_d(p))));
    out.indices.reserve(out.indices.size() + mesh.indices.size());
    for (std::size_t f = 0; f < mesh.face_count(); ++f)
        for (const std::size_t k : order) out.indices.push_back(base + mesh.indices[3 * f + k]);
}

Result<Mesh> flatten_scene(const Scene& scene, const std::string& format_name,
                           const std::string& output_name, Diagnostics& diagnostics) {
    const InstanceCount count = count_instances(scene);
    if (count.nodes > kMaxUnsharedNodes || count.faces > kMaxFlattenedFaces)
        return make_error(ErrorCode::LimitExceeded,
                          format_name + " output holds one mesh, but flattening the scene's " +
                              "shared (DEF/USE) nodes would make " + num(count.nodes) +
                              " node instances and " + num(count.faces) + " faces (limits " +
                              num(kMaxUnsharedNodes) + " and " + num(kMaxFlattenedFaces) +
                              "); write VRML or X3D, which keep the sharing",
                          SourceLocation{output_name});
    Diagnostics own;
    Result<Mesh> mesh = flatten(scene, {}, &own);
    if (mesh && mesh->face_count() == 0) {
        // An empty file is no output: an error that says what the scene had instead.
        std::string why;
        for (const Diagnostic& d : own)
            if (d.kind == Diagnostic::Kind::Loss &&
                (d.message.find(" are not written") != std::string::npos ||
                 d.message.find(" is not written") != std::string::npos) &&
                d.message.rfind("materials", 0) != 0)
                why += "; " + d.message;
        return make_error(ErrorCode::Unsupported,
                          "nothing to write as " + format_name + ": no triangles" + why,
                          SourceLocation{output_name});
    }
    for (Diagnostic& d : own) {
        d.message = format_name + " output: " + d.message;
        diagnostics.push_back(std::move(d));
    }
    return mesh;
}

}  // namespace detail
}  // namespace meshpost
