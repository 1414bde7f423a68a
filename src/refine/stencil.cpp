// SPDX-License-Identifier: Apache-2.0
// Edge-point rules. SPEC.md §2 (rules 1-4 and fallbacks) and §4 (tension).
#include "refine/stencil.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace meshpost::detail {
namespace {

constexpr std::uint32_t kPrecomputed = 64;

}  // namespace

void valence_weights(std::uint32_t k, std::span<double> s) noexcept {
    if (k == 3) {
        s[0] = 5.0 / 12;
        s[1] = s[2] = -1.0 / 12;
    } else if (k == 4) {
        s[0] = 3.0 / 8;
        s[1] = s[3] = 0;
        s[2] = -1.0 / 8;
    } else {
        const double inv = 1.0 / k;
        for (std::uint32_t j = 0; j < k; ++j) {
            const double t = 2.0 * M_PI * j * inv;
            s[j] = (0.25 + std::cos(t) + 0.5 * std::cos(2 * t)) * inv;
        }
    }
}

namespace {

// error_slack * position_error, infinite when unknown; with a source error
// (refine() keeps it positive only for the decimated schedule, docs/algorithm.md §3c)
// at least source_slack * source_error.
double offset_cap(const RefineOptions& o) {
    const bool quantized = o.position_error > 0 && o.error_slack >= 0;
    const double q = quantized ? o.error_slack * o.position_error : 0;
    if (o.source_error > 0) return std::max(q, o.source_slack * o.source_error);
    return quantized ? q : std::numeric_limits<double>::infinity();
}

}  // namespace

StencilEvaluator::StencilEvaluator(const Mesh& mesh, const Connectivity& conn,
                                   const RefineOptions& options, std::span<const D3> face_normals,
                                   bool features)
    : mesh_(mesh),
      conn_(conn),
      options_(options),
      face_normals_(face_normals),
      features_(features),
      cos_corner_(std::cos(double(options.feature_angle))),
      offset_cap_(offset_cap(options)) {
    if (options.source_error > 0 && options.soft_feature_angle > 0 && options.position_error > 0 &&
        options.error_slack >= 0) {
        cos_soft_ = std::cos(double(options.soft_feature_angle));
        soft_cap_ = options.error_slack * options.position_error;
    }
    if (features) {
        // Cut edges (creases, boundaries, non-manifold edges): the face on the other
        // side of a crease or of a cut between two faces, found by the endpoints (the
        // cut connectivity has no twin there).
        const std::size_t nf = mesh.indices.size() / 3;
        std::unordered_map<std::uint64_t, std::uint32_t> first_side;
        std::unordered_map<std::uint32_t, std::uint32_t> cut_other;
        for (std::uint32_t h = 0; h < 3 * nf; ++h) {
            if (conn.twin[h] != kInvalidIndex) continue;
            const std::uint32_t a = mesh.indices[h], b = mesh.indices[next_corner(h)];
            if (a == b) continue;
            const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            auto [it, fresh] = first_side.emplace(key, h);
            if (!fresh) {
                cut_other.emplace(h, it->second);
                cut_other.emplace(it->second, h);
            }
        }
        // Faces with a coplanar neighbour, across any edge: the faces of flat regions.
        flat_face_.assign(nf, 0);
        for (std::uint32_t h = 0; h < 3 * nf; ++h) {
            std::uint32_t t = conn.twin[h];
            if (t == kInvalidIndex) {
                const auto it = cut_other.find(h);
                if (it == cut_other.end()) continue;
                t = it->second;
            }
            if (dot(face_normals[h / 3], face_normals[t / 3]) >= kCoplanar) flat_face_[h / 3] = 1;
        }
        flat_vertex_.assign(conn.vertex_count, 0);
        for (std::uint32_t h = 0; h < 3 * nf; ++h)
            if (flat_face_[h / 3]) flat_vertex_[mesh.indices[h]] = 1;
    }
    const std::uint32_t nv = conn.vertex_count;
    class_.resize(nv);
    for (std::uint32_t v = 0; v < nv; ++v) class_[v] = classify(v);
    if (options.uniform) {
        // Uniform levels use rule 2 at every irregular vertex about valence times:
        // walk each ring once (8 side by side, the walks are chains of cache misses)
        // and keep its vertices in rotation order from vertex_out.
        std::vector<std::uint32_t> irregular;
        ring_begin_.assign(nv, kInvalidIndex);
        std::size_t total = 0;
        for (std::uint32_t v = 0; v < nv; ++v)
            if (class_[v] == kCapable) {
                irregular.push_back(v);
                ring_begin_[v] = static_cast<std::uint32_t>(total);
                total += conn.valence[v];
            }
        if (total >= kInvalidIndex) {
            ring_begin_.clear();  // too large to index: walk instead
            return;
        }
        ring_.resize(total);
        const std::uint32_t* idx = mesh.indices.data();
        constexpr std::size_t kLanes = 8;
        for (std::size_t i0 = 0; i0 < irregular.size(); i0 += kLanes) {
            const std::size_t lanes = std::min(kLanes, irregular.size() - i0);
            std::uint32_t g[kLanes], k[kLanes], at[kLanes], steps = 0;
            for (std::size_t i = 0; i < lanes; ++i) {
                const std::uint32_t v = irregular[i0 + i];
                g[i] = conn.vertex_out[v];
                k[i] = conn.valence[v];
                at[i] = ring_begin_[v];
                steps = std::max(steps, k[i]);
            }
            for (std::uint32_t j = 0; j < steps; ++j)
                for (std::size_t i = 0; i < lanes; ++i) {
                    if (j >= k[i]) continue;
                    ring_[at[i] + j] = idx[next_corner(g[i])];
                    g[i] = conn.rotate(g[i]);  // valid: the vertex is interior
                }
        }
    }
    weights_.resize(kPrecomputed);
    for (std::uint32_t k = 3; k < kPrecomputed; ++k) {
        weights_[k].resize(k);
        valence_weights(k, weights_[k]);
    }
}

std::uint8_t StencilEvaluator::classify(std::uint32_t v) const noexcept {
    if (conn_.vertex_kind[v] != VertexKind::Interior) return kNotCapable;
    const std::uint32_t k = conn_.valence[v];
    if (k > options_.max_stencil_valence) return kOverValence;
    if (k < 3) return kNotCapable;
    return k == 6 ? kRegular : kCapable;
}

// Rule 2's weights s_0..s_{k-1}: precomputed below kPrecomputed, else computed into
// this thread's buffer (valid until its next call).
inline const double* StencilEvaluator::ring_weights(std::uint32_t k) const {
    if (k < kPrecomputed) return weights_[k].data();
    thread_local std::vector<double> big;
    big.resize(k);
    valence_weights(k, big);
    return big.data();
}

D3 StencilEvaluator::valence_rule(std::uint32_t h, const double* n_e, double l1, double l2) const {
    const std::uint32_t a = mesh_.indices[h];
    const std::uint32_t k = conn_.valence[a];
    const double* s = ring_weights(k);
    const D3 pa = p(a);
    double sum_w = 0.75;
    D3 acc = 0.75 * pa;
    std::uint32_t g = h;
    const D3 ne = n_e ? D3{n_e[0], n_e[1], n_e[2]} : D3{};
    const double inv_l = (l1 + l2) > 0 ? 2.0 / (l1 + l2) : 0.0;
    // With a stored ring, the same vertices in the same order, starting at dest(h)
    // (an interior vertex has distinct neighbours).
    const std::uint32_t* ring = nullptr;
    std::uint32_t r = 0;
    if (!ring_begin_.empty() && ring_begin_[a] != kInvalidIndex) {
        ring = ring_.data() + ring_begin_[a];
        const std::uint32_t first = mesh_.indices[next_corner(h)];
        while (r + 1 < k && ring[r] != first) ++r;
    }
    for (std::uint32_t j = 0; j < k; ++j) {
        std::uint32_t e;
        if (ring) {
            e = ring[r];
            r = r + 1 == k ? 0 : r + 1;
        } else {
            e = mesh_.indices[next_corner(g)];
        }
        const D3 pe = p(e);
        double w = s[j];
        if (n_e && j != 0) {
            const double b = std::fabs(dot(ne, pe - pa)) * inv_l;
            if (b > options_.tension.a)
                w *= options_.tension.c * std::pow(options_.tension.alpha, -b);
        }
        acc = acc + w * pe;
        sum_w += w;
        if (ring) continue;
        g = conn_.rotate(g);
        if (g == kInvalidIndex) break;  // cannot happen for interior vertices
    }
    return (1.0 / sum_w) * acc;
}

bool StencilEvaluator::tension_needed(std::uint32_t h, const D3& n_e, double l1, double l2) const {
    const std::uint32_t a = mesh_.indices[h];
    const std::uint32_t k = conn_.valence[a];
    const D3 pa = p(a);
    const double inv_l = (l1 + l2) > 0 ? 2.0 / (l1 + l2) : 0.0;
    std::uint32_t g = conn_.rotate(h);
    for (std::uint32_t j = 1; j < k && g != kInvalidIndex; ++j, g = conn_.rotate(g)) {
        const D3 pe = p(mesh_.indices[next_corner(g)]);
        if (std::fabs(dot(n_e, pe - pa)) * inv_l > options_.tension.a) return true;
    }
    return false;
}

D3 StencilEvaluator::eight_point(std::uint32_t h) const {
    // h: a -> b in face (a, b, x); t: b -> a in face (b, a, y). Missing vertices
    // across boundary edges are reflected (OpenMesh's rule), which keeps the
    // stencil exact on linear data.
    // across[g] is indices[prev(twin[g])]: the wings without touching twin's face.
    const std::uint32_t t = conn_.twin[h];
    const std::uint32_t* idx = mesh_.indices.data();
    const D3 a = p(idx[h]), b = p(idx[next_corner(h)]);
    const D3 x = p(idx[prev_corner(h)]), y = p(conn_.across[h]);
    auto across = [&](std::uint32_t g, D3 e0, D3 e1, D3 opposite) {
        const std::uint32_t w = conn_.across[g];
        if (w != kInvalidIndex) return p(w);
        return e0 + e1 - opposite;
    };
    const D3 c0 = across(next_corner(h), b, x, a);
    const D3 c1 = across(prev_corner(h), x, a, b);
    const D3 c2 = across(next_corner(t), a, y, b);
    const D3 c3 = across(prev_corner(t), y, b, a);
    const double w = options_.w;
    D3 r = (0.5 - w) * (a + b) + (0.125 + 2 * w) * (x + y) + (-0.0625 - w) * (c0 + c1 + c2 + c3);
    if (w != 0) {
        // d0, d1: ring vertices opposite the edge (3 steps around each endpoint).
        auto opposite_ring = [&](std::uint32_t g) {
            for (int s = 0; s < 3; ++s) g = conn_.rotate(g);
            return p(idx[next_corner(g)]);
        };
        r = r + w * (opposite_ring(h) + opposite_ring(t));
    }
    return r;
}

std::uint32_t StencilEvaluator::curve_next(std::uint32_t v, std::uint32_t other,
                                           double& cos_turn) const {
    cos_turn = 1;
    if (conn_.boundary_degree[v] != 2) return kInvalidIndex;
    const std::uint32_t n0 = conn_.boundary_next[2 * std::size_t(v)];
    const std::uint32_t n1 = conn_.boundary_next[2 * std::size_t(v) + 1];
    const std::uint32_t n = n0 == other ? n1 : n0;
    if (n == other || n == kInvalidIndex) return kInvalidIndex;
    if (features_) {
        // The curve comes from n to v and goes on to other.
        const D3 d0 = p(v) - p(n), d1 = p(other) - p(v);
        const double l = norm(d0) * norm(d1);
        const double c = l > 0 ? dot(d0, d1) / l : -1;
        if (!(c >= cos_corner_)) return kInvalidIndex;  // a corner (or a degenerate edge)
        cos_turn = c;
    }
    return n;
}

D3 StencilEvaluator::boundary_point(std::uint32_t a, std::uint32_t b) const {
    // 4-point rule; a neighbour along the boundary curve exists when the vertex has
    // exactly two boundary/cut edges (and, with the feature rules, is no corner),
    // else it is reflected (2a - b).
    auto along = [&](std::uint32_t v, std::uint32_t other) {
        double cos_turn;
        const std::uint32_t n = curve_next(v, other, cos_turn);
        return n != kInvalidIndex ? p(n) : 2.0 * p(v) - p(other);
    };
    const D3 pm = along(a, b), p2 = along(b, a);
    return (9.0 / 16) * (p(a) + p(b)) - (1.0 / 16) * (pm + p2);
}

D3 StencilEvaluator::sector_normal(std::uint32_t h) const {
    // The faces around origin(h) reachable from h's face without crossing a cut
    // (boundary, crease, non-manifold) edge: one way round, then the other.
    D3 s = face_normals_[h / 3];
    const std::uint32_t limit = 1u << 16;
    std::uint32_t g = conn_.rotate(h), steps = 0;
    while (g != kInvalidIndex && g != h && ++steps < limit) {
        s = s + face_normals_[g / 3];
        g = conn_.rotate(g);
    }
    if (g == kInvalidIndex) {
        g = h;
        for (std::uint32_t t = conn_.twin[g]; t != kInvalidIndex && ++steps < limit;
             t = conn_.twin[g]) {
            g = next_corner(t);
            s = s + face_normals_[g / 3];
        }
    }
    const double l = norm(s);
    return l > 0 ? (1.0 / l) * s : s;
}

D3 StencilEvaluator::bounded(std::uint32_t h, const D3& q, double* scale) const {
    if (scale) *scale = 1;
    const std::uint32_t* idx = mesh_.indices.data();
    const std::uint32_t a = idx[h], b = idx[next_corner(h)];
    if (a == b) return q;
    const D3 pa = p(a), pb = p(b);
    const D3 m = 0.5 * (pa + pb);
    const D3 d = q - m;
    const double dl = norm(d);
    if (!(dl > 0)) return q;
    // Flat faces stay flat (docs/algorithm.md §3b): on every edge with an end on a flat
    // region the new point is the midpoint. An offset in the plane would move it past
    // the region's outline (car.drc: 0.0118 units, 2.8e-4 of the diagonal) and slide
    // textures; one off it, on or next to a rim, leans over the flat face
    // (2CylinderEngine: 0.12 units, 1.2e-4 of the diagonal, at an 11 degree rim); along a
    // crease or boundary the 4-point rule rounds the face's outline (car.drc: 2.75e-3
    // units past a boundary edge).
    if (flat_vertex_[a] || flat_vertex_[b]) {
        if (scale) *scale = 0;
        return m;
    }
    return bounded_offset(h, m, d, dl, pa, pb, scale);
}

D3 StencilEvaluator::bounded_offset(std::uint32_t h, const D3& m, const D3& d, double dl,
                                    const D3& pa, const D3& pb, double* scale) const {
    if (!(dl > 0)) return m;
    const std::uint32_t* idx = mesh_.indices.data();
    const std::uint32_t a = idx[h], b = idx[next_corner(h)];
    // cos phi: the angle between the end tangents' normals (interior edges), or the
    // curve's larger turn at the two ends (boundary and crease edges).
    double c;
    if (conn_.twin[h] == kInvalidIndex) {
        double ca, cb;
        curve_next(a, b, ca);
        curve_next(b, a, cb);
        c = std::min(ca, cb);
    } else {
        c = dot(sector_normal(h), sector_normal(conn_.twin[h]));
    }
    c = std::clamp(c, -1.0, 1.0);
    // The decimated schedule (docs/algorithm.md §3c): an edge the ordinary rules would
    // cut as a crease keeps the ordinary offset bound.
    double cap = offset_cap_;
    if (conn_.twin[h] != kInvalidIndex && cos_soft_ > -1 &&
        dot(face_normals_[h / 3], face_normals_[conn_.twin[h] / 3]) < cos_soft_)
        cap = std::min(cap, soft_cap_);
    // tan(phi / 4) = sin(phi/2) / (1 + cos(phi/2)), from the half-angle formulas.
    const double ch = std::sqrt(0.5 * (1 + c)), sh = std::sqrt(0.5 * (1 - c));
    const double bound =
        std::min(cap, options_.offset_slack * 0.5 * norm(pb - pa) * (sh / (1 + ch)));
    if (dl <= bound) return m + d;
    const double s = bound / dl;
    if (scale) *scale *= s;
    return m + s * d;
}

// The choice of rule for a manifold edge is made here only, in two parts that
// select_rule() (plan(), attribute stencils) and rule_point() (positions, the hot
// path) both call: tension_rule() where tension is on, then plain_rule().

// SPEC §4: whether the tension factor acts on the edge of h (twin t, from a to b;
// ca, cb: the endpoints can use rule 2), and then its rule and parameters in `r`.
[[gnu::always_inline]] inline bool StencilEvaluator::tension_rule(std::uint32_t h, std::uint32_t t,
                                                                  std::uint32_t a, std::uint32_t b,
                                                                  bool ca, bool cb,
                                                                  RuleChoice& r) const {
    // Faces ACB (n1) and ADC (n2) with A = a, C = b; B, D the opposite vertices.
    const std::uint32_t* idx = mesh_.indices.data();
    const D3 n1 = face_normals_[h / 3], n2 = face_normals_[t / 3];
    D3 ne = n1 + n2;
    const double len = norm(ne);
    if (!(len > 1e-300)) return false;
    ne = (1.0 / len) * ne;
    const D3 pb = p(idx[prev_corner(h)]), pd = p(idx[prev_corner(t)]);
    const double la1 = norm(pb - p(a)), la2 = norm(pd - p(a));
    const double lb1 = norm(pb - p(b)), lb2 = norm(pd - p(b));
    const bool ta = ca && tension_needed(h, ne, la1, la2);
    const bool tb = cb && tension_needed(t, ne, lb1, lb2);
    if (!ta && !tb) return false;
    r.tension = true;
    r.ne[0] = ne.x;
    r.ne[1] = ne.y;
    r.ne[2] = ne.z;
    r.la1 = la1;
    r.la2 = la2;
    r.lb1 = lb1;
    r.lb2 = lb2;
    if (ca && cb) {
        r.rule = StencilRule::Average;
        r.eval = Eval::Average;
    } else {
        r.rule = StencilRule::OneExtraordinary;
        r.eval = ca ? Eval::ValenceH : Eval::ValenceT;
    }
    return true;
}

// SPEC §2 by the endpoints' classes (ca, cb: can use rule 2; ra, rb: regular, i.e.
// interior of valence 6 within max_stencil_valence), at least one capable.
[[gnu::always_inline]] inline StencilEvaluator::Eval StencilEvaluator::plain_rule(
    bool ca, bool cb, bool ra, bool rb, StencilRule& rule) noexcept {
    if (ra && rb) {
        rule = StencilRule::TenPoint;
        return Eval::EightPoint;
    }
    if (ca && cb) {
        rule = ra || rb ? StencilRule::OneExtraordinary : StencilRule::Average;
        return ra ? Eval::ValenceT : rb ? Eval::ValenceH : Eval::Average;
    }
    // One endpoint on a boundary (or not capable): the interior endpoint's rule,
    // K = 6 included (SPEC §2.4).
    rule = StencilRule::OneExtraordinary;
    return ca ? Eval::ValenceH : Eval::ValenceT;
}

StencilEvaluator::RuleChoice StencilEvaluator::select_rule(std::uint32_t h, std::uint32_t t,
                                                           std::uint32_t a, std::uint32_t b) const {
    RuleChoice r;
    const bool ca = stencil_capable(a), cb = stencil_capable(b);
    if (!ca && !cb) {
        r.rule = StencilRule::Fallback;
        r.eval = Eval::EightPoint;
        return r;
    }
    if (options_.tension.enabled && tension_rule(h, t, a, b, ca, cb, r)) return r;
    r.eval = plain_rule(ca, cb, class_[a] == kRegular, class_[b] == kRegular, r.rule);
    return r;
}

StencilEvaluator::Plan StencilEvaluator::plan(std::uint32_t e) const {
    Plan pl;
    const std::uint32_t h = conn_.edge_half[e];
    const std::uint32_t* idx = mesh_.indices.data();
    const std::uint32_t a = idx[h], b = idx[next_corner(h)];
    const std::uint32_t t = conn_.twin[h];
    pl.h = h;
    pl.t = t;
    pl.a = a;
    pl.b = b;
    if (conn_.edge_flags[e] != 0 || t == kInvalidIndex) {
        pl.rule = StencilRule::Boundary;
        pl.eval = a == b ? Plan::Eval::Point : Plan::Eval::Boundary;
        return pl;
    }
    pl.choice = select_rule(h, t, a, b);
    pl.rule = pl.choice.rule;
    pl.eval = pl.choice.eval;
    return pl;
}

// The hot path: plan()'s decision (tension_rule, plain_rule), evaluated at once so
// that nothing is stored per edge (EdgeStencil.TermsReproduceTheEdgePoint keeps the
// two equal).
D3 StencilEvaluator::rule_point(std::uint32_t h, StencilRule& rule, bool& tension_acted) const {
    tension_acted = false;
    const std::uint32_t* idx = mesh_.indices.data();
    const std::uint32_t a = idx[h], b = idx[next_corner(h)];
    const std::uint32_t t = conn_.twin[h];
    // Only a manifold edge that is not a crease has a twin (edge_flags[e] == 0).
    if (t == kInvalidIndex) {
        rule = StencilRule::Boundary;
        if (a == b) return p(a);
        return boundary_point(a, b);
    }
    const bool ca = stencil_capable(a), cb = stencil_capable(b);
    if (!ca && !cb) {
        rule = StencilRule::Fallback;
        return eight_point(h);
    }
    if (options_.tension.enabled) {
        RuleChoice r;
        if (tension_rule(h, t, a, b, ca, cb, r)) {
            tension_acted = true;
            rule = r.rule;
            if (r.eval == Eval::Average)
                return 0.5 *
                       (valence_rule(h, r.ne, r.la1, r.la2) + valence_rule(t, r.ne, r.lb1, r.lb2));
            return r.eval == Eval::ValenceH ? valence_rule(h, r.ne, r.la1, r.la2)
                                            : valence_rule(t, r.ne, r.lb1, r.lb2);
        }
    }
    // plain_rule(), written out: through its enum this function ran 6% more
    // instructions (callgrind, meshpost_bench --profile-small 2: 59.3M against
    // 55.7M). EdgeStencil.TermsReproduceTheEdgePoint checks that the two agree.
    const bool ra = class_[a] == kRegular, rb = class_[b] == kRegular;
    if (ra && rb) {
        rule = StencilRule::TenPoint;
        return eight_point(h);
    }
    if (ca && cb) {
        if (ra) {
            rule = StencilRule::OneExtraordinary;
            return valence_rule(t, nullptr, 0, 0);
        }
        if (rb) {
            rule = StencilRule::OneExtraordinary;
            return valence_rule(h, nullptr, 0, 0);
        }
        rule = StencilRule::Average;
        return 0.5 * (valence_rule(h, nullptr, 0, 0) + valence_rule(t, nullptr, 0, 0));
    }
    // One endpoint on a boundary (or not capable): the interior endpoint's rule,
    // K = 6 included (SPEC §2.4).
    rule = StencilRule::OneExtraordinary;
    return ca ? valence_rule(h, nullptr, 0, 0) : valence_rule(t, nullptr, 0, 0);
}

void StencilEvaluator::valence_terms(std::uint32_t h, const double* n_e, double l1, double l2,
                                     double scale, std::vector<StencilTerm>& out) const {
    // Mirrors valence_rule.
    const std::uint32_t a = mesh_.indices[h];
    const std::uint32_t k = conn_.valence[a];
    const double* s = ring_weights(k);
    const D3 pa = p(a);
    const std::size_t first = out.size();
    double sum_w = 0.75;
    out.push_back({a, 0.75});
    std::uint32_t g = h;
    const D3 ne = n_e ? D3{n_e[0], n_e[1], n_e[2]} : D3{};
    const double inv_l = (l1 + l2) > 0 ? 2.0 / (l1 + l2) : 0.0;
    for (std::uint32_t j = 0; j < k; ++j) {
        const std::uint32_t e = mesh_.indices[next_corner(g)];
        double w = s[j];
        if (n_e && j != 0) {
            const double b = std::fabs(dot(ne, p(e) - pa)) * inv_l;
            if (b > options_.tension.a)
                w *= options_.tension.c * std::pow(options_.tension.alpha, -b);
        }
        out.push_back({e, w});
        sum_w += w;
        g = conn_.rotate(g);
        if (g == kInvalidIndex) break;
    }
    const double f = scale / sum_w;
    for (std::size_t i = first; i < out.size(); ++i) out[i].weight *= f;
}

void StencilEvaluator::eight_point_terms(std::uint32_t h, std::vector<StencilTerm>& out) const {
    // Mirrors eight_point: a reflected vertex e0 + e1 - opposite adds three terms.
    const std::uint32_t t = conn_.twin[h];
    const std::uint32_t* idx = mesh_.indices.data();
    const std::uint32_t a = idx[h], b = idx[next_corner(h)];
    const std::uint32_t x = idx[prev_corner(h)], y = idx[prev_corner(t)];
    const double w = options_.w;
    const double wc = -0.0625 - w;
    out.push_back({a, 0.5 - w});
    out.push_back({b, 0.5 - w});
    out.push_back({x, 0.125 + 2 * w});
    out.push_back({y, 0.125 + 2 * w});
    auto across = [&](std::uint32_t g, std::uint32_t e0, std::uint32_t e1, std::uint32_t opposite) {
        const std::uint32_t tw = conn_.twin[g];
        if (tw != kInvalidIndex) {
            out.push_back({idx[prev_corner(tw)], wc});
        } else {
            out.push_back({e0, wc});
            out.push_back({e1, wc});
            out.push_back({opposite, -wc});
        }
    };
    across(next_corner(h), b, x, a);
    across(prev_corner(h), x, a, b);
    across(next_corner(t), a, y, b);
    across(prev_corner(t), y, b, a);
    if (w != 0) {
        auto opposite_ring = [&](std::uint32_t g) {
            for (int s = 0; s < 3; ++s) g = conn_.rotate(g);
            return idx[next_corner(g)];
        };
        out.push_back({opposite_ring(h), w});
        out.push_back({opposite_ring(t), w});
    }
}

void StencilEvaluator::boundary_terms(std::uint32_t a, std::uint32_t b,
                                      std::vector<StencilTerm>& out) const {
    // Mirrors boundary_point: a reflected neighbour 2v - other adds two terms.
    auto along = [&](std::uint32_t v, std::uint32_t other) {
        double cos_turn;
        const std::uint32_t n = curve_next(v, other, cos_turn);
        if (n != kInvalidIndex) {
            out.push_back({n, -1.0 / 16});
            return;
        }
        out.push_back({v, -2.0 / 16});
        out.push_back({other, 1.0 / 16});
    };
    out.push_back({a, 9.0 / 16});
    out.push_back({b, 9.0 / 16});
    along(a, b);
    along(b, a);
}

void StencilEvaluator::edge_stencil(std::uint32_t e, std::vector<StencilTerm>& out) const {
    const std::size_t first = out.size();
    plan_terms(e, out);
    if (!features_) return;
    // The offset bound as an affine blend with the midpoint: (1 - s) m + s q.
    D3 q{};
    for (std::size_t i = first; i < out.size(); ++i) q = q + out[i].weight * p(out[i].vertex);
    double s = 1;
    bounded(conn_.edge_half[e], q, &s);
    if (s == 1) return;
    const std::uint32_t h = conn_.edge_half[e];
    for (std::size_t i = first; i < out.size(); ++i) out[i].weight *= s;
    out.push_back({mesh_.indices[h], 0.5 * (1 - s)});
    out.push_back({mesh_.indices[next_corner(h)], 0.5 * (1 - s)});
}

void StencilEvaluator::plan_terms(std::uint32_t e, std::vector<StencilTerm>& out) const {
    const Plan pl = plan(e);
    const double* ne = pl.choice.tension ? pl.choice.ne : nullptr;
    switch (pl.eval) {
        case Plan::Eval::Point:
            out.push_back({pl.a, 1.0});
            return;
        case Plan::Eval::Boundary:
            boundary_terms(pl.a, pl.b, out);
            return;
        case Plan::Eval::EightPoint:
            eight_point_terms(pl.h, out);
            return;
        case Plan::Eval::ValenceH:
            valence_terms(pl.h, ne, pl.choice.la1, pl.choice.la2, 1.0, out);
            return;
        case Plan::Eval::ValenceT:
            valence_terms(pl.t, ne, pl.choice.lb1, pl.choice.lb2, 1.0, out);
            return;
        case Plan::Eval::Average:
            valence_terms(pl.h, ne, pl.choice.la1, pl.choice.la2, 0.5, out);
            valence_terms(pl.t, ne, pl.choice.lb1, pl.choice.lb2, 0.5, out);
            return;
    }
}

}  // namespace meshpost::detail
