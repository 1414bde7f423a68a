// SPDX-License-Identifier: Apache-2.0
// Selective subdivision's flatness test (SPEC §3: tau = n1·n2 for interior edges, the
// boundary turning angle for boundary and cut edges), the crease test of SPEC §4, and
// summarize_flatness(): the level-1 marks as summarize() (`meshpost info`) reports them.
#include "refine/flatness.h"

#include <algorithm>
#include <cmath>

namespace meshpost {
namespace detail {
std::vector<D3> unit_face_normals(const Mesh& m) {
    const std::size_t nf = m.face_count();
    std::vector<D3> n(nf);
    for (std::size_t f = 0; f < nf; ++f) {
        const D3 u = sub(m.positions[m.indices[3 * f + 1]], m.positions[m.indices[3 * f]]);
        const D3 v = sub(m.positions[m.indices[3 * f + 2]], m.positions[m.indices[3 * f]]);
        const D3 c = cross(u, v);
        const double l = norm(c);
        n[f] = l > 0 && std::isfinite(l) ? D3{c.x / l, c.y / l, c.z / l} : D3{0, 0, 0};
    }
    return n;
}

void mark_rough_edges(const Mesh& m, const Connectivity& c, std::span<const D3> fn,
                      double threshold, bool curve_creases, std::vector<std::uint8_t>& marked) {
    const std::uint32_t* idx = m.indices.data();
    auto dir = [&](std::uint32_t from, std::uint32_t to) {
        const D3 d = sub(m.positions[to], m.positions[from]);
        const double l = norm(d);
        return l > 0 ? D3{d.x / l, d.y / l, d.z / l} : D3{0, 0, 0};
    };
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        const std::uint32_t h = c.edge_half[e];
        double tau;
        if (c.edge_flags[e] == 0) {
            tau = dot(fn[h / 3], fn[c.twin[h] / 3]);
        } else if (!curve_creases && (c.edge_flags[e] & kEdgeCrease)) {
            tau = -1;  // creases are always refined
        } else {
            const std::uint32_t a = idx[h], b = idx[next_corner(h)];
            const D3 d = dir(a, b);
            tau = 1.0;
            if (c.boundary_degree[a] == 2) {
                const std::uint32_t n0 = c.boundary_next[2 * std::size_t(a)];
                const std::uint32_t n = n0 == b ? c.boundary_next[2 * std::size_t(a) + 1] : n0;
                if (n != kInvalidIndex && n != b) tau = std::min(tau, dot(dir(n, a), d));
            }
            if (c.boundary_degree[b] == 2) {
                const std::uint32_t n0 = c.boundary_next[2 * std::size_t(b)];
                const std::uint32_t n = n0 == a ? c.boundary_next[2 * std::size_t(b) + 1] : n0;
                if (n != kInvalidIndex && n != a) tau = std::min(tau, dot(d, dir(b, n)));
            }
        }
        marked[e] = !(tau > threshold);
    }
}

CreaseTest crease_test(const Mesh& in, const RefineOptions& options,
                       const std::vector<D3>& normals) {
    const bool features = options.rules == RefineRules::Features && !options.uniform;
    if (!options.keep_creases && !features) return {};
    const AttributeChannel* corner_normals = nullptr;
    for (const AttributeChannel& a : in.attributes)
        if (a.kind == AttributeKind::Normal && a.binding == Binding::PerCorner) corner_normals = &a;
    double angle = options.keep_creases ? double(options.crease_angle) : 4.0;
    if (features) angle = std::min(angle, double(options.feature_angle));
    const double cos_limit = std::cos(angle);
    return [&normals, corner_normals, cos_limit](std::uint32_t h, std::uint32_t t) {
        if (dot(normals[h / 3], normals[t / 3]) < cos_limit) return true;
        if (corner_normals) {
            const auto& ix = corner_normals->indices;
            return ix[h] != ix[next_corner(t)] || ix[next_corner(h)] != ix[t];
        }
        return false;
    };
}

Connectivity build_with_creases(const Mesh& in, const CreaseTest& crease, unsigned threads) {
    Connectivity c = build_connectivity(in, {}, threads);
    if (crease) cut_creases(in, c, crease);
    return c;
}

FlatnessSummary summarize_flatness(const Mesh& mesh, double threshold, const RefineOptions& options,
                                   const Connectivity& plain) {
    FlatnessSummary s;
    s.threshold = threshold;
    const std::vector<D3> fn = unit_face_normals(mesh);
    const CreaseTest crease = crease_test(mesh, options, fn);
    // Without a crease test, refine_level's connectivity is the plain one.
    const Connectivity cut = crease ? build_with_creases(mesh, crease) : Connectivity();
    const Connectivity& c = crease ? cut : plain;
    std::vector<std::uint8_t> marked(c.edge_count, 1);
    const bool features = options.rules == RefineRules::Features && !options.uniform;
    mark_rough_edges(mesh, c, fn, threshold, features, marked);
    s.edges = c.edge_count;
    for (std::uint32_t e = 0; e < c.edge_count; ++e) s.rough_edges += marked[e];
    // The histogram covers every manifold edge, creases included: on the connectivity
    // without crease cuts.
    for (std::uint32_t e = 0; e < plain.edge_count; ++e) {
        if (plain.edge_flags[e]) continue;
        const std::uint32_t h = plain.edge_half[e];
        const double tau = dot(fn[h / 3], fn[plain.twin[h] / 3]);
        ++s.interior_edges;
        s.histogram[std::min<std::size_t>(9, std::size_t(std::max(0.0, (tau + 1) * 5)))]++;
    }
    return s;
}

}  // namespace detail

FlatnessSummary summarize_flatness(const Mesh& mesh, double threshold,
                                   const RefineOptions& options) {
    return detail::summarize_flatness(mesh, threshold, options, detail::build_connectivity(mesh));
}

}  // namespace meshpost
