// SPDX-License-Identifier: Apache-2.0
// How refinement treats hard-surface content given as is (quality.h,
// check_hard_surface; issue 19 criteria 4 and 5): part boxes, hard edges,
// texture sliding and the flatness of flat faces, measured part by part.
//
// A part is one shape instance in world space with its per-corner normals and
// texture coordinates. Edges are found on positions welded by exact equality,
// so that a normal seam written as split vertices (glTF) is an edge with two
// faces whose corner normals differ. Closest-point queries use the AABB tree of
// the distance metric; hard edges go in as degenerate triangles (a, b, b), whose
// closest point is that of the segment.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <unordered_map>

#include "core/channel.h"
#include "core/math.h"
#include "core/scene_graph.h"
#include "meshpost/quality.h"
#include "quality/bvh.h"

namespace meshpost {
namespace {

using detail::Mat4;
using detail::Vec3d;

constexpr double kDegToRad = 0.017453292519943295;

struct Part {
    std::string name;
    Mesh mesh;                              // world positions, triangles
    std::vector<Vec3d> normal;              // per corner (empty: none)
    std::vector<std::array<double, 2>> uv;  // per corner (empty: none)
    std::vector<std::uint32_t> weld;        // vertex -> welded id
};

Part make_part(const Shape& shape, const Mat4& t, std::string name) {
    Part p;
    p.name = std::move(name);
    const Mesh& m = shape.mesh;
    detail::append_instance(p.mesh, m, t);  // the instance step of flatten()
    const double det = detail::det3(t);
    const std::size_t corners = m.indices.size();
    auto source_corner = [&](std::size_t c) { return detail::instance_source_corner(c, det < 0); };
    if (const AttributeChannel* n = m.find(AttributeKind::Normal); n && n->components >= 3) {
        // Normals by the cofactor matrix (det x the inverse transpose), its sign
        // undone, as flatten() transforms them; kept in double here.
        const detail::Mat3 cof = detail::normal_matrix(t);
        p.normal.resize(corners);
        for (std::size_t k = 0; k < corners; ++k) {
            const auto v = n->value(detail::value_index(m, *n, source_corner(k)));
            const Vec3d w = detail::apply_normal(cof, {v[0], v[1], v[2]});
            p.normal[k] = normalized(det < 0 ? -w : w);
        }
    }
    if (const AttributeChannel* uv = m.find(AttributeKind::TexCoord); uv && uv->components >= 2) {
        p.uv.resize(corners);
        for (std::size_t k = 0; k < corners; ++k) {
            const auto v = uv->value(detail::value_index(m, *uv, source_corner(k)));
            p.uv[k] = {v[0], v[1]};
        }
    }
    // Weld by exact position.
    std::map<std::array<float, 3>, std::uint32_t> ids;
    p.weld.resize(p.mesh.positions.size());
    for (std::size_t v = 0; v < p.mesh.positions.size(); ++v) {
        const Vec3f& q = p.mesh.positions[v];
        p.weld[v] =
            ids.emplace(std::array<float, 3>{q.x, q.y, q.z}, static_cast<std::uint32_t>(ids.size()))
                .first->second;
    }
    return p;
}

/// The triangle parts of a scene, one per instance, in detail::for_each_instance
/// order (the order flatten() uses; shapes no node reaches once, at the identity).
std::vector<Part> parts_of(const Scene& scene) {
    std::vector<Part> parts;
    std::vector<std::size_t> instances(scene.shapes.size(), 0);
    detail::for_each_instance(scene, [&](std::uint32_t s, const Mat4& world) {
        const Shape& shape = scene.shapes[s];
        if (shape.mode != PrimitiveMode::Triangles || shape.mesh.face_count() == 0) return;
        const std::string name = (shape.name.empty() ? "shape " + std::to_string(s) : shape.name) +
                                 " #" + std::to_string(instances[s]++);
        parts.push_back(make_part(shape, world, name));
    });
    return parts;
}

Vec3d pos(const Mesh& m, std::uint32_t v) { return detail::to_d(m.positions[v]); }

Vec3d face_normal(const Mesh& m, std::size_t f) {
    const auto [a, b, c] = m.face(f);
    return normalized(cross(pos(m, b) - pos(m, a), pos(m, c) - pos(m, a)));
}

/// Welded edges with exactly two faces: (face, corner of the edge's first end,
/// corner of its second end) for both faces.
struct EdgeFaces {
    std::uint32_t f[2];
    std::uint32_t c0[2], c1[2];  // corners at the edge's two ends (welded ids w0 < w1)
    std::uint32_t w0, w1;
    std::uint32_t count = 0;
};

std::vector<EdgeFaces> manifold_edges(const Part& p) {
    std::unordered_map<std::uint64_t, EdgeFaces> edges;
    const Mesh& m = p.mesh;
    for (std::uint32_t f = 0; f < m.face_count(); ++f)
        for (std::uint32_t k = 0; k < 3; ++k) {
            std::uint32_t ca = 3 * f + k, cb = 3 * f + (k + 1) % 3;
            std::uint32_t wa = p.weld[m.indices[ca]], wb = p.weld[m.indices[cb]];
            if (wa == wb) continue;
            if (wa > wb) {
                std::swap(wa, wb);
                std::swap(ca, cb);
            }
            EdgeFaces& e = edges[std::uint64_t{wa} << 32 | wb];
            if (e.count < 2) {
                e.f[e.count] = f;
                e.c0[e.count] = ca;
                e.c1[e.count] = cb;
            }
            e.w0 = wa;
            e.w1 = wb;
            ++e.count;
        }
    std::vector<EdgeFaces> out;
    for (const auto& [key, e] : edges)
        if (e.count == 2) out.push_back(e);
    std::sort(out.begin(), out.end(), [](const EdgeFaces& a, const EdgeFaces& b) {
        return std::tie(a.w0, a.w1) < std::tie(b.w0, b.w1);
    });
    return out;
}

bool is_hard(const Part& p, const EdgeFaces& e, double cos_seam, double cos_crease) {
    if (!p.normal.empty()) {
        const double d0 = dot(p.normal[e.c0[0]], p.normal[e.c0[1]]);
        const double d1 = dot(p.normal[e.c1[0]], p.normal[e.c1[1]]);
        return d0 < cos_seam || d1 < cos_seam;
    }
    return dot(face_normal(p.mesh, e.f[0]), face_normal(p.mesh, e.f[1])) < cos_crease;
}

/// Segments as degenerate triangles (a, b, b) for the closest-point tree.
struct Segments {
    Mesh mesh;
    void add(Vec3f a, Vec3f b) {
        const auto i = static_cast<std::uint32_t>(mesh.positions.size());
        mesh.positions.push_back(a);
        mesh.positions.push_back(b);
        mesh.indices.insert(mesh.indices.end(), {i, i + 1, i + 1});
    }
};

std::array<double, 3> barycentric(Vec3d p, Vec3d a, Vec3d b, Vec3d c) {
    const Vec3d v0 = b - a, v1 = c - a, v2 = p - a;
    const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1), d20 = dot(v2, v0),
                 d21 = dot(v2, v1);
    const double den = d00 * d11 - d01 * d01;
    if (!(std::abs(den) > 0)) return {1, 0, 0};
    const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    return {1 - v - w, v, w};
}

/// Splitmix64, as in metrics.cpp: deterministic sample placement.
struct Rng {
    std::uint64_t state;
    double uniform() {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return double((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    }
};

struct UvStats {
    std::vector<double> d;
};

void check_uv(const Part& in, const Part& out, std::size_t samples, UvStats& st) {
    if (in.uv.empty() || out.uv.empty()) return;
    const detail::TriangleBvh bvh(in.mesh);
    const Mesh& m = out.mesh;
    std::vector<double> running(m.face_count() + 1, 0);
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto [a, b, c] = m.face(f);
        running[f + 1] =
            running[f] + 0.5 * norm(cross(pos(m, b) - pos(m, a), pos(m, c) - pos(m, a)));
    }
    if (!(running.back() > 0)) return;
    Rng rng{0x5eedull};
    std::uint32_t hint = kInvalidIndex;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto k =
            static_cast<std::size_t>(std::floor(double(samples) * running[f + 1] / running.back()) -
                                     std::floor(double(samples) * running[f] / running.back()));
        const auto [a, b, c] = m.face(f);
        for (std::size_t s = 0; s < k; ++s) {
            const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
            const double w[3] = {1 - r1, r1 * (1 - r2), r1 * r2};
            const Vec3d q = pos(m, a) * w[0] + pos(m, b) * w[1] + pos(m, c) * w[2];
            double u_out[2] = {0, 0};
            for (int j = 0; j < 3; ++j)
                for (int t = 0; t < 2; ++t) u_out[t] += w[j] * out.uv[3 * f + j][t];
            const auto hit = bvh.closest(q, hint);
            hint = hit.face;
            const auto [i0, i1, i2] = in.mesh.face(hit.face);
            const auto bc =
                barycentric(hit.point, pos(in.mesh, i0), pos(in.mesh, i1), pos(in.mesh, i2));
            double u_in[2] = {0, 0};
            for (int j = 0; j < 3; ++j)
                for (int t = 0; t < 2; ++t) u_in[t] += bc[j] * in.uv[3 * hit.face + j][t];
            st.d.push_back(std::hypot(u_out[0] - u_in[0], u_out[1] - u_in[1]));
        }
    }
}

}  // namespace

Result<HardSurfaceReport> check_hard_surface(const Scene& input, const Scene& refined,
                                             const HardSurfaceOptions& o) {
    HardSurfaceReport r;
    for (const Scene* scene : {&input, &refined}) {
        MESHPOST_TRY(detail::check_graph(*scene));
        const detail::InstanceCount count = detail::count_instances(*scene);
        if (count.faces > detail::kMaxFlattenedFaces)
            return make_error(ErrorCode::LimitExceeded,
                              "the scene's shared (DEF/USE) nodes would make " +
                                  std::to_string(count.faces) + " faces, over the limit of " +
                                  std::to_string(detail::kMaxFlattenedFaces));
    }
    const std::vector<Part> in = parts_of(input), out = parts_of(refined);
    if (in.size() != out.size())
        return make_error(ErrorCode::InvalidMesh, "the input has " + std::to_string(in.size()) +
                                                      " triangle parts and the refined scene " +
                                                      std::to_string(out.size()) +
                                                      ": not the same scene");
    MESHPOST_ASSIGN_OR_RETURN(r.distance, compare(input, refined, o.distance));
    r.parts = in.size();
    const double diag = r.distance.diagonal;
    const double cos_seam = std::cos(o.seam_angle_deg * kDegToRad);
    const double cos_crease = std::cos(o.crease_angle_deg * kDegToRad);
    double area_total = 0;
    std::vector<double> part_area(out.size(), 0);
    for (std::size_t i = 0; i < out.size(); ++i) {
        const Mesh& m = out[i].mesh;
        for (std::size_t f = 0; f < m.face_count(); ++f) {
            const auto [a, b, c] = m.face(f);
            part_area[i] += 0.5 * norm(cross(pos(m, b) - pos(m, a), pos(m, c) - pos(m, a)));
        }
        area_total += part_area[i];
    }
    UvStats uv;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const Part& pi = in[i];
        const Part& po = out[i];
        MESHPOST_TRY(validate(po.mesh));
        // Bounding-box growth.
        const Bounds bi = bounds(pi.mesh.positions), bo = bounds(po.mesh.positions);
        const double size = bi.diagonal();
        if (size > 0) {
            const double lo_i[3] = {bi.min.x, bi.min.y, bi.min.z},
                         hi_i[3] = {bi.max.x, bi.max.y, bi.max.z};
            const double lo_o[3] = {bo.min.x, bo.min.y, bo.min.z},
                         hi_o[3] = {bo.max.x, bo.max.y, bo.max.z};
            for (int k = 0; k < 3; ++k) {
                const double g =
                    (std::max(0.0, lo_i[k] - lo_o[k]) + std::max(0.0, hi_o[k] - hi_i[k])) / size;
                if (g > r.max_part_growth) {
                    r.max_part_growth = g;
                    r.worst_part = pi.name;
                }
            }
        }
        // Hard edges of the input, and whether the output still has one along them.
        Segments hard_out;
        for (const EdgeFaces& e : manifold_edges(po))
            if (is_hard(po, e, cos_seam, cos_crease)) {
                ++r.output_hard_edges;
                hard_out.add(po.mesh.positions[po.mesh.indices[e.c0[0]]],
                             po.mesh.positions[po.mesh.indices[e.c1[0]]]);
            }
        std::optional<detail::TriangleBvh> out_tree;
        if (hard_out.mesh.face_count() > 0) out_tree.emplace(hard_out.mesh);
        const std::vector<EdgeFaces> edges_in = manifold_edges(pi);
        for (const EdgeFaces& e : edges_in) {
            if (!is_hard(pi, e, cos_seam, cos_crease)) continue;
            ++r.input_hard_edges;
            const Vec3d a = pos(pi.mesh, pi.mesh.indices[e.c0[0]]),
                        b = pos(pi.mesh, pi.mesh.indices[e.c1[0]]);
            const double len = norm(b - a);
            r.input_hard_length += len;
            if (!out_tree) continue;
            constexpr int kPerEdge = 8;
            int kept = 0;
            for (int s = 0; s < kPerEdge; ++s) {
                const double t = (s + 0.5) / kPerEdge;
                const auto hit = out_tree->closest(a + (b - a) * t);
                kept += std::sqrt(hit.distance2) <= o.crease_tolerance * diag;
            }
            r.kept_hard_length += len * kept / kPerEdge;
        }
        // Texture sliding.
        if (area_total > 0)
            check_uv(pi, po,
                     static_cast<std::size_t>(double(o.uv_samples) * part_area[i] / area_total),
                     uv);
        // Flat regions of the input: faces joined across coplanar edges.
        const Mesh& mi = pi.mesh;
        std::vector<std::uint32_t> parent(mi.face_count());
        std::iota(parent.begin(), parent.end(), 0u);
        auto find = [&](std::uint32_t x) {
            while (parent[x] != x) x = parent[x] = parent[parent[x]];
            return x;
        };
        for (const EdgeFaces& e : edges_in) {
            const Vec3d n0 = face_normal(mi, e.f[0]), n1 = face_normal(mi, e.f[1]);
            if (dot(n0, n1) < 1 - 1e-9 || norm(n0) == 0) continue;
            // The far vertex of the second face on the first face's plane.
            bool coplanar = true;
            for (int k = 0; k < 3; ++k) {
                const Vec3d q = pos(mi, mi.indices[3 * e.f[1] + k]);
                if (std::abs(dot(q - pos(mi, mi.indices[3 * e.f[0]]), n0)) > 1e-7 * diag)
                    coplanar = false;
            }
            if (coplanar) parent[find(e.f[0])] = find(e.f[1]);
        }
        std::vector<std::uint32_t> region_size(mi.face_count(), 0);
        for (std::uint32_t f = 0; f < mi.face_count(); ++f) ++region_size[find(f)];
        // Edges where a flat region meets a curved neighbour smoothly: new points
        // there may leave the plane towards the curved side.
        Segments smooth_rim;
        for (const EdgeFaces& e : edges_in) {
            const std::uint32_t r0 = find(e.f[0]), r1 = find(e.f[1]);
            if (r0 == r1 || (region_size[r0] < 2 && region_size[r1] < 2)) continue;
            if (dot(face_normal(mi, e.f[0]), face_normal(mi, e.f[1])) >= cos_crease)
                smooth_rim.add(mi.positions[mi.indices[e.c0[0]]],
                               mi.positions[mi.indices[e.c1[0]]]);
        }
        std::optional<detail::TriangleBvh> rim_tree;
        if (smooth_rim.mesh.face_count() > 0) rim_tree.emplace(smooth_rim.mesh);
        std::map<std::array<float, 3>, bool> old_points;
        for (const Vec3f& q : mi.positions) old_points[{q.x, q.y, q.z}] = true;
        const detail::TriangleBvh in_tree(mi);
        std::vector<bool> used(po.mesh.vertex_count(), false);
        for (const std::uint32_t v : po.mesh.indices) used[v] = true;
        for (std::uint32_t v = 0; v < po.mesh.vertex_count(); ++v) {
            const Vec3f& q = po.mesh.positions[v];
            if (!used[v] || old_points.count({q.x, q.y, q.z})) continue;
            const Vec3d p = detail::to_d(q);
            const auto hit = in_tree.closest(p);
            if (region_size[find(hit.face)] < 2) continue;
            if (rim_tree && std::sqrt(rim_tree->closest(hit.point).distance2) <= 1e-6 * diag)
                continue;
            const Vec3d n = face_normal(mi, hit.face);
            const double dev =
                std::abs(dot(p - pos(mi, mi.indices[3 * std::size_t{hit.face}]), n)) / diag;
            ++r.flat_vertices;
            r.flat_max_rel = std::max(r.flat_max_rel, dev);
            r.flat_above_1e6 += dev > 1e-6;
        }
    }
    if (!uv.d.empty()) {
        r.uv_samples_used = uv.d.size();
        r.uv_mean = std::accumulate(uv.d.begin(), uv.d.end(), 0.0) / double(uv.d.size());
        std::sort(uv.d.begin(), uv.d.end());
        r.uv_p95 = uv.d[std::min(uv.d.size() - 1, uv.d.size() * 95 / 100)];
        r.uv_max = uv.d.back();
    }
    return r;
}

}  // namespace meshpost
