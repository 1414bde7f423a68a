// SPDX-License-Identifier: Apache-2.0
// Linear-time connectivity (the refiner's first stage): per-vertex CSR lists of
// half-edges pair each half-edge with its opposite, and give each vertex its kind,
// valence and fan. Implements SPEC §2 ("regular" = interior valence 6; boundary and
// the rules' fallbacks need each vertex's fan) and §2.5: edges of 3+ faces, or of
// two inconsistently oriented faces, are cut as boundaries (kEdgeNonManifold), and
// creases are cut the same way on purpose (kEdgeCrease, docs/algorithm.md §1).
#include "refine/connectivity.h"

#include <algorithm>
#include <bit>
#include <thread>
#include <utility>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace meshpost::detail {
namespace {
struct OutEntry {
    std::uint32_t dest, third, h;
};
struct InEntry {
    std::uint32_t origin, h;
};
constexpr std::uint32_t kShortList = 64;
constexpr std::uint32_t kPrefetchVertices = 8;
// Threads of the pairing: each takes at least this many half-edges (as
// refine.cpp's kFacesPerThread faces).
constexpr std::uint32_t kHalfEdgesPerThread = 3 << 15;

// out[k] = {j < d : y[j] == x[k]} as a bit set, for k < d <= kShortList. x and y
// hold kShortList entries; those from d on are read, and do not count.
// Branch-free: which entries match is not predictable.
void match_masks(const std::uint32_t* x, const std::uint32_t* y, std::uint32_t d,
                 std::uint64_t* out) {
    const std::uint64_t live = d == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << d) - 1;
#if defined(__SSE2__)
    static_assert(kShortList % 4 == 0);
    auto mask4 = [](__m128i a, __m128i b) {
        return static_cast<std::uint64_t>(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, b))));
    };
    if (d <= 8) {
        // The usual case (valence up to 8), in registers: 4 comparisons a row.
        const __m128i y0 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(y));
        const __m128i y1 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(y + 4));
        for (std::uint32_t k = 0; k < d; ++k) {
            const __m128i xk = _mm_set1_epi32(static_cast<int>(x[k]));
            out[k] = (mask4(xk, y0) | mask4(xk, y1) << 4) & live;
        }
        return;
    }
    for (std::uint32_t k = 0; k < d; ++k) {
        const __m128i xk = _mm_set1_epi32(static_cast<int>(x[k]));
        std::uint64_t m = 0;
        for (std::uint32_t q = 0; q < d; q += 4)
            m |= mask4(xk, _mm_loadu_si128(reinterpret_cast<const __m128i*>(y + q))) << q;
        out[k] = m & live;
    }
#else
    for (std::uint32_t k = 0; k < d; ++k) {
        std::uint64_t m = 0;
        for (std::uint32_t j = 0; j < d; ++j) m |= std::uint64_t(y[j] == x[k]) << j;
        out[k] = m & live;
    }
#endif
}

// Boundary/cut neighbours per vertex (for the 4-point rule), in edge order.
void boundary_neighbours(const std::uint32_t* idx, Connectivity& c) {
    const std::uint32_t nv = c.vertex_count;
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
}

// How a walk around a vertex's fan went: where it began, how many outgoing
// half-edges have no twin, how many faces it passed, and whether it ran into an
// open end (rather than coming back to the start).
struct FanWalk {
    std::uint32_t start, open_starts, faces;
    bool reached_end;
};

// The walk counter-clockwise (rotate = twin(prev(h))) from half-edge `start` around
// its vertex, until it comes back to `start` or runs into an open end, bounded by
// d + 1 faces (d outgoing half-edges): the general path's and cut_creases' walk.
FanWalk walk_fan(const Connectivity& c, std::uint32_t start, std::uint32_t open_starts,
                 std::uint32_t d) {
    FanWalk w{start, open_starts, 0, false};
    for (std::uint32_t h = start; w.faces <= d;) {
        ++w.faces;
        const std::uint32_t r = c.rotate(h);
        if (r == kInvalidIndex) {
            w.reached_end = true;
            break;
        }
        if (r == start) break;
        h = r;
    }
    return w;
}

// The vertex's kind, valence and fan start, by the same rule on both paths: d
// outgoing half-edges, open_edges incident boundary or cut edges.
void set_vertex_fan(Connectivity& c, std::uint32_t v, std::uint32_t d, std::uint32_t open_edges,
                    const FanWalk& w, std::uint32_t& nonmanifold_vertices) {
    if (open_edges == 0 && w.faces == d && !w.reached_end) {
        c.vertex_kind[v] = VertexKind::Interior;
        c.valence[v] = d;
    } else if (open_edges == 2 && w.open_starts == 1 && w.faces == d && w.reached_end) {
        c.vertex_kind[v] = VertexKind::Boundary;
        c.valence[v] = d + 1;
    } else {
        c.vertex_kind[v] = VertexKind::NonManifold;
        c.valence[v] = d;
        ++nonmanifold_vertices;
    }
    c.vertex_out[v] = w.start;
}
void set_vertex_fan(Connectivity& c, std::uint32_t v, std::uint32_t d, std::uint32_t open_edges,
                    const FanWalk& w) {
    set_vertex_fan(c, v, d, open_edges, w, c.nonmanifold_vertices);
}

// The pairing and the fans of a mesh without degenerate faces, creases or a vertex
// of degree over kShortList, from each vertex's own list alone: in v's list, the
// entries with dest y are the half-edges v -> y, and those with third y are in the
// faces of the half-edges y -> v (which is their previous corner). So edge (v, y)
// is manifold iff y appears once as a dest and once as a third, and v's fan is a
// walk in its list. Each edge is handled at its lower endpoint, in the order that
// build()'s two passes give: from a's list for a -> b with a < b, then the edges
// that only go downwards, by their first half-edge. Same result as build(), without
// reading the other endpoint's list.
struct Downward {
    std::uint32_t first, v, y;  // lowest half-edge y -> v (y > v); v's list holds them
};
// What pairing the vertices of one range gives besides the per-half-edge and
// per-vertex tables: its edges (ids from 0 in the range, in vertex order), the
// downward edges and its count of non-manifold vertices.
struct SliceEdges {
    Table<std::uint32_t>& edge_half;
    Table<std::uint8_t>& edge_flags;
    std::vector<Downward>& downward;
    std::uint32_t& nonmanifold_vertices;
};

// pair_in_slices() for the vertices [v0, v1): writes the entries of the half-edges
// of the edges whose lower endpoint is in the range, and those vertices' fans.
void pair_range(const std::uint32_t* idx, const std::vector<std::uint32_t>& offset,
                const Table<std::uint32_t>& out, Connectivity& c, std::uint32_t v0,
                std::uint32_t v1, SliceEdges se) {
    auto& downward = se.downward;
    // Zeroed once: match_masks reads whole vectors past d (stale entries, masked off).
    std::uint32_t hs[kShortList], dest[kShortList] = {}, third[kShortList] = {};
    // Bit sets over the list: col[k] = {j : third_j == dest_k} (the half-edges
    // dest_k -> v), row[k] = {j : dest_j == third_k} (the v -> third_k).
    std::uint64_t col[kShortList], row[kShortList];
    std::uint8_t dest_as_dest[kShortList], third_as_third[kShortList];
    bool first_dest[kShortList], first_third[kShortList];
    const std::uint32_t nv = c.vertex_count;
    auto cut = [&](std::uint32_t g, std::uint32_t e) {
        c.edge_of[g] = e;
        c.twin[g] = c.across[g] = kInvalidIndex;
    };
    auto last_bit = [](std::uint64_t m) { return 63 - std::countl_zero(m); };
    // Without -mpopcnt, std::popcount is a library call: the hot tests avoid it.
    auto one_bit = [](std::uint64_t m) { return m != 0 && (m & (m - 1)) == 0; };
    for (std::uint32_t v = v0; v < v1; ++v) {
        const std::uint32_t d = offset[v + 1] - offset[v];
        if (d == 0) continue;
        const std::uint32_t* sl = out.data() + offset[v];
        {
            // The half-edges written here are scattered: ask for the lines a few
            // vertices ahead (the list entries themselves are read in order).
            const std::uint32_t ahead = std::min(nv, v + kPrefetchVertices);
            for (std::uint32_t k = offset[ahead]; k < offset[std::min(nv, ahead + 1)]; ++k) {
                const std::uint32_t g = out[k];
                __builtin_prefetch(idx + g);
                __builtin_prefetch(c.edge_of.data() + g, 1);
                __builtin_prefetch(c.twin.data() + g, 1);
                __builtin_prefetch(c.across.data() + g, 1);
            }
        }
        for (std::uint32_t k = 0; k < d; ++k) {
            hs[k] = sl[k];
            dest[k] = idx[next_corner(sl[k])];
            third[k] = idx[prev_corner(sl[k])];
        }
        // When every col and row has one bit (an interior fan, the usual case), no
        // dest and no third repeats, and the counts of repeats need no more
        // comparisons.
        match_masks(dest, third, d, col);
        match_masks(third, dest, d, row);
        bool permutation = true;
        for (std::uint32_t k = 0; k < d; ++k) permutation &= one_bit(col[k]) && one_bit(row[k]);
        if (permutation) {
            for (std::uint32_t k = 0; k < d; ++k) {
                dest_as_dest[k] = third_as_third[k] = 1;
                first_dest[k] = first_third[k] = true;
            }
        } else {
            std::uint64_t same_dest[kShortList], same_third[kShortList];
            match_masks(dest, dest, d, same_dest);
            match_masks(third, third, d, same_third);
            for (std::uint32_t k = 0; k < d; ++k) {
                const std::uint64_t dd = same_dest[k], tt = same_third[k];
                const std::uint64_t before = (std::uint64_t(1) << k) - 1;
                dest_as_dest[k] = static_cast<std::uint8_t>(std::popcount(dd));
                third_as_third[k] = static_cast<std::uint8_t>(std::popcount(tt));
                first_dest[k] = (dd & before) == 0;
                first_third[k] = (tt & before) == 0;
            }
        }
        // Edges at v: manifold ones pair their two half-edges.
        std::uint32_t open_edges = 0;
        std::uint64_t emit = 0;  // entries that start an edge handled here
        for (std::uint32_t k = 0; k < d; ++k) {
            const bool manifold = dest_as_dest[k] == 1 && one_bit(col[k]);
            open_edges += first_dest[k] && !manifold;
            emit |= std::uint64_t(first_dest[k] && dest[k] > v) << k;
        }
        for (; emit != 0; emit &= emit - 1) {
            const std::uint32_t k = static_cast<std::uint32_t>(std::countr_zero(emit));
            const std::uint32_t y = dest[k];
            const int dt = col[k] == 0 ? 0 : one_bit(col[k]) ? 1 : 2;  // 2: two or more
            const bool manifold = dest_as_dest[k] == 1 && dt == 1;
            const std::uint32_t e = static_cast<std::uint32_t>(se.edge_half.size());
            // The tables are not initialised: every half-edge is written here.
            if (manifold) {
                const std::uint32_t mate = last_bit(col[k]);
                const std::uint32_t h = hs[k], t = prev_corner(hs[mate]);
                c.edge_of[h] = c.edge_of[t] = e;
                c.twin[h] = t;
                c.twin[t] = h;
                c.across[h] = dest[mate];
                c.across[t] = third[k];
            } else {
                for (std::uint32_t j = 0; j < d; ++j) {
                    if (dest[j] == y) cut(hs[j], e);
                    if (third[j] == y) cut(prev_corner(hs[j]), e);
                }
            }
            se.edge_half.push_back(hs[k]);
            se.edge_flags.push_back(manifold                          ? 0
                                    : dest_as_dest[k] == 1 && dt == 0 ? kEdgeBoundary
                                                                      : kEdgeNonManifold);
        }
        if (!permutation)
            for (std::uint32_t k = 0; k < d; ++k) {
                // y only as a third: the half-edges y -> v, no v -> y.
                const std::uint32_t y = third[k];
                if (row[k] != 0 || !first_third[k]) continue;
                ++open_edges;
                if (y < v) continue;
                std::uint32_t first = prev_corner(hs[k]);
                for (std::uint32_t j = k + 1; j < d; ++j)
                    if (third[j] == y) first = std::min(first, prev_corner(hs[j]));
                downward.push_back({first, v, y});
            }
        // v's fan, as build() walks it in the list.
        std::uint32_t s0 = 0, open_starts = 0, faces = 0;
        bool reached_end = false;
        if (open_edges != 0)
            for (std::uint32_t k = 0; k < d; ++k)
                if (!(dest_as_dest[k] == 1 && one_bit(col[k])) && open_starts++ == 0) s0 = k;
        for (std::uint32_t k = s0; faces <= d;) {
            ++faces;
            if (!(one_bit(row[k]) && third_as_third[k] == 1)) {
                reached_end = true;
                break;
            }
            const std::uint32_t r = last_bit(row[k]);
            if (r == s0) break;
            k = r;
        }
        set_vertex_fan(c, v, d, open_edges, {hs[s0], open_starts, faces, reached_end},
                       se.nonmanifold_vertices);
    }
}

// The pairing and the fans (see above) on `threads` threads: contiguous vertex
// ranges pair their own edges (numbered from 0 in each range, then shifted by the
// ranges before); the same edges, ids and tables for any thread count.
void pair_in_slices(const std::uint32_t* idx, const std::vector<std::uint32_t>& offset,
                    const Table<std::uint32_t>& out, Connectivity& c, unsigned threads) {
    std::vector<Downward> downward;
    c.vertex_kind.assign(c.vertex_count, VertexKind::Isolated);
    c.vertex_out.assign(c.vertex_count, kInvalidIndex);
    c.valence.assign(c.vertex_count, 0);
    const std::uint32_t nv = c.vertex_count;
    const std::uint32_t nh = static_cast<std::uint32_t>(c.edge_of.size());
    const unsigned chunks = static_cast<unsigned>(
        std::clamp<std::size_t>(threads, 1, std::max<std::size_t>(1, nh / kHalfEdgesPerThread)));
    if (chunks <= 1) {
        pair_range(idx, offset, out, c, 0, nv,
                   {c.edge_half, c.edge_flags, downward, c.nonmanifold_vertices});
    } else {
        // Ranges of equal half-edge counts (offset is their prefix sum).
        std::vector<std::uint32_t> bound(chunks + 1, nv);
        bound[0] = 0;
        for (unsigned k = 1; k < chunks; ++k)
            bound[k] = static_cast<std::uint32_t>(
                std::lower_bound(offset.begin(), offset.end(), std::uint64_t(nh) * k / chunks) -
                offset.begin());
        struct Local {
            Table<std::uint32_t> edge_half;
            Table<std::uint8_t> edge_flags;
            std::vector<Downward> downward;
            std::uint32_t nonmanifold_vertices = 0;
        };
        std::vector<Local> local(chunks);
        auto range = [&](unsigned k) {
            Local& l = local[k];
            const std::size_t expect = (offset[bound[k + 1]] - offset[bound[k]]) / 2 + 16;
            l.edge_half.reserve(expect);
            l.edge_flags.reserve(expect);
            pair_range(idx, offset, out, c, bound[k], bound[k + 1],
                       {l.edge_half, l.edge_flags, l.downward, l.nonmanifold_vertices});
        };
        {
            std::vector<std::thread> pool;
            for (unsigned k = 1; k < chunks; ++k) pool.emplace_back(range, k);
            range(0);
            for (std::thread& t : pool) t.join();
        }
        std::vector<std::uint32_t> base(chunks + 1, 0);
        for (unsigned k = 0; k < chunks; ++k) {
            base[k + 1] = base[k] + static_cast<std::uint32_t>(local[k].edge_half.size());
            c.nonmanifold_vertices += local[k].nonmanifold_vertices;
            downward.insert(downward.end(), local[k].downward.begin(), local[k].downward.end());
        }
        c.edge_half.resize(base[chunks]);
        c.edge_flags.resize(base[chunks]);
        // Shift each range's ids, on the same threads: an edge belongs to the range of
        // its lower endpoint (the downward edges' entries are written below).
        auto shift = [&](unsigned k) {
            std::copy(local[k].edge_half.begin(), local[k].edge_half.end(),
                      c.edge_half.begin() + base[k]);
            std::copy(local[k].edge_flags.begin(), local[k].edge_flags.end(),
                      c.edge_flags.begin() + base[k]);
            const std::uint32_t h0 = static_cast<std::uint32_t>(std::uint64_t(nh) * k / chunks);
            const std::uint32_t h1 =
                static_cast<std::uint32_t>(std::uint64_t(nh) * (k + 1) / chunks);
            for (std::uint32_t h = h0; h < h1; ++h) {
                const std::uint32_t lo = std::min(idx[h], idx[next_corner(h)]);
                const unsigned r = static_cast<unsigned>(
                    std::upper_bound(bound.begin() + 1, bound.end(), lo) - bound.begin() - 1);
                c.edge_of[h] += base[r];
            }
        };
        std::vector<std::thread> pool;
        for (unsigned k = 1; k < chunks; ++k) pool.emplace_back(shift, k);
        shift(0);
        for (std::thread& t : pool) t.join();
    }
    auto cut = [&](std::uint32_t g, std::uint32_t e) {
        c.edge_of[g] = e;
        c.twin[g] = c.across[g] = kInvalidIndex;
    };
    // The edges that only go downwards, by their first half-edge.
    std::sort(downward.begin(), downward.end(),
              [](const Downward& a, const Downward& b) { return a.first < b.first; });
    for (const Downward& dw : downward) {
        const std::uint32_t e = static_cast<std::uint32_t>(c.edge_half.size());
        const std::uint32_t* sl = out.data() + offset[dw.v];
        std::uint32_t count = 0;
        for (std::uint32_t j = 0; j < offset[dw.v + 1] - offset[dw.v]; ++j)
            if (idx[prev_corner(sl[j])] == dw.y) {
                cut(prev_corner(sl[j]), e);
                ++count;
            }
        c.edge_half.push_back(dw.first);
        c.edge_flags.push_back(count == 1 ? kEdgeBoundary : kEdgeNonManifold);
    }
    c.edge_count = static_cast<std::uint32_t>(c.edge_half.size());
}

Connectivity build(const Mesh& mesh, const CreaseTest& crease, bool allow_fast, unsigned threads) {
    Connectivity c;
    const std::uint32_t nv = static_cast<std::uint32_t>(mesh.positions.size());
    const std::uint32_t nh = static_cast<std::uint32_t>(mesh.indices.size());
    const std::uint32_t* idx = mesh.indices.data();
    c.vertex_count = nv;
    c.face_count = nh / 3;

    // CSR list of outgoing half-edges per vertex, each with its destination and the
    // third vertex of its face inline, so that pairing half-edges and walking a
    // vertex's fan read contiguous memory. Vertices of high degree also get a list
    // of incoming half-edges, so that an edge is always searched from its endpoint
    // of lower degree: valence k costs O(k), not O(k^2).
    std::vector<std::uint32_t> offset(nv + 1, 0);
    std::uint32_t degenerate = 0;
    for (std::uint32_t f = 0; f < c.face_count; ++f) {
        const std::uint32_t a = idx[3 * f], b = idx[3 * f + 1], cc = idx[3 * f + 2];
        degenerate += a == b || b == cc || cc == a;
        ++offset[a + 1];
        ++offset[b + 1];
        ++offset[cc + 1];
    }
    std::uint32_t max_degree = 0;
    for (std::uint32_t v = 0; v < nv; ++v) {
        max_degree = std::max(max_degree, offset[v + 1]);
        offset[v + 1] += offset[v];
    }
    // edge_of first: a uniform level keeps only edge_of to write its faces, and frees
    // the rest (refine.cpp), which then lies in one block with the CSR list's, large
    // enough for the face buffer when the allocator does not return it.
    c.edge_of.resize(nh);  // not initialised yet
    c.edge_half.reserve(nh / 2 + 16);
    c.edge_flags.reserve(nh / 2 + 16);
    c.degenerate_faces = degenerate;
    if (allow_fast && !crease && max_degree <= kShortList && degenerate == 0) {
        // The per-vertex path's list holds only the half-edges (4 bytes, not 12):
        // less to scatter, and a third of the memory; their faces give the rest.
        Table<std::uint32_t> out(nh);  // written in full below
        {
            std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
            for (std::uint32_t h = 0; h < nh; ++h) out[fill[idx[h]]++] = h;
        }
        c.twin.resize(nh);
        c.across.resize(nh);
        pair_in_slices(idx, offset, out, c, threads);  // writes every half-edge's entries
        boundary_neighbours(idx, c);
        return c;
    }
    Table<OutEntry> out(nh);  // written in full below
    std::vector<InEntry> in;
    {
        std::vector<std::uint32_t> fill(offset.begin(), offset.end() - 1);
        for (std::uint32_t f = 0; f < c.face_count; ++f) {
            const std::uint32_t a = idx[3 * f], b = idx[3 * f + 1], cc = idx[3 * f + 2];
            out[fill[a]++] = {b, cc, 3 * f};
            out[fill[b]++] = {cc, a, 3 * f + 1};
            out[fill[cc]++] = {a, b, 3 * f + 2};
        }
        if (max_degree > kShortList) {
            // Every vertex has as many incoming as outgoing half-edges (faces are cycles).
            in.resize(nh);
            fill.assign(offset.begin(), offset.end() - 1);
            for (std::uint32_t h = 0; h < nh; ++h) in[fill[idx[next_corner(h)]]++] = {idx[h], h};
        }
    }
    auto degree = [&](std::uint32_t v) { return offset[v + 1] - offset[v]; };
    // Calls f(h, third) for every half-edge v -> w (third: its face's other vertex).
    auto each = [&](std::uint32_t v, std::uint32_t w, auto&& f) {
        if (in.empty() || degree(v) <= degree(w)) {
            for (std::uint32_t k = offset[v]; k < offset[v + 1]; ++k)
                if (out[k].dest == w) f(out[k].h, out[k].third);
        } else {
            for (std::uint32_t k = offset[w]; k < offset[w + 1]; ++k)
                if (in[k].origin == v) f(in[k].h, idx[prev_corner(in[k].h)]);
        }
    };

    std::fill(c.edge_of.begin(), c.edge_of.end(), kInvalidIndex);
    c.twin.assign(nh, kInvalidIndex);
    c.across.assign(nh, kInvalidIndex);
    auto add_edge = [&](std::uint32_t a, std::uint32_t b, std::uint32_t first) {
        const std::uint32_t e = static_cast<std::uint32_t>(c.edge_half.size());
        std::uint32_t same = 0, opposite = 0, the_same = kInvalidIndex,
                      the_opposite = kInvalidIndex, same_third = 0, opposite_third = 0;
        each(a, b, [&](std::uint32_t g, std::uint32_t third) {
            c.edge_of[g] = e;
            ++same;
            the_same = g;
            same_third = third;
        });
        if (a != b)
            each(b, a, [&](std::uint32_t g, std::uint32_t third) {
                c.edge_of[g] = e;
                ++opposite;
                the_opposite = g;
                opposite_third = third;
            });
        std::uint8_t flags = 0;
        if (same == 1 && opposite == 1 && a != b) {
            if (crease && crease(the_same, the_opposite)) {
                flags = kEdgeCrease;
            } else {
                c.twin[the_same] = the_opposite;
                c.twin[the_opposite] = the_same;
                c.across[the_same] = opposite_third;
                c.across[the_opposite] = same_third;
            }
        } else if (same + opposite == 1) {
            flags = kEdgeBoundary;
        } else {
            flags = kEdgeNonManifold;
        }
        c.edge_half.push_back(first);
        c.edge_flags.push_back(flags);
    };
    // Pass 1: every edge with a half-edge a -> b, a < b, from a's list (the first
    // such entry in the list stands for the edge).
    for (std::uint32_t a = 0; a < nv; ++a) {
        for (std::uint32_t k = offset[a]; k < offset[a + 1]; ++k) {
            const std::uint32_t b = out[k].dest;
            if (b <= a) continue;
            bool seen = false;
            if (degree(a) <= kShortList) {
                for (std::uint32_t j = offset[a]; j < k && !seen; ++j) seen = out[j].dest == b;
            } else {
                seen = c.edge_of[out[k].h] != kInvalidIndex;  // paired with an earlier a -> b
            }
            if (!seen) add_edge(a, b, out[k].h);
        }
    }
    // Pass 2 (sequential): half-edges a -> b with a >= b and no b -> a.
    for (std::uint32_t h = 0; h < nh; ++h)
        if (c.edge_of[h] == kInvalidIndex) add_edge(idx[h], idx[next_corner(h)], h);
    c.edge_count = static_cast<std::uint32_t>(c.edge_half.size());

    boundary_neighbours(idx, c);

    // Vertex fans: one walk counter-clockwise (rotate = twin(prev(h))) from the
    // fan's start, bounded by the vertex degree. The start is any half-edge when
    // the vertex has no boundary/cut edge, else its outgoing half-edge without a
    // twin. Short lists are walked inside the CSR slice: the edge (v, y) is
    // manifold iff the slice holds exactly one v -> y (dest) and one y -> v (third).
    c.vertex_kind.assign(nv, VertexKind::Isolated);
    c.vertex_out.assign(nv, kInvalidIndex);
    c.valence.assign(nv, 0);
    for (std::uint32_t v = 0; v < nv; ++v) {
        const std::uint32_t d = degree(v);
        if (d == 0) continue;
        const std::uint8_t bd = c.boundary_degree[v];
        std::uint32_t start = out[offset[v]].h;
        std::uint32_t open_starts = 0, faces = 0;
        bool reached_end = false;
        if (d <= kShortList && !crease) {
            const OutEntry* sl = out.data() + offset[v];
            // Index in the slice of the manifold partner across edge (v, y), or d.
            auto across = [&](std::uint32_t y) {
                std::uint32_t hit = d, n_dest = 0, n_third = 0;
                for (std::uint32_t k = 0; k < d; ++k) {
                    if (sl[k].dest == y) {
                        ++n_dest;
                        hit = k;
                    }
                    n_third += sl[k].third == y;
                }
                return n_dest == 1 && n_third == 1 ? hit : d;
            };
            std::uint32_t s0 = 0;
            if (bd != 0) {
                for (std::uint32_t k = 0; k < d; ++k) {
                    // No twin for v -> dest: edge (v, dest) is not manifold.
                    std::uint32_t n_dest = 0, n_third = 0;
                    for (std::uint32_t j = 0; j < d; ++j) {
                        n_dest += sl[j].dest == sl[k].dest;
                        n_third += sl[j].third == sl[k].dest;
                    }
                    if (!(n_dest == 1 && n_third == 1) && open_starts++ == 0) s0 = k;
                }
            }
            start = sl[s0].h;
            for (std::uint32_t k = s0; faces <= d;) {
                ++faces;
                const std::uint32_t r = across(sl[k].third);
                if (r == d) {
                    reached_end = true;
                    break;
                }
                if (r == s0) break;
                k = r;
            }
        } else {
            if (bd != 0)
                for (std::uint32_t k = offset[v]; k < offset[v + 1]; ++k)
                    if (c.twin[out[k].h] == kInvalidIndex && open_starts++ == 0) start = out[k].h;
            const FanWalk w = walk_fan(c, start, open_starts, d);
            faces = w.faces;
            reached_end = w.reached_end;
        }
        set_vertex_fan(c, v, d, bd, {start, open_starts, faces, reached_end});
    }
    return c;
}
}  // namespace

std::optional<PackedParent> PackedParent::pack(std::span<const std::uint32_t> indices,
                                               const Connectivity& c) {
    const std::uint32_t nv = c.vertex_count, nf = c.face_count, ne = c.edge_count;
    const std::size_t nh = 3 * std::size_t(nf);
    if (c.nonmanifold_edges != 0 || c.nonmanifold_vertices != 0 || c.degenerate_faces != 0 ||
        indices.size() != nh || std::uint64_t(12) * nf >= kInvalidIndex ||
        std::uint64_t(nv) + ne >= kInvalidIndex)
        return std::nullopt;
    for (const std::uint8_t f : c.edge_flags)
        if ((f & ~kEdgeBoundary) != 0) return std::nullopt;
    for (std::uint32_t v = 0; v < nv; ++v)
        if (c.vertex_kind[v] == VertexKind::Interior && c.valence[v] < 3) return std::nullopt;
    PackedParent p;
    p.vertex_count = nv;
    p.face_count = nf;
    p.edge_count = ne;
    p.boundary_edges = c.boundary_edges;
    const std::size_t words = 3 * nh + ne + 2 * std::size_t(nv) + (std::size_t(nv) + 3) / 4;
    p.bytes_ = words * sizeof(std::uint32_t);
    p.block_ = static_cast<std::uint32_t*>(allocate_pages(p.bytes_));
    std::uint32_t* w = p.block_;
    for (const auto& [from, n] :
         {std::pair{indices.data(), nh}, std::pair{c.twin.data(), nh},
          std::pair{c.edge_of.data(), nh}, std::pair{c.edge_half.data(), std::size_t(ne)},
          std::pair{c.vertex_out.data(), std::size_t(nv)},
          std::pair{c.valence.data(), std::size_t(nv)}})
        w = std::copy(from, from + n, w);
    std::copy(c.vertex_kind.begin(), c.vertex_kind.end(), reinterpret_cast<VertexKind*>(w));
    return p;
}

PackedParent::~PackedParent() {
    if (block_) free_pages(block_, bytes_);
}

std::optional<Connectivity> derive_uniform_connectivity(const PackedParent& pc, const Mesh& child) {
    const std::uint32_t nv = pc.vertex_count, nf = pc.face_count, ne = pc.edge_count;
    const std::uint32_t nh = 3 * nf;
    if (child.indices.size() != 12 * std::size_t(nf) ||
        child.positions.size() != std::size_t(nv) + ne)
        return std::nullopt;
    const std::uint32_t* idx = pc.indices();

    // Child half-edge 12f + 3i + j is corner j of child face 4f + i. The parent's
    // half-edge 3f + k (c_k -> c_k+1, new vertex m_k) splits into A = c_k -> m_k
    // (12f + 4k) and B = m_k -> c_k+1 (12f + kB[k]).
    static constexpr std::uint32_t kB[3] = {3, 7, 2};
    auto half_a = [](std::uint32_t p) { return 12 * (p / 3) + 4 * (p % 3); };
    auto half_b = [](std::uint32_t p) { return 12 * (p / 3) + kB[p % 3]; };

    // build()'s edge order on the child, which this reproduces:
    // 1. at each old vertex v (all lower than the new ones), one edge v -> m per
    //    parent half-edge leaving v, in half-edge order: child edge id = the parent
    //    half-edge's place in the per-vertex list of outgoing half-edges (slot);
    // 2. at each new vertex m_e, in the order of e, the edges inside the parent faces
    //    to a higher new vertex, in the order of their half-edge from m_e;
    // 3. the edges m -> c that only go downwards (the second halves of the parent's
    //    boundary half-edges), in half-edge order.
    Table<std::uint32_t> slot(nh);  // written in full below
    {
        std::vector<std::uint32_t> fill(std::size_t(nv) + 1, 0);
        for (std::uint32_t h = 0; h < nh; ++h) ++fill[idx[h] + 1];
        for (std::uint32_t v = 0; v < nv; ++v) fill[v + 1] += fill[v];
        for (std::uint32_t h = 0; h < nh; ++h) slot[h] = fill[idx[h]]++;
    }
    // Step 2's edges per parent face: (m0 m2) by half-edges 12f+1 / 12f+11, (m1 m0)
    // by 5 / 9, (m2 m1) by 6 / 10; each belongs to its lower endpoint m_min(e_a, e_b).
    struct Inner {
        std::uint32_t a, b, ha, hb;  // edge ids of its endpoints; half-edges from m_a, m_b
    };
    auto inner = [](const std::uint32_t* e, std::uint32_t h, Inner* in) {
        in[0] = {e[0], e[2], h + 1, h + 11};
        in[1] = {e[1], e[0], h + 5, h + 9};
        in[2] = {e[2], e[1], h + 6, h + 10};
    };
    std::vector<std::uint32_t> bucket(std::size_t(ne) + 1, 0);
    for (std::uint32_t f = 0; f < nf; ++f) {
        Inner in[3];
        inner(pc.edge_of() + 3 * f, 12 * f, in);
        for (const Inner& x : in) ++bucket[std::min(x.a, x.b) + 1];
    }
    for (std::uint32_t e = 0; e < ne; ++e) bucket[e + 1] += bucket[e];

    Connectivity c;
    c.vertex_count = nv + ne;
    c.face_count = 4 * nf;
    c.edge_count = 6 * nf + pc.boundary_edges;
    const std::uint32_t nch = 12 * nf;
    c.twin.resize(nch);  // every table below is written in full
    c.across.resize(nch);
    c.edge_of.resize(nch);
    c.edge_half.resize(c.edge_count);
    c.edge_flags.resize(c.edge_count);
    std::uint32_t next_downward = 6 * nf;
    for (std::uint32_t f = 0; f < nf; ++f) {
        const std::uint32_t h = 12 * f;
        const std::uint32_t* pe = pc.edge_of() + 3 * f;
        const std::uint32_t m[3] = {nv + pe[0], nv + pe[1], nv + pe[2]};
        const std::uint32_t* corner = idx + 3 * f;
        // The outer half-edges, in the order of their B halves (12f+2, +3, +7), which
        // is the order of step 3.
        for (const std::uint32_t k : {2u, 0u, 1u}) {
            const std::uint32_t p = 3 * f + k, a = h + 4 * k, b = h + kB[k];
            const std::uint32_t t = pc.twin()[p], e = slot[p];
            c.edge_of[a] = e;
            c.edge_half[e] = a;
            if (t != kInvalidIndex) {
                const std::uint32_t g = 3 * (t / 3), j = t % 3;
                c.twin[a] = half_b(t);
                c.twin[b] = half_a(t);
                c.across[a] = nv + pc.edge_of()[g + (j + 1) % 3];
                c.across[b] = nv + pc.edge_of()[g + (j + 2) % 3];
                c.edge_of[b] = slot[t];
                c.edge_flags[e] = 0;
            } else {
                c.twin[a] = c.twin[b] = c.across[a] = c.across[b] = kInvalidIndex;
                c.edge_flags[e] = kEdgeBoundary;
                c.edge_of[b] = next_downward;
                c.edge_half[next_downward] = b;
                c.edge_flags[next_downward++] = kEdgeBoundary;
            }
        }
        // The inner half-edges: twins and wings inside the parent face.
        static constexpr std::uint32_t kPair[6][2] = {{1, 11}, {11, 1}, {5, 9},
                                                      {9, 5},  {6, 10}, {10, 6}};
        const std::uint32_t wing[6] = {m[1], corner[0], m[2], corner[1], m[0], corner[2]};
        for (int i = 0; i < 6; ++i) {
            c.twin[h + kPair[i][0]] = h + kPair[i][1];
            c.across[h + kPair[i][0]] = wing[i];
        }
        Inner in[3];
        inner(pe, h, in);
        std::uint32_t low[3], high[3], owner[3];
        for (int i = 0; i < 3; ++i) {
            const bool a_lower = in[i].a < in[i].b;
            low[i] = a_lower ? in[i].ha : in[i].hb;
            high[i] = a_lower ? in[i].hb : in[i].ha;
            owner[i] = std::min(in[i].a, in[i].b);
        }
        // Two of them may share their lower endpoint: ids in half-edge order.
        int order[3] = {0, 1, 2};
        std::sort(order, order + 3, [&](int x, int y) { return low[x] < low[y]; });
        for (const int i : order) {
            const std::uint32_t e = 3 * nf + bucket[owner[i]]++;
            c.edge_of[low[i]] = c.edge_of[high[i]] = e;
            c.edge_half[e] = low[i];
            c.edge_flags[e] = 0;
        }
    }

    c.vertex_kind.resize(c.vertex_count);
    c.vertex_out.resize(c.vertex_count);
    c.valence.resize(c.vertex_count);
    for (std::uint32_t v = 0; v < nv; ++v) {
        // An old vertex keeps its fan; its child fan starts at the first half of the
        // parent's start.
        c.vertex_kind[v] = pc.vertex_kind()[v];
        c.valence[v] = pc.valence()[v];
        c.vertex_out[v] =
            pc.vertex_out()[v] == kInvalidIndex ? kInvalidIndex : half_a(pc.vertex_out()[v]);
    }
    for (std::uint32_t e = 0; e < ne; ++e) {
        // A new vertex: six faces inside, three on a boundary edge (its fan starts at
        // the B half, the only half-edge leaving it without a twin).
        const std::uint32_t v = nv + e, p = pc.edge_half()[e], t = pc.twin()[p];
        static constexpr std::uint32_t kFirstOut[3] = {1, 5, 2};  // lowest from m_k
        if (t == kInvalidIndex) {
            c.vertex_kind[v] = VertexKind::Boundary;
            c.valence[v] = 4;
            c.vertex_out[v] = half_b(p);
        } else {
            c.vertex_kind[v] = VertexKind::Interior;
            c.valence[v] = 6;
            c.vertex_out[v] =
                std::min(12 * (p / 3) + kFirstOut[p % 3], 12 * (t / 3) + kFirstOut[t % 3]);
        }
    }
    boundary_neighbours(child.indices.data(), c);
    return c;
}

bool cut_creases(const Mesh& mesh, Connectivity& c, const CreaseTest& crease) {
    const std::uint32_t* idx = mesh.indices.data();
    const std::uint32_t nh = static_cast<std::uint32_t>(mesh.indices.size());
    std::vector<std::uint8_t> affected;
    // In half-edge order (the faces' data is read in sequence; a crease test is
    // symmetric), each manifold edge once, from its half-edge of lower index.
    for (std::uint32_t h = 0; h < nh; ++h) {
        const std::uint32_t t = c.twin[h];
        if (t == kInvalidIndex || t < h || !crease(h, t)) continue;
        if (affected.empty()) affected.assign(c.vertex_count, 0);
        c.edge_flags[c.edge_of[h]] = kEdgeCrease;
        c.twin[h] = c.twin[t] = kInvalidIndex;
        c.across[h] = c.across[t] = kInvalidIndex;
        affected[idx[h]] = affected[idx[t]] = 1;
    }
    if (affected.empty()) return false;
    c.boundary_edges = c.nonmanifold_edges = 0;
    boundary_neighbours(idx, c);
    // The fans of the vertices at a cut, as build()'s general path walks them: from
    // the first outgoing half-edge without a twin (in half-edge order), if any.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> outgoing;  // (vertex, half-edge)
    for (std::uint32_t h = 0; h < nh; ++h)
        if (affected[idx[h]]) outgoing.emplace_back(idx[h], h);
    std::sort(outgoing.begin(), outgoing.end());
    for (std::size_t i = 0; i < outgoing.size();) {
        const std::uint32_t v = outgoing[i].first;
        std::size_t j = i;
        while (j < outgoing.size() && outgoing[j].first == v) ++j;
        const std::uint32_t d = static_cast<std::uint32_t>(j - i);
        const std::uint8_t bd = c.boundary_degree[v];
        std::uint32_t start = outgoing[i].second, open_starts = 0;
        if (bd != 0)
            for (std::size_t k = i; k < j; ++k)
                if (c.twin[outgoing[k].second] == kInvalidIndex && open_starts++ == 0)
                    start = outgoing[k].second;
        if (c.vertex_kind[v] == VertexKind::NonManifold) --c.nonmanifold_vertices;
        set_vertex_fan(c, v, d, bd, walk_fan(c, start, open_starts, d));
        i = j;
    }
    return true;
}

Connectivity build_connectivity(const Mesh& mesh, const CreaseTest& crease, unsigned threads) {
    return build(mesh, crease, true, threads);
}

Connectivity build_connectivity_general(const Mesh& mesh, const CreaseTest& crease) {
    return build(mesh, crease, false, 1);
}

}  // namespace meshpost::detail
