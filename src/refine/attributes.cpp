// SPDX-License-Identifier: Apache-2.0
// Attributes of one level (SPEC §5), each channel on its own connectivity: per-vertex
// values at the new vertices (the average of the edge's endpoints, or with
// --attr-interp butterfly the position's stencil weights), per-face values to the
// children, per-corner values one new value per side of a split edge (shared where
// both sides agree, so seams stay seams), skin weights blended by joint. After the
// levels, grouped_normals keeps a per-corner normal channel's smoothing groups.
#include "refine/attributes.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <utility>

#include "core/huge_pages.h"
#include "refine/split.h"

namespace meshpost::detail {
namespace {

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
                for (const std::uint32_t vv : v)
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
    std::vector<StencilTerm> terms;
    std::span<const StencilTerm> of(std::uint32_t e) const {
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
                                       std::span<const StencilTerm> terms,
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
                                    std::span<const StencilTerm> terms,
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
                                                  const StencilEvaluator& eval,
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

}  // namespace

void refine_channels(const Mesh& in, const LevelWorkspace& ws, const SplitSize& size,
                     const RefineOptions& options, Mesh& out) {
    if (in.attributes.empty()) return;
    const Connectivity& c = ws.conn;
    const std::vector<std::uint8_t>& marked = ws.marked;
    const EdgeVertices& edge_vertex = ws.edge_vertex;
    const std::vector<std::uint8_t>& pattern = ws.pattern;
    const std::size_t nf = in.face_count();
    const std::uint32_t nv = static_cast<std::uint32_t>(in.vertex_count());
    const std::uint64_t out_faces = size.out_faces, new_vertices = size.new_vertices;
    Child ch[4];
    // The stencils and the vertex-face lists are this function's: they go before the
    // faces are written.
    std::optional<VertexFaces> vertex_faces;
    const EdgeStencils stencils =
        butterfly_stencils(in, c, marked, *ws.eval, options, vertex_faces);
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
            advise_huge_pages(o.values);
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
            advise_huge_pages(o.indices);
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
            Table<std::uint32_t> side_value(nh, kInvalidIndex);  // huge pages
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
                    chart_values(in, a, *vertex_faces, in.indices[h], in.indices[next_corner(h)],
                                 stencils.of(e), seen, value_of))
                    butterfly_value(a, stencils.of(e), value_of.data(), o.values.data() + at);
                else
                    average_into(a, i0, i1, o.values.data() + at);
                side_value[h] = static_cast<std::uint32_t>(at / n);
            }
            o.indices.reserve(3 * out_faces);
            advise_huge_pages(o.indices);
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
        const D3 c = cross(u, w);
        for (int k = 0; k < 3; ++k) sum[a.indices[3 * f + k]] += c;
    }
    o.values.resize(3 * values);
    for (std::size_t k = 0; k < values; ++k) {
        const double l = norm(sum[k]);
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

}  // namespace meshpost::detail
