// SPDX-License-Identifier: Apache-2.0
// The edge-point stage (refine/edge_points.cpp, with the stencils of stencil.cpp), run
// as refine_level runs it, with exact properties: a flat region gives edge midpoints
// (docs/algorithm.md §3b), a regular interior edge the 8-point butterfly of SPEC §2
// rule 1, a boundary edge the 4-point rule (rule 4), and with the feature rules no
// new point leaves the sagitta bound of docs/algorithm.md §3. The stencil
// neighbourhoods are found here from the face list, not from the Connectivity.
#include "refine/edge_points.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "helpers.h"
#include "refine/connectivity.h"
#include "refine/flatness.h"
#include "refine/level.h"
#include "refine/split.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

using detail::D3;

// SPEC §2 rule 1 with w = 0 (the 8-point butterfly) and rule 4.
constexpr double kEdge = 1.0 / 2, kWing = 1.0 / 8, kFar = -1.0 / 16;
constexpr double kNear4 = 9.0 / 16, kFar4 = -1.0 / 16;

// One level's edge points, as refine_level computes them: the workspace with the
// level's face normals, connectivity (crease cuts included), marks and stencils.
struct Stage {
    detail::LevelWorkspace ws;
    std::vector<Vec3f> positions;
    LevelStats stats;
    Diagnostics diagnostics;
};

// Which walk of compute_edge_points runs: every edge marked walks the faces; one
// boundary edge (or edge 0) left unmarked makes it walk the marked edges.
enum class Walk { Faces, Edges };

// marks: per edge of the connectivity; empty = what mark_rough_edges marks (all when
// options.uniform), with one edge unmarked for Walk::Edges.
std::unique_ptr<Stage> run_stage(const Mesh& in, const RefineOptions& o,
                                 const std::vector<std::uint8_t>& marks = {},
                                 Walk walk = Walk::Faces) {
    auto s = std::make_unique<Stage>();
    const bool features = o.rules == RefineRules::Features && !o.uniform;
    s->ws.face_normals = detail::unit_face_normals(in);
    s->ws.conn = detail::build_with_creases(in, detail::crease_test(in, o, s->ws.face_normals), 1);
    const detail::Connectivity& c = s->ws.conn;
    s->ws.marked.assign(c.edge_count, 1);
    if (!marks.empty())
        s->ws.marked = marks;
    else if (!o.uniform)
        detail::mark_rough_edges(in, c, s->ws.face_normals, o.thresholds[0], features,
                                 s->ws.marked);
    if (walk == Walk::Edges) {
        std::uint32_t e = 0;
        while (e + 1 < c.edge_count && !(c.edge_flags[e] & detail::kEdgeBoundary)) ++e;
        s->ws.marked[e] = 0;
    }
    auto size = detail::plan_split(in, c, s->ws.marked, o, 1);
    EXPECT_TRUE(size);
    s->ws.eval.emplace(in, c, o, s->ws.face_normals, features);
    const Status st = detail::compute_edge_points(in, *size, o, 1, 1, s->ws, s->positions, s->stats,
                                                  s->diagnostics);
    EXPECT_TRUE(st) << st.error().to_string();
    return s;
}

// Endpoints of edge e of the stage's connectivity.
std::pair<std::uint32_t, std::uint32_t> ends(const Mesh& m, const detail::Connectivity& c,
                                             std::uint32_t e) {
    const std::uint32_t h = c.edge_half[e];
    return {m.indices[h], m.indices[detail::next_corner(h)]};
}

// The faces' third vertices on each undirected edge, from the face list alone.
struct EdgeMap {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> third;
    explicit EdgeMap(const Mesh& m) {
        for (std::size_t f = 0; f < m.face_count(); ++f)
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t a = m.indices[3 * f + k], b = m.indices[3 * f + (k + 1) % 3];
                third[key(a, b)].push_back(m.indices[3 * f + (k + 2) % 3]);
            }
    }
    static std::pair<std::uint32_t, std::uint32_t> key(std::uint32_t a, std::uint32_t b) {
        return {std::min(a, b), std::max(a, b)};
    }
    const std::vector<std::uint32_t>& at(std::uint32_t a, std::uint32_t b) const {
        return third.at(key(a, b));
    }
    // The vertex across edge (a, b) from `not_this`; kInvalidIndex if none.
    std::uint32_t across(std::uint32_t a, std::uint32_t b, std::uint32_t not_this) const {
        const auto& t = at(a, b);
        if (t.size() != 2) return kInvalidIndex;
        return t[0] == not_this ? t[1] : t[0];
    }
    // Vertex -> number of neighbours, and whether it is on a boundary edge.
    std::vector<std::uint32_t> valence(std::size_t nv, std::vector<bool>& boundary) const {
        std::vector<std::uint32_t> n(nv, 0);
        boundary.assign(nv, false);
        for (const auto& [k, t] : third) {
            ++n[k.first], ++n[k.second];
            if (t.size() == 1) boundary[k.first] = boundary[k.second] = true;
        }
        return n;
    }
};

D3 at(const Mesh& m, std::uint32_t v) { return detail::to_d(m.positions[v]); }

// An n x n lattice of squares, each cut along the same diagonal (interior vertices of
// valence 6), at integer x, y and a random integer height: every stencil of SPEC §2 is
// then exact in double and in float, in any order of summation.
Mesh bumpy_lattice(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> height(-3, 3);
    Mesh m;
    for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j)
            m.positions.push_back({float(j), float(i), float(height(rng))});
    auto id = [&](int i, int j) { return std::uint32_t(i * (n + 1) + j); };
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            m.indices.insert(m.indices.end(), {id(i, j), id(i, j + 1), id(i + 1, j + 1)});
            m.indices.insert(m.indices.end(), {id(i, j), id(i + 1, j + 1), id(i + 1, j)});
        }
    return m;
}

// The paper's rules without tension: SPEC §2 alone.
RefineOptions plain_butterfly(bool uniform) {
    RefineOptions o;
    o.levels = 1;
    o.rules = RefineRules::Paper;
    o.tension = Tension::off();
    o.uniform = uniform;
    o.thresholds = {2.0};  // every edge rough when adaptive
    return o;
}

TEST(EdgePoints, FlatRegionGivesMidpointsExactly) {
    // A jittered grid in the plane z = 0: every face has a coplanar neighbour, so
    // under the feature rules every new point is its edge's midpoint, bit for bit.
    for (const unsigned seed : {1u, 2u, 3u}) {
        Mesh m = grid(6);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<float> jitter(-0.04f, 0.04f);
        for (Vec3f& p : m.positions)
            if (p.x > 0 && p.x < 1 && p.y > 0 && p.y < 1) p.x += jitter(rng), p.y += jitter(rng);
        RefineOptions o;
        o.levels = 1;
        o.thresholds = {2.0};
        const auto s = run_stage(m, o);
        const detail::Connectivity& c = s->ws.conn;
        ASSERT_EQ(s->positions.size(), m.vertex_count() + c.edge_count);
        for (std::uint32_t e = 0; e < c.edge_count; ++e) {
            const auto [a, b] = ends(m, c, e);
            const Vec3f mid = detail::to_f((at(m, a) + at(m, b)) * 0.5);
            const Vec3f q = s->positions[s->ws.edge_vertex[e]];
            EXPECT_EQ(q.x, mid.x) << "edge " << a << "-" << b;
            EXPECT_EQ(q.y, mid.y) << "edge " << a << "-" << b;
            EXPECT_EQ(q.z, 0.0f);
        }
        // Old vertices are never moved.
        for (std::size_t v = 0; v < m.vertex_count(); ++v) {
            EXPECT_EQ(s->positions[v].x, m.positions[v].x);
            EXPECT_EQ(s->positions[v].y, m.positions[v].y);
            EXPECT_EQ(s->positions[v].z, m.positions[v].z);
        }
    }
}

TEST(EdgePoints, RegularInteriorEdgeIsTheEightPointButterfly) {
    const Mesh m = bumpy_lattice(6, 11);
    const EdgeMap em(m);
    std::vector<bool> boundary;
    const std::vector<std::uint32_t> valence = em.valence(m.vertex_count(), boundary);
    auto regular = [&](std::uint32_t v) { return !boundary[v] && valence[v] == 6; };
    for (const Walk walk : {Walk::Faces, Walk::Edges}) {
        const auto s = run_stage(m, plain_butterfly(walk == Walk::Faces), {}, walk);
        const detail::Connectivity& c = s->ws.conn;
        std::size_t checked = 0;
        for (std::uint32_t e = 0; e < c.edge_count; ++e) {
            const auto [a, b] = ends(m, c, e);
            if (!regular(a) || !regular(b)) continue;
            const auto& wings = em.at(a, b);
            ASSERT_EQ(wings.size(), 2u);
            const std::uint32_t b0 = wings[0], b1 = wings[1];
            const std::uint32_t c0 = em.across(a, b0, b), c1 = em.across(b0, b, a),
                                c2 = em.across(a, b1, b), c3 = em.across(b1, b, a);
            ASSERT_NE(c0, kInvalidIndex);
            ASSERT_NE(c1, kInvalidIndex);
            ASSERT_NE(c2, kInvalidIndex);
            ASSERT_NE(c3, kInvalidIndex);
            const D3 want = kEdge * (at(m, a) + at(m, b)) + kWing * (at(m, b0) + at(m, b1)) +
                            kFar * (at(m, c0) + at(m, c1) + at(m, c2) + at(m, c3));
            const Vec3f q = s->positions[s->ws.edge_vertex[e]];
            EXPECT_EQ(q.x, float(want.x)) << a << "-" << b;
            EXPECT_EQ(q.y, float(want.y)) << a << "-" << b;
            EXPECT_EQ(q.z, float(want.z)) << a << "-" << b;
            ++checked;
        }
        // 5 x 5 interior vertices of the 6 x 6 lattice: 4*5 + 5*4 + 4*4 edges between them.
        EXPECT_EQ(checked, 56u);
        EXPECT_EQ(s->stats.tension_edges, 0u);
    }
}

TEST(EdgePoints, BoundaryEdgeIsTheFourPointRule) {
    // The lattice's sides: p = -1/16 p_-1 + 9/16 p0 + 9/16 p1 - 1/16 p2 along the
    // boundary curve, for every boundary edge whose curve goes on at both ends.
    const Mesh m = bumpy_lattice(5, 4);
    const EdgeMap em(m);
    // Boundary neighbours of each vertex, from the face list.
    std::map<std::uint32_t, std::vector<std::uint32_t>> along;
    for (const auto& [k, t] : em.third)
        if (t.size() == 1) along[k.first].push_back(k.second), along[k.second].push_back(k.first);
    auto beyond = [&](std::uint32_t v, std::uint32_t from) {
        const auto& n = along.at(v);
        return n.size() == 2 ? (n[0] == from ? n[1] : n[0]) : kInvalidIndex;
    };
    for (const Walk walk : {Walk::Faces, Walk::Edges}) {
        const auto s = run_stage(m, plain_butterfly(walk == Walk::Faces), {}, walk);
        const detail::Connectivity& c = s->ws.conn;
        std::size_t checked = 0;
        for (std::uint32_t e = 0; e < c.edge_count; ++e) {
            if (!(c.edge_flags[e] & detail::kEdgeBoundary)) continue;
            if (!s->ws.marked[e]) continue;
            const auto [a, b] = ends(m, c, e);
            const std::uint32_t pm = beyond(a, b), pp = beyond(b, a);
            ASSERT_NE(pm, kInvalidIndex);
            ASSERT_NE(pp, kInvalidIndex);
            const D3 want =
                kFar4 * at(m, pm) + kNear4 * at(m, a) + kNear4 * at(m, b) + kFar4 * at(m, pp);
            const Vec3f q = s->positions[s->ws.edge_vertex[e]];
            EXPECT_EQ(q.x, float(want.x)) << a << "-" << b;
            EXPECT_EQ(q.y, float(want.y)) << a << "-" << b;
            EXPECT_EQ(q.z, float(want.z)) << a << "-" << b;
            ++checked;
        }
        EXPECT_EQ(checked, walk == Walk::Faces ? 20u : 19u);  // 4 sides of 5 edges
    }
}

TEST(EdgePoints, AdaptiveMarksComputeTheSamePointsAsEveryEdge) {
    // The sparse walk (some edges marked) gives each marked edge the point the face
    // walk (every edge marked) gives it, and leaves unmarked edges without a vertex.
    const Mesh m = bumpy_sphere(2, 5);
    RefineOptions o;
    o.levels = 1;
    o.thresholds = {2.0};
    const auto all = run_stage(m, o);
    std::vector<std::uint8_t> some(all->ws.conn.edge_count, 0);
    for (std::size_t e = 0; e < some.size(); e += 3) some[e] = 1;
    const auto part = run_stage(m, o, some);
    for (std::uint32_t e = 0; e < some.size(); ++e) {
        if (!some[e]) {
            EXPECT_EQ(part->ws.edge_vertex[e], kInvalidIndex);
            continue;
        }
        const Vec3f q = part->positions[part->ws.edge_vertex[e]];
        const Vec3f r = all->positions[all->ws.edge_vertex[e]];
        EXPECT_EQ(q.x, r.x);
        EXPECT_EQ(q.y, r.y);
        EXPECT_EQ(q.z, r.z);
    }
}

TEST(EdgePoints, FeatureRulesNeverExceedTheSagittaBound) {
    // docs/algorithm.md §3: |q - m| <= slack (L/2) tan(phi/4), phi the angle between
    // the endpoints' vertex normals (closed meshes without creases: the normalised
    // sum of the unit normals of all faces around the vertex). With tension on and
    // off, slack 1 and 0.5, over random closed meshes.
    for (unsigned seed = 1; seed <= 6; ++seed)
        for (const bool tension : {true, false})
            for (const double slack : {1.0, 0.5}) {
                const Mesh m = bumpy_sphere(2, seed);
                RefineOptions o;
                o.levels = 1;
                o.thresholds = {2.0};
                o.offset_slack = slack;
                o.feature_angle = 3.1f;  // no creases, no corners: interior edges only
                if (!tension) o.tension = Tension::off();
                const auto s = run_stage(m, o);
                const detail::Connectivity& c = s->ws.conn;
                ASSERT_EQ(c.boundary_edges, 0u);
                std::vector<D3> vn(m.vertex_count());
                for (std::size_t f = 0; f < m.face_count(); ++f) {
                    const auto [a, b, cc] = m.face(f);
                    const D3 n = detail::normalized(
                        detail::cross(at(m, b) - at(m, a), at(m, cc) - at(m, a)));
                    for (const std::uint32_t v : {a, b, cc}) vn[v] += n;
                }
                double worst = 0;
                for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                    ASSERT_EQ(c.edge_flags[e], 0u);
                    const auto [a, b] = ends(m, c, e);
                    const D3 mid = (at(m, a) + at(m, b)) * 0.5;
                    const double len = detail::norm(at(m, b) - at(m, a));
                    const double cos_phi = std::clamp(
                        detail::dot(detail::normalized(vn[a]), detail::normalized(vn[b])), -1.0,
                        1.0);
                    const double bound = slack * (len / 2) * std::tan(std::acos(cos_phi) / 4);
                    const D3 q = detail::to_d(s->positions[s->ws.edge_vertex[e]]);
                    const double off = detail::norm(q - mid);
                    // The point is stored as float: half an ulp of its coordinates.
                    EXPECT_LE(off, bound + 1e-6 * (1 + detail::norm(mid))) << a << "-" << b;
                    worst = std::max(worst, bound > 0 ? off / bound : 0.0);
                }
                // The bound binds somewhere (the test would pass for midpoints too).
                EXPECT_GT(s->stats.bounded_edges, 0u) << "seed " << seed;
                EXPECT_GT(worst, 0.5) << "seed " << seed;
            }
}

}  // namespace
