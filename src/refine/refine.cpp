// SPDX-License-Identifier: Apache-2.0
// The refinement driver: per level, connectivity -> flatness marks (SPEC §3) ->
// neighbour dilation (paper §4.1) -> edge points (SPEC §2, §4) -> 1→2/1→3/1→4
// splits (paper Fig. 2) -> attributes on their own connectivity (SPEC §5).
#include "meshpost/refine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "core/huge_pages.h"
#include "refine/connectivity.h"
#include "refine/stencil.h"
#include "refine/tangents.h"

namespace meshpost {
namespace {

using detail::Connectivity;
using detail::D3;
using detail::next_corner;
using detail::prev_corner;

// Prefetch distance of the uniform edge-point loop, in faces.
constexpr std::uint32_t kAheadFaces = 8;

// Threads inside a level: each takes at least this many faces (fewer faces, fewer
// threads; a level under twice this runs on the calling thread alone, no thread
// started). Chosen by measurement (docs/benchmarks.md, 2026-12-21).
constexpr std::size_t kFacesPerThread = 1 << 15;

// How many contiguous chunks [0, n) is cut into for `threads` threads.
unsigned chunk_count(std::size_t n, unsigned threads, std::size_t min_per_chunk) {
    const std::size_t most = std::max<std::size_t>(1, n / min_per_chunk);
    return static_cast<unsigned>(std::clamp<std::size_t>(threads, 1, most));
}

// Runs body(chunk, begin, end) on `chunks` contiguous slices of [0, n), slice k
// being [n k / chunks, n (k + 1) / chunks); the calling thread takes slice 0. The
// slices depend on the chunk count only, and each writes its own results.
template <class Body>
void run_chunks(unsigned chunks, std::size_t n, const Body& body) {
    auto bound = [&](unsigned k) { return n * k / chunks; };
    if (chunks <= 1) {
        body(0u, std::size_t(0), n);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(chunks - 1);
    for (unsigned k = 1; k < chunks; ++k)
        pool.emplace_back([&body, &bound, k] { body(k, bound(k), bound(k + 1)); });
    body(0u, std::size_t(0), bound(1));
    for (std::thread& t : pool) t.join();
}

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

D3 sub(const Vec3f& a, const Vec3f& b) {
    return {double(a.x) - b.x, double(a.y) - b.y, double(a.z) - b.z};
}
double dot(const D3& a, const D3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

std::vector<D3> unit_face_normals(const Mesh& m) {
    const std::size_t nf = m.face_count();
    std::vector<D3> n(nf);
    for (std::size_t f = 0; f < nf; ++f) {
        const D3 u = sub(m.positions[m.indices[3 * f + 1]], m.positions[m.indices[3 * f]]);
        const D3 v = sub(m.positions[m.indices[3 * f + 2]], m.positions[m.indices[3 * f]]);
        D3 c{u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x};
        const double l = std::sqrt(dot(c, c));
        n[f] = l > 0 && std::isfinite(l) ? D3{c.x / l, c.y / l, c.z / l} : D3{0, 0, 0};
    }
    return n;
}

// Flatness of every edge (SPEC §3): interior: n1·n2; boundary/cut: the smaller
// cosine of the turning angle to its neighbouring boundary edges.
// With `curve_creases` (feature rules), a crease is judged like a boundary, by the
// turning of its curve; else (keep_creases) it is always refined.
void mark_rough_edges(const Mesh& m, const Connectivity& c, std::span<const D3> fn,
                      double threshold, bool curve_creases, std::vector<std::uint8_t>& marked) {
    const std::uint32_t* idx = m.indices.data();
    auto dir = [&](std::uint32_t from, std::uint32_t to) {
        D3 d = sub(m.positions[to], m.positions[from]);
        const double l = std::sqrt(dot(d, d));
        return l > 0 ? D3{d.x / l, d.y / l, d.z / l} : D3{0, 0, 0};
    };
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        const std::uint32_t h = c.edge_half[e];
        double tau;
        if (c.edge_flags[e] == 0) {
            tau = dot(fn[h / 3], fn[c.twin[h] / 3]);
        } else if (!curve_creases && (c.edge_flags[e] & detail::kEdgeCrease)) {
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

// Child faces of a parent are described by codes: 0..2 = parent corner k,
// 3..5 = the new vertex on the parent's half-edge k-3 (from corner k-3 to k-2).
struct Child {
    std::uint8_t c[3];
};

// pattern = mask of split half-edges (bits 0..2) | 8 if the 1→3 quad is cut
// along its second diagonal. Writes up to 4 children; returns their count.
inline int children_of(std::uint8_t pattern, Child* out) {
    const int mask = pattern & 7;
    switch (mask) {
        case 0:
            out[0] = {{0, 1, 2}};
            return 1;
        case 7:
            out[0] = {{0, 3, 5}};
            out[1] = {{3, 1, 4}};
            out[2] = {{5, 4, 2}};
            out[3] = {{3, 4, 5}};
            return 4;
        case 1:
        case 2:
        case 4: {
            const std::uint8_t i = mask == 1 ? 0 : mask == 2 ? 1 : 2;
            const std::uint8_t a = i, b = (i + 1) % 3, cc = (i + 2) % 3, m = 3 + i;
            out[0] = {{a, m, cc}};
            out[1] = {{m, b, cc}};
            return 2;
        }
        default: {
            // Two split edges; i = the unsplit half-edge, from corner i to i+1.
            const std::uint8_t i = mask == 6 ? 0 : mask == 5 ? 1 : 2;
            // Rotate so that the unsplit edge is (c -> a): a = i+1, b = i+2, c = i.
            const std::uint8_t a = (i + 1) % 3, b = (i + 2) % 3, cc = i;
            const std::uint8_t m0 = 3 + a, m1 = 3 + b;  // on a->b and b->c
            out[0] = {{m0, b, m1}};
            if (pattern & 8) {
                out[1] = {{a, m0, cc}};
                out[2] = {{m0, m1, cc}};
            } else {
                out[1] = {{a, m0, m1}};
                out[2] = {{a, m1, cc}};
            }
            return 3;
        }
    }
}

void average_into(const AttributeChannel& ch, std::uint32_t i, std::uint32_t j, float* out) {
    const std::uint8_t n = ch.components;
    const float* a = ch.values.data() + std::size_t(i) * n;
    const float* b = ch.values.data() + std::size_t(j) * n;
    switch (ch.kind) {
        case AttributeKind::Joints:
        case AttributeKind::Weights:
        case AttributeKind::Id:
            // Joint sets cannot be blended index-wise: the pair is carried from the
            // first endpoint, so JOINTS_n and WEIGHTS_n stay consistent.
            for (int k = 0; k < n; ++k) out[k] = a[k];
            return;
        default:
            break;
    }
    for (int k = 0; k < n; ++k) out[k] = 0.5f * (a[k] + b[k]);
    // A tangent's w is a handedness sign (±1), never a blend of two.
    if (ch.kind == AttributeKind::Tangent && n == 4) out[3] = a[3];
    if (ch.kind == AttributeKind::Normal || ch.kind == AttributeKind::Tangent) {
        const int m = std::min<int>(n, 3);
        double l = 0;
        for (int k = 0; k < m; ++k) l += double(out[k]) * out[k];
        l = std::sqrt(l);
        if (l > 0)
            for (int k = 0; k < m; ++k) out[k] = float(out[k] / l);
    }
}

// What the input holds that the refiner treats specially (reported once).
void report_input(const Connectivity& c, Diagnostics& diagnostics) {
    auto note = [&](Diagnostic::Kind kind, std::string text) {
        diagnostics.push_back({kind, std::move(text), {}});
    };
    if (c.nonmanifold_edges)
        note(Diagnostic::Kind::Repair,
             std::to_string(c.nonmanifold_edges) +
                 " non-manifold or inconsistently oriented edges are refined as "
                 "boundaries (the mesh is cut there)");
    if (c.nonmanifold_vertices)
        note(Diagnostic::Kind::Note,
             std::to_string(c.nonmanifold_vertices) +
                 " non-manifold vertices use the boundary or fallback rules");
    std::size_t isolated = 0;
    for (auto k : c.vertex_kind) isolated += k == detail::VertexKind::Isolated;
    if (isolated)
        note(Diagnostic::Kind::Note,
             std::to_string(isolated) + " isolated vertices are kept unchanged");
    if (c.degenerate_faces)
        note(Diagnostic::Kind::Note,
             std::to_string(c.degenerate_faces) +
                 " faces with a repeated vertex are refined as cut (they stay degenerate)");
}

// The new vertex of each split edge e: nv + e when every edge splits (no table
// then: on a 1M-face level it would be 6.7 MB of fresh pages), else a table.
struct EdgeVertices {
    bool every_edge = true;
    std::uint32_t nv = 0;
    std::vector<std::uint32_t> table;  ///< when not every edge splits: vertex, or kInvalid
    std::uint32_t operator[](std::uint32_t e) const { return every_edge ? nv + e : table[e]; }
};

// Skinning (glTF JOINTS_n / WEIGHTS_n, per vertex): the new vertex on edge (a, b)
// gets the union of both endpoints' joints with averaged weights, the four
// largest kept (ties: lower joint id) and renormalised to sum 1.
void blend_skin_weights(const Mesh& in, const Connectivity& c,
                        const std::vector<std::uint8_t>& marked, const EdgeVertices& edge_vertex,
                        Mesh& out) {
    for (std::size_t ji = 0; ji < in.attributes.size(); ++ji) {
        const AttributeChannel& jin = in.attributes[ji];
        if (jin.kind != AttributeKind::Joints || jin.binding != Binding::PerVertex) continue;
        const std::string suffix =
            jin.name.substr(std::min(jin.name.size(), jin.name.rfind('_') + 1));
        for (std::size_t wi = 0; wi < in.attributes.size(); ++wi) {
            const AttributeChannel& win = in.attributes[wi];
            if (win.kind != AttributeKind::Weights || win.binding != Binding::PerVertex ||
                win.components != jin.components ||
                win.name.substr(std::min(win.name.size(), win.name.rfind('_') + 1)) != suffix)
                continue;
            const int n = jin.components;
            AttributeChannel& jo = out.attributes[ji];
            AttributeChannel& wo = out.attributes[wi];
            for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                if (!marked[e]) continue;
                const std::uint32_t h = c.edge_half[e];
                const std::uint32_t v[2] = {in.indices[h], in.indices[next_corner(h)]};
                std::pair<float, float> cand[8];  // (joint, weight)
                int m = 0;
                for (std::uint32_t vv : v)
                    for (int k = 0; k < n; ++k) {
                        const float joint = jin.values[std::size_t(vv) * n + k];
                        const float weight = 0.5f * win.values[std::size_t(vv) * n + k];
                        int at = 0;
                        while (at < m && cand[at].first != joint) ++at;
                        if (at == m) cand[m++] = {joint, 0.0f};
                        cand[at].second += weight;
                    }
                for (int i = 1; i < m; ++i)  // insertion sort: at most 8 candidates
                    for (int k = i; k > 0; --k) {
                        const auto& x = cand[k];
                        const auto& y = cand[k - 1];
                        if (!(x.second > y.second || (x.second == y.second && x.first < y.first)))
                            break;
                        std::swap(cand[k], cand[k - 1]);
                    }
                float sum = 0;
                for (int k = 0; k < std::min(m, n); ++k) sum += cand[k].second;
                const std::size_t at = std::size_t(edge_vertex[e]) * n;
                for (int k = 0; k < n; ++k) {
                    const bool used = k < m && sum > 0;
                    jo.values[at + k] = used ? cand[k].first : 0.0f;
                    wo.values[at + k] = used ? cand[k].second / sum : 0.0f;
                }
            }
            break;
        }
    }
}

bool butterfly_channel(const AttributeChannel& ch, const RefineOptions& options) {
    return ((options.attribute_interpolation == AttributeInterpolation::Butterfly &&
             (ch.kind == AttributeKind::TexCoord || ch.kind == AttributeKind::Color)) ||
            ch.kind == AttributeKind::MorphDelta) &&
           ch.binding != Binding::PerFace;
}

// Edge stencils of the marked edges in CSR form, for butterfly attribute weights.
struct EdgeStencils {
    std::vector<std::uint32_t> begin;  ///< per edge + 1
    std::vector<detail::StencilTerm> terms;
    std::span<const detail::StencilTerm> of(std::uint32_t e) const {
        return {terms.data() + begin[e], terms.data() + begin[e + 1]};
    }
};

// Vertex -> incident faces (CSR), for the chart test of per-corner channels.
struct VertexFaces {
    std::vector<std::uint32_t> begin;
    std::vector<std::uint32_t> faces;
    explicit VertexFaces(const Mesh& m) : begin(m.vertex_count() + 1, 0), faces(m.indices.size()) {
        for (const std::uint32_t v : m.indices) ++begin[v + 1];
        for (std::size_t v = 0; v < m.vertex_count(); ++v) begin[v + 1] += begin[v];
        std::vector<std::uint32_t> at(begin.begin(), begin.end() - 1);
        for (std::size_t h = 0; h < m.indices.size(); ++h)
            faces[at[m.indices[h]]++] = static_cast<std::uint32_t>(h / 3);
    }
};

// The butterfly helpers stay out of line: inlined, they change how GCC compiles
// refine_level's hot loops (about 1% more instructions in linear mode).
[[gnu::noinline]] void butterfly_value(const AttributeChannel& ch,
                                       std::span<const detail::StencilTerm> terms,
                                       const std::uint32_t* value_of, float* out) {
    const std::uint8_t n = ch.components;
    double acc[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < terms.size(); ++i) {
        const std::uint32_t value = value_of ? value_of[i] : terms[i].vertex;
        const float* v = ch.values.data() + std::size_t(value) * n;
        for (int k = 0; k < n; ++k) acc[k] += terms[i].weight * v[k];
    }
    for (int k = 0; k < n; ++k) {
        float x = static_cast<float>(acc[k]);
        if (ch.kind == AttributeKind::Color) x = std::clamp(x, 0.0f, 1.0f);
        out[k] = x;
    }
}

// The per-corner value index of every stencil vertex, if each vertex of the faces
// around the edge's endpoints has one value there (no seam inside the stencil).
[[gnu::noinline]] bool chart_values(const Mesh& m, const AttributeChannel& ch,
                                    const VertexFaces& vf, std::uint32_t v0, std::uint32_t v1,
                                    std::span<const detail::StencilTerm> terms,
                                    std::vector<std::pair<std::uint32_t, std::uint32_t>>& seen,
                                    std::vector<std::uint32_t>& value_of) {
    seen.clear();
    for (const std::uint32_t v : {v0, v1})
        for (std::uint32_t i = vf.begin[v]; i < vf.begin[v + 1]; ++i) {
            const std::uint32_t f = vf.faces[i];
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t vert = m.indices[3 * f + k], val = ch.indices[3 * f + k];
                auto it = std::find_if(seen.begin(), seen.end(),
                                       [&](const auto& p) { return p.first == vert; });
                if (it == seen.end())
                    seen.emplace_back(vert, val);
                else if (it->second != val &&
                         !std::equal(ch.values.begin() + std::size_t(val) * ch.components,
                                     ch.values.begin() + std::size_t(val + 1) * ch.components,
                                     ch.values.begin() + std::size_t(it->second) * ch.components))
                    return false;  // a seam: two values (equal values are one, as on
                                   // either side of a crease cut a level before)
            }
        }
    value_of.resize(terms.size());
    for (std::size_t i = 0; i < terms.size(); ++i) {
        auto it = std::find_if(seen.begin(), seen.end(),
                               [&](const auto& p) { return p.first == terms[i].vertex; });
        if (it == seen.end()) return false;
        value_of[i] = it->second;
    }
    return true;
}

// Stencils of the marked edges when a channel is butterfly-interpolated (else
// empty), and the vertex-face lists when such a channel is per corner.
[[gnu::noinline]] EdgeStencils butterfly_stencils(const Mesh& in, const Connectivity& c,
                                                  const std::vector<std::uint8_t>& marked,
                                                  const detail::StencilEvaluator& eval,
                                                  const RefineOptions& options,
                                                  std::optional<VertexFaces>& vertex_faces) {
    EdgeStencils stencils;
    for (const AttributeChannel& a : in.attributes) {
        if (!butterfly_channel(a, options)) continue;
        if (stencils.begin.empty()) {
            stencils.begin.assign(std::size_t(c.edge_count) + 1, 0);
            for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                if (marked[e]) eval.edge_stencil(e, stencils.terms);
                stencils.begin[e + 1] = static_cast<std::uint32_t>(stencils.terms.size());
            }
        }
        if (a.binding == Binding::PerCorner && !vertex_faces) vertex_faces.emplace(in);
    }
    return stencils;
}

[[gnu::noinline]] void butterfly_per_vertex(const AttributeChannel& a, const Connectivity& c,
                                            const std::vector<std::uint8_t>& marked,
                                            const EdgeVertices& edge_vertex,
                                            const EdgeStencils& stencils, AttributeChannel& o) {
    for (std::uint32_t e = 0; e < c.edge_count; ++e)
        if (marked[e])
            butterfly_value(a, stencils.of(e), nullptr,
                            o.values.data() + std::size_t(edge_vertex[e]) * a.components);
}

struct LevelResult {
    Mesh mesh;
    LevelStats stats;
    /// When this level split every edge of a clean mesh and another level follows.
    std::optional<detail::PackedParent> parent;
};

// `owned` is the caller's intermediate mesh when `in` is one (levels 2+), whose
// positions a uniform level may free once its edge points are computed. `parent`
// is what the level before kept when `in` is the split of every edge of its input.
// Crease edges (keep_creases, or the feature rules): dihedral angle above the crease
// angle, or a seam of a per-corner Normal channel. Empty when neither is on.
// `normals` are the unit face normals of `in`.
detail::CreaseTest crease_test(const Mesh& in, const RefineOptions& options,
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

// The connectivity with the crease cuts: built on the fast path without them, then
// cut (the general path the crease test needs costs twice as much on a 1.1M-face
// level).
Connectivity build_with_creases(const Mesh& in, const detail::CreaseTest& crease,
                                unsigned threads = 1) {
    Connectivity c = detail::build_connectivity(in, {}, threads);
    if (crease) detail::cut_creases(in, c, crease);
    return c;
}

Result<LevelResult> refine_level(const Mesh& in, Mesh* owned,
                                 std::optional<detail::PackedParent> parent,
                                 const RefineOptions& options, int level,
                                 Diagnostics& diagnostics) {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    LevelStats st;
    st.level = level;
    st.vertices_in = in.vertex_count();
    st.faces_in = in.face_count();

    const bool features = options.rules == RefineRules::Features && !options.uniform;
    const unsigned threads =
        options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
    // Derived, before this level allocates anything large: the parent's copy is
    // given back first (levels 2+ of a uniform refinement of a clean mesh).
    std::optional<Connectivity> derived;
    if (parent) derived = detail::derive_uniform_connectivity(*parent, in);
    parent.reset();
    st.connectivity_derived = derived.has_value();
    // Face normals serve the flatness test, the tension factor and the crease test:
    // none for a uniform level without tension or creases.
    const std::vector<D3> fn = options.uniform && !options.tension.enabled && !options.keep_creases
                                   ? std::vector<D3>()
                                   : unit_face_normals(in);
    const detail::CreaseTest crease = crease_test(in, options, fn);
    Connectivity c = derived ? std::move(*derived) : build_with_creases(in, crease, threads);
    derived.reset();
    st.edges = c.edge_count;
    st.boundary_edges = c.boundary_edges;
    st.nonmanifold_edges = c.nonmanifold_edges;
    for (std::uint32_t e = 0; e < c.edge_count; ++e)
        st.crease_edges += (c.edge_flags[e] & detail::kEdgeCrease) != 0;
    if (level == 1) report_input(c, diagnostics);
    // Marks.
    std::vector<std::uint8_t> marked(c.edge_count, 1);
    if (options.uniform) {
        st.threshold = 2.0;
        st.edges_marked = c.edge_count;
    } else {
        const std::size_t ti = std::min<std::size_t>(level - 1, options.thresholds.size() - 1);
        st.threshold = options.thresholds[ti];
        mark_rough_edges(in, c, fn, st.threshold, features, marked);
        for (std::uint8_t m : marked) st.edges_marked += m;
        if (options.dilate && st.threshold <= 1.0) {
            std::vector<std::uint8_t> grown = marked;
            const std::uint32_t nh = static_cast<std::uint32_t>(in.indices.size());
            for (std::uint32_t h = 0; h < nh; ++h) {
                if (!marked[c.edge_of[h]]) continue;
                grown[c.edge_of[next_corner(h)]] = 1;
                grown[c.edge_of[prev_corner(h)]] = 1;
            }
            for (std::uint32_t e = 0; e < c.edge_count; ++e)
                st.edges_dilated += grown[e] && !marked[e];
            marked.swap(grown);
        }
    }

    // Predicted size, checked before allocating the level.
    const std::size_t nf = in.face_count();
    std::uint64_t out_faces = 0, new_vertices = 0;
    if (options.uniform) {
        out_faces = 4 * std::uint64_t(nf);
        new_vertices = c.edge_count;
    } else {
        for (std::size_t f = 0; f < nf; ++f) {
            const int k = marked[c.edge_of[3 * f]] + marked[c.edge_of[3 * f + 1]] +
                          marked[c.edge_of[3 * f + 2]];
            out_faces += std::uint64_t(k) + 1;
        }
        for (std::uint8_t m : marked) new_vertices += m;
    }
    // Every edge split: the new vertex of edge e is nv + e and every face splits 1→4,
    // so neither needs a table (only the channels read the face patterns then).
    const bool all_marked = new_vertices == c.edge_count;
    if (out_faces > options.max_output_faces)
        return make_error(ErrorCode::LimitExceeded, "level " + std::to_string(level) +
                                                        " would make " + std::to_string(out_faces) +
                                                        " faces, over the limit of " +
                                                        std::to_string(options.max_output_faces) +
                                                        " (raise it with --max-output-faces)");
    if (in.vertex_count() + new_vertices >= kInvalidIndex || 3 * out_faces >= kInvalidIndex)
        return make_error(ErrorCode::LimitExceeded,
                          "level " + std::to_string(level) + " would pass 32-bit indices");

    // Edge points.
    Mesh out;
    const std::uint32_t nv = static_cast<std::uint32_t>(in.vertex_count());
    EdgeVertices edge_vertex;
    edge_vertex.nv = nv;
    edge_vertex.every_edge = all_marked;
    if (!all_marked) edge_vertex.table.assign(c.edge_count, kInvalidIndex);
    std::optional<detail::StencilEvaluator> evaluator(std::in_place, in, c, options, fn, features);
    const detail::StencilEvaluator& eval = *evaluator;
    // The point of the edge whose first half-edge is h, with its statistics (in
    // `n`: each thread counts its own, summed after); false if it is not finite.
    auto edge_point = [&](std::uint32_t h, Vec3f& v, EdgeCounts& n) {
        detail::StencilRule rule;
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
        if (rule == detail::StencilRule::Fallback) ++n.fallback;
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
    if (all_marked) {
        // Edge e's point is vertex nv + e. Walking the faces rather than the edges
        // reads each edge's own face sequentially (its first half-edge h is the one
        // going up, a < b, when it has a twin); only the twin's face and the stencil
        // positions are random accesses.
        out.positions.reserve(std::size_t(nv) + c.edge_count);
        detail::advise_huge_pages(out.positions);
        out.positions.resize(std::size_t(nv) + c.edge_count);
        std::copy(in.positions.begin(), in.positions.end(), out.positions.begin());
        Vec3f* np = out.positions.data() + nv;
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
                if (f + 2 * kAheadFaces < nf)
                    for (std::uint32_t g = 3 * (f + 2 * kAheadFaces), k = 0; k < 3; ++k)
                        if (twin[g + k] != kInvalidIndex) __builtin_prefetch(across + twin[g + k]);
                if (f + kAheadFaces < nf)
                    for (std::uint32_t g = 3 * (f + kAheadFaces), k = 0; k < 3; ++k) {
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
        out.positions.reserve(nv + new_vertices);
        detail::advise_huge_pages(out.positions);
        out.positions.assign(in.positions.begin(), in.positions.end());
        for (std::uint32_t e = 0; e < c.edge_count; ++e) {
            if (!marked[e]) continue;
            Vec3f v;
            if (!edge_point(c.edge_half[e], v, counts)) return overflow(e);
            edge_vertex.table[e] = static_cast<std::uint32_t>(out.positions.size());
            out.positions.push_back(v);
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

    // When every edge splits and another level follows, that level derives its
    // connectivity from a copy of what it needs of this one's, if its tables are
    // large enough to be whole huge-page blocks, which go back to the kernel when
    // freed. Smaller ones come from the heap, where freed blocks may stay resident
    // (glibc's moving mmap threshold): derived 2-level bunny peaked at 40 MiB, not 33.
    std::optional<detail::PackedParent> next;
    const bool derive_next =
        all_marked && level < options.levels && !options.keep_creases && !features &&
        std::size_t(12) * nf * sizeof(std::uint32_t) >= detail::kHugePageAdviceBytes;
    // Face patterns (split edges, and the shorter diagonal of a 1→3 split), which
    // the per-face and per-corner channels follow too.
    std::vector<std::uint8_t> pattern;
    if (all_marked) {
        st.faces_1to4 = nf;
        if (!in.attributes.empty()) pattern.assign(nf, 7);
    } else {
        pattern.resize(nf);
        for (std::size_t f = 0; f < nf; ++f) {
            const std::uint32_t* corner = in.indices.data() + 3 * f;
            const std::uint32_t* edges = c.edge_of.data() + 3 * f;
            std::uint8_t p = 0;
            for (int k = 0; k < 3; ++k) p |= std::uint8_t(marked[edges[k]] << k);
            const int count = (p & 1) + ((p >> 1) & 1) + ((p >> 2) & 1);
            if (count == 2) {
                const int i = p == 6 ? 0 : p == 5 ? 1 : 2;
                const int a = (i + 1) % 3, b = (i + 2) % 3;
                const Vec3f& pa = in.positions[corner[a]];
                const Vec3f& pc = in.positions[corner[i]];
                const Vec3f& m0 = out.positions[edge_vertex[edges[a]]];
                const Vec3f& m1 = out.positions[edge_vertex[edges[b]]];
                const D3 d1 = sub(pa, m1), d2 = sub(m0, pc);
                if (dot(d2, d2) < dot(d1, d1)) p |= 8;  // shorter diagonal; ties keep a–m1
            }
            pattern[f] = p;
            switch (count) {
                case 0:
                    ++st.faces_kept;
                    break;
                case 1:
                    ++st.faces_1to2;
                    break;
                case 2:
                    ++st.faces_1to3;
                    break;
                default:
                    ++st.faces_1to4;
                    break;
            }
        }
    }
    Child ch[4];

    // Attributes, each on its own connectivity (in a scope: the stencils and the
    // vertex-face lists go before the faces are written).
    {
        std::optional<VertexFaces> vertex_faces;
        const EdgeStencils stencils =
            butterfly_stencils(in, c, marked, *evaluator, options, vertex_faces);
        std::vector<std::pair<std::uint32_t, std::uint32_t>> seen;
        std::vector<std::uint32_t> value_of;
        for (const AttributeChannel& a : in.attributes) {
            const bool butterfly = butterfly_channel(a, options);
            AttributeChannel o;
            o.name = a.name;
            o.kind = a.kind;
            o.binding = a.binding;
            o.components = a.components;
            const std::uint8_t n = a.components;
            if (a.binding == Binding::PerVertex && a.kind == AttributeKind::Normal &&
                options.recompute_normals) {
                // Recomputed from the refined faces once the levels are done (refine()):
                // left empty here rather than interpolated and then overwritten.
            } else if (a.binding == Binding::PerVertex) {
                // Fresh memory of the output's size: huge pages, as the positions.
                o.values.reserve((std::size_t(nv) + new_vertices) * n);
                detail::advise_huge_pages(o.values);
                o.values.resize((std::size_t(nv) + new_vertices) * n);
                std::copy(a.values.begin(), a.values.end(), o.values.begin());
                if (butterfly) {
                    butterfly_per_vertex(a, c, marked, edge_vertex, stencils, o);
                } else {
                    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                        if (!marked[e]) continue;
                        const std::uint32_t h = c.edge_half[e];
                        average_into(a, in.indices[h], in.indices[next_corner(h)],
                                     o.values.data() + std::size_t(edge_vertex[e]) * n);
                    }
                }
            } else if (a.binding == Binding::PerFace) {
                o.values = a.values;
                o.indices.reserve(out_faces);
                detail::advise_huge_pages(o.indices);
                for (std::size_t f = 0; f < nf; ++f) {
                    const int cnt = children_of(pattern[f], ch);
                    for (int k = 0; k < cnt; ++k) o.indices.push_back(a.indices[f]);
                }
            } else {
                // Per corner: one new value per side of a split edge, shared when both
                // sides carry the same pair of values (no seam there), none when both
                // endpoints of the side share a value (constant along the edge).
                const std::uint32_t nh = static_cast<std::uint32_t>(in.indices.size());
                // At most one new value per split side: reserved (untouched pages of the
                // bound are not resident), so that the values are not copied as they grow.
                o.values.reserve(a.values.size() + std::size_t(n) * nh);
                o.values = a.values;
                detail::Table<std::uint32_t> side_value(nh, kInvalidIndex);  // huge pages
                for (std::uint32_t h = 0; h < nh; ++h) {
                    if (!marked[c.edge_of[h]]) continue;
                    const std::uint32_t i0 = a.indices[h], i1 = a.indices[next_corner(h)];
                    if (i0 == i1) {
                        side_value[h] = i0;
                        continue;
                    }
                    const std::uint32_t t = c.twin[h];
                    if (t != kInvalidIndex && t < h && a.indices[t] == i1 &&
                        a.indices[next_corner(t)] == i0) {
                        side_value[h] = side_value[t];
                        continue;
                    }
                    const std::size_t at = o.values.size();
                    o.values.resize(at + n);
                    const std::uint32_t e = c.edge_of[h];
                    if (butterfly &&
                        chart_values(in, a, *vertex_faces, in.indices[h],
                                     in.indices[next_corner(h)], stencils.of(e), seen, value_of))
                        butterfly_value(a, stencils.of(e), value_of.data(), o.values.data() + at);
                    else
                        average_into(a, i0, i1, o.values.data() + at);
                    side_value[h] = static_cast<std::uint32_t>(at / n);
                }
                o.indices.reserve(3 * out_faces);
                detail::advise_huge_pages(o.indices);
                for (std::size_t f = 0; f < nf; ++f) {
                    const int cnt = children_of(pattern[f], ch);
                    for (int k = 0; k < cnt; ++k)
                        for (int j = 0; j < 3; ++j) {
                            const std::uint8_t code = ch[k].c[j];
                            o.indices.push_back(code < 3 ? a.indices[3 * f + code]
                                                         : side_value[3 * f + code - 3]);
                        }
                }
            }
            out.attributes.push_back(std::move(o));
        }
        blend_skin_weights(in, c, marked, edge_vertex, out);
    }

    if (derive_next) next = detail::PackedParent::pack(in.indices, c);
    // The faces need edge_of only (and edge_vertex, the patterns): give the rest back
    // before the largest allocation of the level (1.1M -> 4.4M faces: 48 of 62 MB,
    // before 53 MB of indices), and with it what only the attributes needed.
    for (auto* v : {&c.twin, &c.across, &c.edge_half, &c.vertex_out, &c.valence, &c.boundary_next})
        detail::Table<std::uint32_t>().swap(*v);
    detail::Table<std::uint8_t>().swap(c.edge_flags);
    detail::Table<std::uint8_t>().swap(c.boundary_degree);
    detail::Table<detail::VertexKind>().swap(c.vertex_kind);
    std::vector<std::uint8_t>().swap(marked);
    if (all_marked) std::vector<std::uint8_t>().swap(pattern);
    // Nor the stencils, nor (when it is this function's to give) the input's
    // positions and channels: out begins with a copy of them.
    evaluator.reset();
    if (owned) {
        std::vector<Vec3f>().swap(owned->positions);
        std::vector<AttributeChannel>().swap(owned->attributes);
    }

    // Faces.
    out.indices.reserve(3 * out_faces);
    detail::advise_huge_pages(out.indices);
    const unsigned face_chunks = all_marked ? chunk_count(nf, threads, kFacesPerThread) : 1;
    if (face_chunks > 1) {
        // The same children as below, face f's at 12 f: contiguous face ranges on
        // their own threads (the buffer is zero-filled first, then overwritten).
        out.indices.resize(12 * nf);
        std::uint32_t* dst = out.indices.data();
        const std::uint32_t* idx = in.indices.data();
        const std::uint32_t* edge_of = c.edge_of.data();
        run_chunks(face_chunks, nf, [&](unsigned, std::size_t f0, std::size_t f1) {
            for (std::size_t f = f0; f < f1; ++f) {
                const std::uint32_t* corner = idx + 3 * f;
                const std::uint32_t* edges = edge_of + 3 * f;
                const std::uint32_t m0 = nv + edges[0], m1 = nv + edges[1], m2 = nv + edges[2];
                const std::uint32_t children[12] = {corner[0], m0, m2,        m0, corner[1], m1,
                                                    m2,        m1, corner[2], m0, m1,        m2};
                std::copy(children, children + 12, dst + 12 * f);
            }
        });
    } else if (all_marked) {
        // All 1→4, as children_of(7): (0 3 5) (3 1 4) (5 4 2) (3 4 5).
        // Appended in blocks (the buffer is reserved), not resized and overwritten:
        // no pass of zeros over the level's largest array.
        constexpr std::size_t kBlock = 256;
        std::uint32_t block[12 * kBlock];
        for (std::size_t f0 = 0; f0 < nf; f0 += kBlock) {
            const std::size_t n = std::min(kBlock, nf - f0);
            std::uint32_t* o = block;
            for (std::size_t f = f0; f < f0 + n; ++f, o += 12) {
                const std::uint32_t* corner = in.indices.data() + 3 * f;
                const std::uint32_t* edges = c.edge_of.data() + 3 * f;
                const std::uint32_t m0 = nv + edges[0], m1 = nv + edges[1], m2 = nv + edges[2];
                const std::uint32_t children[12] = {corner[0], m0, m2,        m0, corner[1], m1,
                                                    m2,        m1, corner[2], m0, m1,        m2};
                std::copy(children, children + 12, o);
            }
            out.indices.insert(out.indices.end(), block, block + 12 * n);
        }
    } else {
        for (std::size_t f = 0; f < nf; ++f) {
            const std::uint32_t* corner = in.indices.data() + 3 * f;
            const std::uint32_t* edges = c.edge_of.data() + 3 * f;
            const int n = children_of(pattern[f], ch);
            for (int k = 0; k < n; ++k)
                for (int j = 0; j < 3; ++j) {
                    const std::uint8_t code = ch[k].c[j];
                    out.indices.push_back(code < 3 ? corner[code] : edge_vertex[edges[code - 3]]);
                }
        }
    }

    st.vertices_out = out.vertex_count();
    st.faces_out = out.face_count();
    st.seconds = std::chrono::duration<double>(clock::now() - t0).count();
    return LevelResult{std::move(out), st, std::move(next)};
}

// A per-corner normal channel whose values are recomputed per smoothing group: value
// k = the normalised sum of the area normals of the faces whose corners use k.
AttributeChannel grouped_normals(const Mesh& m, const AttributeChannel& a) {
    AttributeChannel o;
    o.name = a.name;
    o.kind = a.kind;
    o.binding = a.binding;
    o.components = 3;
    o.indices = a.indices;
    const std::size_t values = a.components ? a.values.size() / a.components : 0;
    std::vector<D3> sum(values);
    const std::size_t nf = m.face_count();
    for (std::size_t f = 0; f < nf; ++f) {
        const std::uint32_t* v = m.indices.data() + 3 * f;
        const D3 u = sub(m.positions[v[1]], m.positions[v[0]]);
        const D3 w = sub(m.positions[v[2]], m.positions[v[0]]);
        const D3 c{u.y * w.z - u.z * w.y, u.z * w.x - u.x * w.z, u.x * w.y - u.y * w.x};
        for (int k = 0; k < 3; ++k) {
            D3& s = sum[a.indices[3 * f + k]];
            s.x += c.x;
            s.y += c.y;
            s.z += c.z;
        }
    }
    o.values.resize(3 * values);
    for (std::size_t k = 0; k < values; ++k) {
        const double l = std::sqrt(dot(sum[k], sum[k]));
        // A value no face uses keeps the input's (interpolated) direction.
        for (int j = 0; j < 3; ++j) {
            const double x = j == 0 ? sum[k].x : j == 1 ? sum[k].y : sum[k].z;
            o.values[3 * k + j] = l > 0 && std::isfinite(l)
                                      ? float(x / l)
                                      : (j < a.components ? a.values[k * a.components + j] : 0.0f);
        }
    }
    return o;
}

}  // namespace

FlatnessSummary summarize_flatness(const Mesh& mesh, double threshold,
                                   const RefineOptions& options) {
    FlatnessSummary s;
    s.threshold = threshold;
    const std::vector<D3> fn = unit_face_normals(mesh);
    const detail::CreaseTest crease = crease_test(mesh, options, fn);
    const Connectivity c = build_with_creases(mesh, crease);
    std::vector<std::uint8_t> marked(c.edge_count, 1);
    const bool features = options.rules == RefineRules::Features && !options.uniform;
    mark_rough_edges(mesh, c, fn, threshold, features, marked);
    s.edges = c.edge_count;
    for (std::uint32_t e = 0; e < c.edge_count; ++e) s.rough_edges += marked[e];
    // The histogram covers every manifold edge, creases included: on a connectivity
    // without crease cuts.
    const Connectivity plain = crease ? detail::build_connectivity(mesh) : Connectivity();
    const Connectivity& hc = crease ? plain : c;
    for (std::uint32_t e = 0; e < hc.edge_count; ++e) {
        if (hc.edge_flags[e]) continue;
        const std::uint32_t h = hc.edge_half[e];
        const double tau = dot(fn[h / 3], fn[hc.twin[h] / 3]);
        ++s.interior_edges;
        s.histogram[std::min<std::size_t>(9, std::size_t(std::max(0.0, (tau + 1) * 5)))]++;
    }
    return s;
}

namespace {

// refine() after its checks, with position_error resolved.
Result<Refined> refine_levels(const Mesh& mesh, const RefineOptions& options) {
    Refined r;
    const Mesh* current = &mesh;  // level 1 reads the caller's mesh without a copy
    std::optional<detail::PackedParent> parent;
    for (int level = 1; level <= options.levels && current->face_count() > 0; ++level) {
        MESHPOST_ASSIGN_OR_RETURN(
            LevelResult lr,
            refine_level(*current, current == &r.mesh ? &r.mesh : nullptr,
                         std::exchange(parent, std::nullopt), options, level, r.stats.diagnostics));
        r.mesh = std::move(lr.mesh);
        parent = std::move(lr.parent);
        current = &r.mesh;
        r.stats.levels.push_back(lr.stats);
        if (options.on_level) options.on_level(level);
    }
    if (current == &mesh) r.mesh = mesh;
    if (options.recompute_normals && options.levels > 0) {
        const bool features = options.rules == RefineRules::Features && !options.uniform;
        // Feature rules: a per-corner normal channel keeps the input's smoothing groups
        // (the corners that share a normal value, carried through the levels on the
        // channel's own connectivity): each value becomes the area-weighted normal of
        // the refined faces at its corners, so split normals stay split.
        std::vector<std::pair<std::size_t, AttributeChannel>> grouped;
        if (features)
            for (std::size_t i = 0; i < r.mesh.attributes.size(); ++i) {
                const AttributeChannel& a = r.mesh.attributes[i];
                if (a.kind == AttributeKind::Normal && a.binding == Binding::PerCorner)
                    grouped.emplace_back(i, grouped_normals(r.mesh, a));
            }
        recompute_normals(r.mesh, options.crease_angle);
        for (auto& [i, a] : grouped) r.mesh.attributes[i] = std::move(a);
    }
    // Tangents follow the refined geometry and the recomputed normals; a mesh that
    // is neither refined nor renormalled keeps its own.
    const bool changed = r.mesh.vertex_count() > mesh.vertex_count() ||
                         (options.recompute_normals && options.levels > 0);
    if (options.regenerate_tangents && changed && r.mesh.find(AttributeKind::Tangent) &&
        !detail::regenerate_tangents(r.mesh))
        r.stats.diagnostics.push_back(
            {Diagnostic::Kind::Note,
             "tangents are interpolated, not regenerated: the mesh has no texture coordinates",
             {}});
    return r;
}

}  // namespace

Result<Refined> refine(const Mesh& mesh, const RefineOptions& options) {
    if (options.levels < 0 || options.levels > 8)
        return make_error(ErrorCode::Usage,
                          "levels must be between 0 and 8, not " + std::to_string(options.levels));
    if (!options.uniform && options.thresholds.empty())
        return make_error(ErrorCode::Usage, "adaptive refinement needs at least one threshold");
    if (options.tension.enabled && !(options.tension.alpha > 0))
        return make_error(ErrorCode::Usage, "tension alpha must be positive");
    if (!(options.feature_angle >= 0) || !(options.offset_slack >= 0) ||
        !std::isfinite(options.offset_slack))
        return make_error(ErrorCode::Usage,
                          "the feature angle and the offset slack must be finite and >= 0");
    if (!std::isfinite(options.position_error) || !std::isfinite(options.error_slack))
        return make_error(ErrorCode::Usage, "the position error and its slack must be finite");
    MESHPOST_TRY(validate(mesh));
    // The decoded mesh's own error, when the caller does not give it: its
    // quantization step (levels 2+ refine a mesh that no longer carries it).
    RefineOptions resolved;
    const RefineOptions* opts = &options;
    if (options.position_error == 0 && mesh.quantization.is_set() &&
        std::isfinite(mesh.quantization.step)) {
        resolved = options;
        resolved.position_error = mesh.quantization.step;
        opts = &resolved;
    }
    return refine_levels(mesh, *opts);
}

}  // namespace meshpost
