// Linear-time connectivity: a CSR list of outgoing half-edges per vertex gives
// each half-edge its opposite by scanning the (short) list of its destination.
#include "refine/connectivity.h"

namespace meshpost::detail {

Connectivity build_connectivity(const Mesh& mesh) {
    Connectivity c;
    const std::uint32_t nv = static_cast<std::uint32_t>(mesh.positions.size());
    const std::uint32_t nh = static_cast<std::uint32_t>(mesh.indices.size());
    const std::uint32_t* idx = mesh.indices.data();
    c.vertex_count = nv;
    c.face_count = nh / 3;

    // CSR lists of outgoing and incoming half-edges per vertex, in half-edge order
    // (deterministic). An edge's half-edges are found from its endpoint of lower
    // degree, so a vertex of valence k costs O(k), not O(k^2).
    std::vector<std::uint32_t> offset(nv + 1, 0);
    for (std::uint32_t h = 0; h < nh; ++h) ++offset[idx[h] + 1];
    for (std::uint32_t v = 0; v < nv; ++v) offset[v + 1] += offset[v];
    std::vector<std::uint32_t> out(nh), in(nh);
    {
        std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
        for (std::uint32_t h = 0; h < nh; ++h) out[fill[idx[h]]++] = h;
        // Every vertex has as many incoming as outgoing half-edges (faces are cycles).
        fill.assign(offset.begin(), offset.end() - 1);
        for (std::uint32_t h = 0; h < nh; ++h) in[fill[idx[next_corner(h)]]++] = h;
    }

    c.twin.assign(nh, kInvalidIndex);
    c.edge_of.assign(nh, kInvalidIndex);
    c.edge_half.reserve(nh / 2 + 16);
    c.edge_flags.reserve(nh / 2 + 16);
    for (std::uint32_t h = 0; h < nh; ++h) {
        if (c.edge_of[h] != kInvalidIndex) continue;
        const std::uint32_t a = idx[h], b = idx[next_corner(h)];
        const std::uint32_t e = static_cast<std::uint32_t>(c.edge_half.size());
        std::uint32_t same = 0, opposite = 0, the_opposite = kInvalidIndex;
        auto visit = [&](std::uint32_t g, bool is_same) {
            c.edge_of[g] = e;
            if (is_same) {
                ++same;
            } else {
                ++opposite;
                the_opposite = g;
            }
        };
        if (a == b) {
            for (std::uint32_t k = offset[a]; k < offset[a + 1]; ++k)
                if (idx[next_corner(out[k])] == a) visit(out[k], true);
        } else if (offset[a + 1] - offset[a] <= offset[b + 1] - offset[b]) {
            for (std::uint32_t k = offset[a]; k < offset[a + 1]; ++k)
                if (idx[next_corner(out[k])] == b) visit(out[k], true);
            for (std::uint32_t k = offset[a]; k < offset[a + 1]; ++k)
                if (idx[in[k]] == b) visit(in[k], false);
        } else {
            for (std::uint32_t k = offset[b]; k < offset[b + 1]; ++k)
                if (idx[in[k]] == a) visit(in[k], true);
            for (std::uint32_t k = offset[b]; k < offset[b + 1]; ++k)
                if (idx[next_corner(out[k])] == a) visit(out[k], false);
        }
        std::uint8_t flags = 0;
        if (same == 1 && opposite == 1 && a != b) {
            c.twin[h] = the_opposite;
            c.twin[the_opposite] = h;
        } else if (same + opposite == 1) {
            flags = kEdgeBoundary;
        } else {
            flags = kEdgeNonManifold;
        }
        c.edge_half.push_back(h);
        c.edge_flags.push_back(flags);
    }
    c.edge_count = static_cast<std::uint32_t>(c.edge_half.size());

    // Boundary/cut neighbours per vertex (for the 4-point rule).
    c.boundary_next.assign(2 * std::size_t(nv), kInvalidIndex);
    c.boundary_degree.assign(nv, 0);
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        if (c.edge_flags[e] == 0) continue;
        if (c.edge_flags[e] & kEdgeBoundary) ++c.boundary_edges;
        if (c.edge_flags[e] & kEdgeNonManifold) ++c.nonmanifold_edges;
        const std::uint32_t h = c.edge_half[e];
        const std::uint32_t a = idx[h], b = idx[next_corner(h)];
        if (a == b) continue;
        for (const auto& [v, w] : {std::pair{a, b}, std::pair{b, a}}) {
            const std::uint8_t d = c.boundary_degree[v];
            if (d < 2) c.boundary_next[2 * std::size_t(v) + d] = w;
            if (d < 255) c.boundary_degree[v] = static_cast<std::uint8_t>(d + 1);
        }
    }

    // Vertex fans.
    c.vertex_kind.assign(nv, VertexKind::Isolated);
    c.vertex_out.assign(nv, kInvalidIndex);
    c.valence.assign(nv, 0);
    for (std::uint32_t v = 0; v < nv; ++v) {
        const std::uint32_t degree = offset[v + 1] - offset[v];
        if (degree == 0) continue;
        std::uint32_t start = out[offset[v]];
        // Rotate clockwise (next(twin(h))) to the start of an open fan; bounded by degree.
        std::uint32_t steps = 0;
        bool closed = false;
        for (std::uint32_t h = start; steps <= degree; ++steps) {
            const std::uint32_t t = c.twin[h];
            if (t == kInvalidIndex) {
                start = h;
                break;
            }
            h = next_corner(t);
            if (h == out[offset[v]]) {
                closed = true;
                break;
            }
        }
        // Count the fan counter-clockwise from start.
        std::uint32_t faces = 0;
        std::uint32_t h = start;
        bool reached_end = false;
        for (; faces <= degree;) {
            ++faces;
            const std::uint32_t r = c.rotate(h);
            if (r == kInvalidIndex) {
                reached_end = true;
                break;
            }
            if (r == start) break;
            h = r;
        }
        const bool touches_cut = c.boundary_degree[v] > 2;
        if (faces == degree && closed && !reached_end && !touches_cut) {
            c.vertex_kind[v] = VertexKind::Interior;
            c.valence[v] = degree;
        } else if (faces == degree && reached_end && !touches_cut) {
            c.vertex_kind[v] = VertexKind::Boundary;
            c.valence[v] = degree + 1;
        } else {
            c.vertex_kind[v] = VertexKind::NonManifold;
            c.valence[v] = degree;
            ++c.nonmanifold_vertices;
        }
        c.vertex_out[v] = start;
    }
    return c;
}

}  // namespace meshpost::detail
