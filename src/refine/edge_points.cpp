// SPDX-License-Identifier: Apache-2.0
// Edge points of one level: the modified butterfly (SPEC §2) with the tension factor
// and sharp features (SPEC §4) at every marked edge. Every edge marked: a prefetched
// walk over the faces, on threads; else a sparse walk over the marked edges.
#include "refine/edge_points.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/huge_pages.h"
#include "refine/parallel.h"

namespace meshpost::detail {
namespace {

// Prefetch distance of the uniform edge-point loop, in faces.
constexpr std::uint32_t kAheadFaces = 8;

// What the edge points count, per thread.
struct EdgeCounts {
    std::size_t bounded = 0, tension = 0, fallback = 0, high_valence = 0;
    EdgeCounts& operator+=(const EdgeCounts& o) {
        bounded += o.bounded;
        tension += o.tension;
        fallback += o.fallback;
        high_valence += o.high_valence;
        return *this;
    }
};

}  // namespace

Status compute_edge_points(const Mesh& in, const SplitSize& size, const RefineOptions& options,
                           int level, unsigned threads, LevelWorkspace& ws,
                           std::vector<Vec3f>& positions, LevelStats& st,
                           Diagnostics& diagnostics) {
    const Connectivity& c = ws.conn;
    const std::vector<std::uint8_t>& marked = ws.marked;
    const StencilEvaluator& eval = *ws.eval;
    const bool features = eval.features();
    const std::size_t nf = in.face_count();
    const std::uint32_t nv = static_cast<std::uint32_t>(in.vertex_count());
    EdgeVertices& edge_vertex = ws.edge_vertex;
    edge_vertex.nv = nv;
    edge_vertex.every_edge = size.all_marked;
    if (!size.all_marked) edge_vertex.table.assign(c.edge_count, kInvalidIndex);
    // The point of the edge whose first half-edge is h, with its statistics (in
    // `n`: each thread counts its own, summed after); false if it is not finite.
    auto edge_point = [&](std::uint32_t h, Vec3f& v, EdgeCounts& n) {
        StencilRule rule;
        bool tension = false;
        D3 q = eval.rule_point(h, rule, tension);
        if (features) {
            double s = 1;
            q = eval.bounded(h, q, &s);
            n.bounded += s < 1;
        }
        v = {float(q.x), float(q.y), float(q.z)};
        if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) return false;
        n.tension += tension;
        if (rule == StencilRule::Fallback) ++n.fallback;
        n.high_valence +=
            eval.over_valence(in.indices[h]) || eval.over_valence(in.indices[next_corner(h)]);
        return true;
    };
    EdgeCounts counts;
    auto overflow = [&](std::uint32_t e) {
        return make_error(ErrorCode::InvalidMesh,
                          "NUMERIC_OVERFLOW: level " + std::to_string(level) + " edge " +
                              std::to_string(e) + " gives a non-finite point");
    };
    // Whether h is its edge's first half-edge (edge_half[e]), without reading
    // edge_half for an edge with a twin: that is the half-edge going up, a < b.
    auto first_half = [&](std::uint32_t h, std::uint32_t e) {
        return c.twin[h] != kInvalidIndex ? in.indices[h] < in.indices[next_corner(h)]
                                          : c.edge_half[e] == h;
    };
    if (size.all_marked) {
        // Edge e's point is vertex nv + e. Walking the faces rather than the edges
        // reads each edge's own face sequentially (its first half-edge h is the one
        // going up, a < b, when it has a twin); only the twin's face and the stencil
        // positions are random accesses.
        positions.reserve(std::size_t(nv) + c.edge_count);
        advise_huge_pages(positions);
        positions.resize(std::size_t(nv) + c.edge_count);
        std::copy(in.positions.begin(), in.positions.end(), positions.begin());
        Vec3f* np = positions.data() + nv;
        const std::uint32_t* idx = in.indices.data();
        const Vec3f* pos = in.positions.data();
        const std::uint32_t* twin = c.twin.data();
        const std::uint32_t* across = c.across.data();
        // Each edge's point is written by the face of its first half-edge only, so
        // contiguous face ranges write disjoint points: the same for any thread count.
        const unsigned chunks = chunk_count(nf, threads, kFacesPerThread);
        std::vector<EdgeCounts> chunk_counts(chunks);
        std::vector<std::uint8_t> chunk_finite(chunks, 1);
        run_chunks(chunks, nf, [&](unsigned chunk, std::size_t f0, std::size_t f1) {
            EdgeCounts n;
            bool finite = true;
            for (std::uint32_t f = static_cast<std::uint32_t>(f0); f < f1; ++f) {
                // The stencil's reads are scattered and the loop is bound by them: ask
                // for the twin faces' wings two steps ahead, then the positions.
                if (f + 2 * kAheadFaces < nf) {
                    const std::uint32_t g = 3 * (f + 2 * kAheadFaces);
                    for (std::uint32_t k = 0; k < 3; ++k)
                        if (twin[g + k] != kInvalidIndex) __builtin_prefetch(across + twin[g + k]);
                }
                if (f + kAheadFaces < nf) {
                    const std::uint32_t g = 3 * (f + kAheadFaces);
                    for (std::uint32_t k = 0; k < 3; ++k) {
                        __builtin_prefetch(pos + idx[g + k]);
                        __builtin_prefetch(np + c.edge_of[g + k], 1);
                        if (across[g + k] != kInvalidIndex) __builtin_prefetch(pos + across[g + k]);
                        const std::uint32_t t = twin[g + k];
                        if (t == kInvalidIndex) continue;
                        const std::uint32_t tn = across[next_corner(t)],
                                            tp = across[prev_corner(t)];
                        if (tn != kInvalidIndex) __builtin_prefetch(pos + tn);
                        if (tp != kInvalidIndex) __builtin_prefetch(pos + tp);
                    }
                }
                for (std::uint32_t k = 0; k < 3; ++k) {
                    const std::uint32_t h = 3 * f + k, e = c.edge_of[h];
                    if (first_half(h, e)) finite &= edge_point(h, np[e], n);
                }
            }
            chunk_counts[chunk] = n;
            chunk_finite[chunk] = finite;
        });
        bool finite = true;
        for (unsigned k = 0; k < chunks; ++k) {
            counts += chunk_counts[k];
            finite &= chunk_finite[k] != 0;
        }
        if (!finite) {
            // Report the first edge, as the edge loop would.
            Vec3f v;
            for (std::uint32_t e = 0; e < c.edge_count; ++e)
                if (!edge_point(c.edge_half[e], v, counts)) return overflow(e);
        }
    } else {
        positions.reserve(nv + size.new_vertices);
        advise_huge_pages(positions);
        positions.assign(in.positions.begin(), in.positions.end());
        for (std::uint32_t e = 0; e < c.edge_count; ++e) {
            if (!marked[e]) continue;
            Vec3f v;
            if (!edge_point(c.edge_half[e], v, counts)) return overflow(e);
            edge_vertex.table[e] = static_cast<std::uint32_t>(positions.size());
            positions.push_back(v);
        }
    }
    st.bounded_edges += counts.bounded;
    st.tension_edges += counts.tension;
    st.fallback_edges += counts.fallback;
    if (counts.high_valence)
        diagnostics.push_back({Diagnostic::Kind::Note,
                               "level " + std::to_string(level) + ": " +
                                   std::to_string(counts.high_valence) +
                                   " edges at vertices of valence over " +
                                   std::to_string(options.max_stencil_valence) +
                                   " used the other endpoint's rule or the 8-point fallback",
                               {}});
    return Ok{};
}

}  // namespace meshpost::detail
