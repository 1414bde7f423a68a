// Linear-time connectivity: half-edges bucketed by lower endpoint (counting sort)
// pair each half-edge with its opposite; a walk with twin gives each vertex its
// fan. Meshes with a face that repeats a vertex take the general CSR builder.
#include "refine/connectivity.h"

#include <algorithm>

namespace meshpost::detail {
namespace {
struct OutEntry {
    std::uint32_t dest, third, h;
};
struct InEntry {
    std::uint32_t origin, h;
};
constexpr std::uint32_t kShortList = 64;
}  // namespace

namespace {

// Boundary/cut neighbours per vertex (for the 4-point rule), and the edge counts.
void boundary_neighbours(Connectivity& c, const std::uint32_t* idx) {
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

// The general builder: any mesh, faces with a repeated vertex included.
Connectivity build_general(const Mesh& mesh, const CreaseTest& crease) {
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
    for (std::uint32_t h = 0; h < nh; ++h) ++offset[idx[h] + 1];
    std::uint32_t max_degree = 0;
    for (std::uint32_t v = 0; v < nv; ++v) {
        max_degree = std::max(max_degree, offset[v + 1]);
        offset[v + 1] += offset[v];
    }
    std::vector<OutEntry> out(nh);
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
    // Calls f(h) for every half-edge v -> w.
    auto each = [&](std::uint32_t v, std::uint32_t w, auto&& f) {
        if (in.empty() || degree(v) <= degree(w)) {
            for (std::uint32_t k = offset[v]; k < offset[v + 1]; ++k)
                if (out[k].dest == w) f(out[k].h);
        } else {
            for (std::uint32_t k = offset[w]; k < offset[w + 1]; ++k)
                if (in[k].origin == v) f(in[k].h);
        }
    };

    c.twin.assign(nh, kInvalidIndex);
    c.edge_of.assign(nh, kInvalidIndex);
    c.edge_half.reserve(nh / 2 + 16);
    c.edge_flags.reserve(nh / 2 + 16);
    auto add_edge = [&](std::uint32_t a, std::uint32_t b, std::uint32_t first) {
        const std::uint32_t e = static_cast<std::uint32_t>(c.edge_half.size());
        std::uint32_t same = 0, opposite = 0, the_same = kInvalidIndex,
                      the_opposite = kInvalidIndex;
        each(a, b, [&](std::uint32_t g) {
            c.edge_of[g] = e;
            ++same;
            the_same = g;
        });
        if (a != b)
            each(b, a, [&](std::uint32_t g) {
                c.edge_of[g] = e;
                ++opposite;
                the_opposite = g;
            });
        std::uint8_t flags = 0;
        if (same == 1 && opposite == 1 && a != b) {
            if (crease && crease(the_same, the_opposite)) {
                flags = kEdgeCrease;
            } else {
                c.twin[the_same] = the_opposite;
                c.twin[the_opposite] = the_same;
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

    boundary_neighbours(c, idx);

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
            for (std::uint32_t h = start; faces <= d;) {
                ++faces;
                const std::uint32_t r = c.rotate(h);
                if (r == kInvalidIndex) {
                    reached_end = true;
                    break;
                }
                if (r == start) break;
                h = r;
            }
        }
        if (bd == 0 && faces == d && !reached_end) {
            c.vertex_kind[v] = VertexKind::Interior;
            c.valence[v] = d;
        } else if (bd == 2 && open_starts == 1 && faces == d && reached_end) {
            c.vertex_kind[v] = VertexKind::Boundary;
            c.valence[v] = d + 1;
        } else {
            c.vertex_kind[v] = VertexKind::NonManifold;
            c.valence[v] = d;
            ++c.nonmanifold_vertices;
        }
        c.vertex_out[v] = start;
    }
    c.across.assign(nh, kInvalidIndex);
    for (std::uint32_t h = 0; h < nh; ++h)
        if (c.twin[h] != kInvalidIndex) c.across[h] = idx[prev_corner(c.twin[h])];
    return c;
}

// A half-edge filed under its lower endpoint: `other` is the higher one, `third`
// the vertex of its face off the edge.
struct Bucketed {
    std::uint32_t other, h, third;
};
// Buckets up to this size pair their half-edges by scanning; longer ones use a
// per-vertex slot array, so a vertex of any degree costs O(degree).
constexpr std::uint32_t kScanBucket = 16;

[[gnu::always_inline]] inline std::uint8_t pair_flags(Connectivity& c, const CreaseTest& crease,
                                                      std::uint32_t same, std::uint32_t opposite,
                                                      const Bucketed& the_same,
                                                      const Bucketed& the_opposite) {
    if (same == 1 && opposite == 1) {
        if (crease && crease(the_same.h, the_opposite.h)) return kEdgeCrease;
        c.twin[the_same.h] = the_opposite.h;
        c.twin[the_opposite.h] = the_same.h;
        c.across[the_same.h] = the_opposite.third;
        c.across[the_opposite.h] = the_same.third;
        return 0;
    }
    return same + opposite == 1 ? kEdgeBoundary : kEdgeNonManifold;
}

// Faces without a repeated vertex. Every half-edge is filed (counting sort) under
// its lower endpoint, the ones leaving it ("up") first, in half-edge order, then
// the ones arriving at it ("down"); an edge is the set of half-edges with the same
// endpoints in one bucket. The result is the general builder's, array for array:
// edges are numbered by lower endpoint, then by first up half-edge (its pass 1),
// then edges with down half-edges only by their first half-edge (its pass 2); the
// fans are walked with twin as its long-list path does, which equals its short-list
// path when no face repeats a vertex.
Connectivity build_fast(const Mesh& mesh, const CreaseTest& crease, bool& degenerate) {
    Connectivity c;
    const std::uint32_t nv = static_cast<std::uint32_t>(mesh.positions.size());
    const std::uint32_t nh = static_cast<std::uint32_t>(mesh.indices.size());
    const std::uint32_t nf = nh / 3;
    const std::uint32_t* idx = mesh.indices.data();
    c.vertex_count = nv;
    c.face_count = nf;

    std::vector<std::uint32_t> begin(nv + 1, 0), up_fill(nv, 0), down_fill(nv, 0);
    c.valence.assign(nv, 0);  // the degree, until the fans are classified
    for (std::uint32_t f = 0; f < nf; ++f) {
        const std::uint32_t v[3] = {idx[3 * f], idx[3 * f + 1], idx[3 * f + 2]};
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0]) {
            degenerate = true;
            return {};
        }
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = v[k], b = v[k == 2 ? 0 : k + 1];
            ++c.valence[a];
            if (a < b)
                ++up_fill[a];
            else
                ++down_fill[b];
        }
    }
    std::uint32_t at = 0;
    for (std::uint32_t v = 0; v < nv; ++v) {
        const std::uint32_t up = up_fill[v], down = down_fill[v];
        begin[v] = at;
        up_fill[v] = at;
        down_fill[v] = at + up;
        at += up + down;
    }
    begin[nv] = at;
    std::vector<Bucketed> bucket(nh);
    for (std::uint32_t f = 0; f < nf; ++f) {
        const std::uint32_t v[3] = {idx[3 * f], idx[3 * f + 1], idx[3 * f + 2]};
        for (std::uint32_t k = 0; k < 3; ++k) {
            const std::uint32_t a = v[k], b = v[(k + 1) % 3], x = v[(k + 2) % 3];
            if (a < b)
                bucket[up_fill[a]++] = {b, 3 * f + k, x};
            else
                bucket[down_fill[b]++] = {a, 3 * f + k, x};
        }
    }
    std::vector<std::uint32_t>().swap(down_fill);
    // up_fill[v] is now where bucket v's down half-edges start.

    c.twin.assign(nh, kInvalidIndex);
    c.across.assign(nh, kInvalidIndex);
    c.edge_of.assign(nh, kInvalidIndex);
    c.edge_half.reserve(nh / 2 + 16);
    c.edge_flags.reserve(nh / 2 + 16);
    // Edges with down half-edges only get their ids after all others; until then
    // edge_of holds a tag counted down from kInvalidIndex - 1.
    std::uint32_t pending = 0;
    std::vector<std::uint8_t> pending_flags;
    auto tag = [](std::uint32_t p) { return kInvalidIndex - 1 - p; };
    std::vector<std::uint32_t> slot;  // long buckets: the id at each other endpoint
    struct Group {
        std::uint32_t same, opposite;
        Bucketed the_same, the_opposite;
    };
    std::vector<Group> groups;
    for (std::uint32_t v = 0; v < nv; ++v) {
        const Bucketed* b = bucket.data() + begin[v];
        const std::uint32_t n = begin[v + 1] - begin[v], nu = up_fill[v] - begin[v];
        if (n == 0) continue;
        if (n <= kScanBucket) {
            std::uint32_t id[kScanBucket];
            for (std::uint32_t i = 0; i < n; ++i) id[i] = kInvalidIndex;
            for (std::uint32_t i = 0; i < nu; ++i) {
                if (id[i] != kInvalidIndex) continue;
                const std::uint32_t e = static_cast<std::uint32_t>(c.edge_half.size());
                const std::uint32_t w = b[i].other;
                std::uint32_t same = 1, opposite = 0, the_opposite = i;
                id[i] = e;
                for (std::uint32_t j = i + 1; j < nu; ++j)
                    if (b[j].other == w) {
                        id[j] = e;
                        ++same;
                    }
                for (std::uint32_t j = nu; j < n; ++j)
                    if (b[j].other == w) {
                        id[j] = e;
                        ++opposite;
                        the_opposite = j;
                    }
                c.edge_half.push_back(b[i].h);
                c.edge_flags.push_back(
                    pair_flags(c, crease, same, opposite, b[i], b[the_opposite]));
            }
            for (std::uint32_t i = nu; i < n; ++i) {
                if (id[i] != kInvalidIndex) continue;
                const std::uint32_t w = b[i].other, t = tag(pending++);
                std::uint32_t count = 1;
                id[i] = t;
                for (std::uint32_t j = i + 1; j < n; ++j)
                    if (b[j].other == w) {
                        id[j] = t;
                        ++count;
                    }
                pending_flags.push_back(count == 1 ? kEdgeBoundary : kEdgeNonManifold);
            }
            for (std::uint32_t i = 0; i < n; ++i) c.edge_of[b[i].h] = id[i];
        } else {
            if (slot.empty()) slot.assign(nv, kInvalidIndex);
            const std::uint32_t e0 = static_cast<std::uint32_t>(c.edge_half.size());
            groups.clear();
            for (std::uint32_t i = 0; i < nu; ++i) {
                std::uint32_t& s = slot[b[i].other];
                if (s == kInvalidIndex) {
                    s = static_cast<std::uint32_t>(c.edge_half.size());
                    c.edge_half.push_back(b[i].h);
                    c.edge_flags.push_back(0);
                    groups.push_back({0, 0, b[i], b[i]});
                }
                ++groups[s - e0].same;
                c.edge_of[b[i].h] = s;
            }
            for (std::uint32_t i = nu; i < n; ++i) {
                std::uint32_t& s = slot[b[i].other];
                if (s == kInvalidIndex) {
                    s = tag(pending++);
                    pending_flags.push_back(kEdgeBoundary);
                } else if (s - e0 < groups.size()) {
                    ++groups[s - e0].opposite;
                    groups[s - e0].the_opposite = b[i];
                } else {
                    pending_flags[kInvalidIndex - 1 - s] = kEdgeNonManifold;
                }
                c.edge_of[b[i].h] = s;
            }
            for (std::uint32_t g = 0; g < groups.size(); ++g)
                c.edge_flags[e0 + g] = pair_flags(c, crease, groups[g].same, groups[g].opposite,
                                                  groups[g].the_same, groups[g].the_opposite);
            for (std::uint32_t i = 0; i < n; ++i) slot[b[i].other] = kInvalidIndex;
        }
    }
    std::vector<Bucketed>().swap(bucket);
    if (pending) {
        const std::uint32_t first_tag = tag(pending - 1);
        std::vector<std::uint32_t> final_id(pending, kInvalidIndex);
        for (std::uint32_t h = 0; h < nh; ++h) {
            const std::uint32_t x = c.edge_of[h];
            if (x < first_tag) continue;
            const std::uint32_t p = kInvalidIndex - 1 - x;
            if (final_id[p] == kInvalidIndex) {
                final_id[p] = static_cast<std::uint32_t>(c.edge_half.size());
                c.edge_half.push_back(h);
                c.edge_flags.push_back(pending_flags[p]);
            }
            c.edge_of[h] = final_id[p];
        }
    }
    c.edge_count = static_cast<std::uint32_t>(c.edge_half.size());
    boundary_neighbours(c, idx);

    // Fan starts: the first outgoing half-edge without a twin, else the first one.
    c.vertex_kind.assign(nv, VertexKind::Isolated);
    c.vertex_out.assign(nv, kInvalidIndex);
    std::vector<std::uint8_t> open(nv, 0);  // outgoing half-edges without twin, up to 2
    for (std::uint32_t h = 0; h < nh; ++h) {
        const std::uint32_t v = idx[h];
        if (c.twin[h] == kInvalidIndex) {
            if (open[v] == 0) c.vertex_out[v] = h;
            if (open[v] < 2) ++open[v];
        } else if (c.vertex_out[v] == kInvalidIndex) {
            c.vertex_out[v] = h;
        }
    }
    // The walks are chains of dependent loads (twin of the previous step), mostly
    // cache misses on a large mesh: kLanes vertices walk side by side so that their
    // misses overlap.
    constexpr std::uint32_t kLanes = 8;
    for (std::uint32_t v0 = 0; v0 < nv; v0 += kLanes) {
        const std::uint32_t lanes = std::min(kLanes, nv - v0);
        std::uint32_t h[kLanes], faces[kLanes];
        bool active[kLanes], reached_end[kLanes];
        bool any = false;
        for (std::uint32_t i = 0; i < lanes; ++i) {
            h[i] = c.vertex_out[v0 + i];
            faces[i] = 0;
            reached_end[i] = false;
            active[i] = c.valence[v0 + i] != 0;
            any |= active[i];
        }
        while (any) {
            any = false;
            for (std::uint32_t i = 0; i < lanes; ++i) {
                if (!active[i]) continue;
                // One step of: for (h = start; faces <= d;) { ++faces; r = rotate(h);
                // if (r == invalid) { reached_end; break; } if (r == start) break; h = r; }
                ++faces[i];
                const std::uint32_t r = c.rotate(h[i]);
                if (r == kInvalidIndex) {
                    reached_end[i] = true;
                    active[i] = false;
                } else if (r == c.vertex_out[v0 + i]) {
                    active[i] = false;
                } else {
                    h[i] = r;
                    active[i] = faces[i] <= c.valence[v0 + i];
                }
                any |= active[i];
            }
        }
        for (std::uint32_t i = 0; i < lanes; ++i) {
            const std::uint32_t v = v0 + i, d = c.valence[v];
            if (d == 0) continue;
            const std::uint8_t bd = c.boundary_degree[v];
            const std::uint32_t open_starts = bd != 0 ? open[v] : 0;
            if (bd == 0 && faces[i] == d && !reached_end[i]) {
                c.vertex_kind[v] = VertexKind::Interior;
            } else if (bd == 2 && open_starts == 1 && faces[i] == d && reached_end[i]) {
                c.vertex_kind[v] = VertexKind::Boundary;
                c.valence[v] = d + 1;
            } else {
                c.vertex_kind[v] = VertexKind::NonManifold;
                ++c.nonmanifold_vertices;
            }
        }
    }
    return c;
}

}  // namespace

Connectivity build_connectivity(const Mesh& mesh, const CreaseTest& crease) {
    bool degenerate = false;
    Connectivity c = build_fast(mesh, crease, degenerate);
    if (degenerate) return build_general(mesh, crease);
    return c;
}

}  // namespace meshpost::detail
