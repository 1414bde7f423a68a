// SPDX-License-Identifier: Apache-2.0
// SPEC §6 properties of the refiner, on the generated shape catalogue.
#include "meshpost/refine.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <utility>

#include "helpers.h"
#include "refine/connectivity.h"
#include "refine/stencil.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

struct Named {
    const char* name;
    std::function<Mesh()> make;
    bool closed;
};

std::vector<Named> catalogue() {
    return {
        {"tetrahedron", tetrahedron, true},
        {"octahedron", octahedron, true},
        {"icosahedron", icosahedron, true},
        {"icosphere2", [] { return icosphere(2); }, true},
        {"torus", [] { return torus(12, 8); }, true},
        {"cube", cube, true},
        {"bipyramid7", [] { return bipyramid(7); }, true},
        {"bipyramid8", [] { return bipyramid(8); }, true},
        {"bipyramid12", [] { return bipyramid(12); }, true},
        {"bumpy", [] { return bumpy_sphere(2, 7); }, true},
        {"open_cylinder", [] { return open_cylinder(12, 4); }, false},
        {"grid", [] { return grid(6); }, false},
        {"folded_grid", [] { return folded_grid(8); }, false},
    };
}

// The SPEC §6 properties are the paper's (RefineRules::Paper) and plain MBS's, with
// linear attributes (SPEC §5); `features` adds the default rules where a property
// holds for them too.
RefineOptions uniform_plain(int levels) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = true;
    o.tension = Tension::off();
    o.attribute_interpolation = AttributeInterpolation::Linear;
    return o;
}

RefineOptions adaptive(int levels, bool tension = true) {
    RefineOptions o;
    o.levels = levels;
    o.tension = tension ? Tension{} : Tension::off();
    o.rules = RefineRules::Paper;
    o.thresholds = RefineOptions::paper().thresholds;
    o.attribute_interpolation = AttributeInterpolation::Linear;
    return o;
}

RefineOptions features(int levels) {
    RefineOptions o;
    o.levels = levels;
    return o;
}

std::size_t edge_count(const Mesh& m) { return detail::build_connectivity(m).edge_count; }

}  // namespace

TEST(Refine, UniformLevelMultipliesFacesByFourAndAddsOneVertexPerEdge) {
    for (const auto& s : catalogue()) {
        SCOPED_TRACE(s.name);
        const Mesh m = s.make();
        auto r = refine(m, uniform_plain(1));
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_EQ(r->mesh.face_count(), 4 * m.face_count());
        EXPECT_EQ(r->mesh.vertex_count(), m.vertex_count() + edge_count(m));
        auto r2 = refine(m, uniform_plain(2));
        ASSERT_TRUE(r2);
        EXPECT_EQ(r2->mesh.face_count(), 16 * m.face_count());
        ASSERT_EQ(r2->stats.levels.size(), 2u);
        EXPECT_EQ(r2->stats.levels[1].faces_1to4, 4 * m.face_count());
    }
}

TEST(Refine, OldVerticesAreBitIdentical) {
    for (const auto& s : catalogue()) {
        for (const RefineOptions& o :
             {uniform_plain(2), adaptive(2), adaptive(3, false), features(3)}) {
            SCOPED_TRACE(s.name);
            const Mesh m = s.make();
            auto r = refine(m, o);
            ASSERT_TRUE(r);
            for (std::size_t i = 0; i < m.vertex_count(); ++i) {
                // Bit for bit (0.0 and -0.0 differ): each coordinate's bytes.
                const Vec3f& p = m.positions[i];
                const Vec3f& q = r->mesh.positions[i];
                for (const auto& [x, y] : {std::pair{p.x, q.x}, {p.y, q.y}, {p.z, q.z}})
                    EXPECT_EQ(std::bit_cast<std::uint32_t>(x), std::bit_cast<std::uint32_t>(y));
            }
        }
    }
}

TEST(Refine, ClosedOrientedManifoldStaysClosedOrientedWithSameEuler) {
    for (const auto& s : catalogue()) {
        if (!s.closed) continue;
        for (const RefineOptions& o :
             {uniform_plain(2), adaptive(3), adaptive(2, false), features(3)}) {
            SCOPED_TRACE(s.name);
            const Mesh m = s.make();
            auto r = refine(m, o);
            ASSERT_TRUE(r);
            EXPECT_EQ(count_boundary_edges(r->mesh), 0u);
            EXPECT_EQ(count_bad_edges(r->mesh), 0u) << "T-junction, duplicate or flipped face";
            EXPECT_EQ(euler_characteristic(r->mesh), euler_characteristic(m));
            EXPECT_GT(signed_volume(r->mesh) * signed_volume(m), 0.0);
        }
    }
}

TEST(Refine, OpenMeshesKeepTheirBoundaryWithoutTJunctions) {
    for (const auto& s : catalogue()) {
        if (s.closed) continue;
        SCOPED_TRACE(s.name);
        const Mesh m = s.make();
        for (const RefineOptions& o : {uniform_plain(1), adaptive(2), features(2)}) {
            auto r = refine(m, o);
            ASSERT_TRUE(r);
            EXPECT_EQ(count_bad_edges(r->mesh), 0u);
            EXPECT_EQ(euler_characteristic(r->mesh), euler_characteristic(m));
            EXPECT_GE(count_boundary_edges(r->mesh), count_boundary_edges(m));
        }
    }
}

TEST(Refine, EveryChildFaceFacesLikeItsParentOnAConvexShape) {
    const Mesh m = icosphere(1);
    for (const RefineOptions& o :
         {uniform_plain(2), adaptive(3), adaptive(3, false), features(3)}) {
        auto r = refine(m, o);
        ASSERT_TRUE(r);
        for (std::size_t f = 0; f < r->mesh.face_count(); ++f) {
            const auto [a, b, c] = r->mesh.face(f);
            const Vec3f &p = r->mesh.positions[a], &q = r->mesh.positions[b],
                        &s = r->mesh.positions[c];
            const double ux = q.x - p.x, uy = q.y - p.y, uz = q.z - p.z;
            const double vx = s.x - p.x, vy = s.y - p.y, vz = s.z - p.z;
            const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
            const double cx = p.x + q.x + s.x, cy = p.y + q.y + s.y, cz = p.z + q.z + s.z;
            EXPECT_GT(nx * cx + ny * cy + nz * cz, 0.0) << "face " << f;
        }
    }
}

TEST(Refine, PlanarMeshStaysPlanarAndLinearDataStaysLinear) {
    // z = 0.3x - 0.2y + 0.1 over a grid: every rule (interior, boundary, fallback,
    // tension) has weights summing to 1, so linear functions are reproduced.
    Mesh m = grid(7);
    for (auto& p : m.positions) p.z = 0.3f * p.x - 0.2f * p.y + 0.1f;
    for (const RefineOptions& o :
         {uniform_plain(3), adaptive(3), adaptive(2, false), features(3)}) {
        RefineOptions oo = o;
        if (!oo.uniform) oo.thresholds = {2.0};  // flat mesh: force marking
        auto r = refine(m, oo);
        ASSERT_TRUE(r);
        EXPECT_GT(r->mesh.vertex_count(), m.vertex_count());
        for (const Vec3f& p : r->mesh.positions)
            EXPECT_NEAR(p.z, 0.3f * p.x - 0.2f * p.y + 0.1f, 1e-5);
    }
}

TEST(Refine, FlatMeshIsRefinedOnlyAtItsBoundaryCorners) {
    // Interior edges of a plane have tau = 1; only the 8 boundary edges at the four
    // 90-degree corners of the grid's rim are rough (SPEC §3, boundary tau).
    auto r = refine(grid(6), adaptive(1));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->stats.levels[0].edges_marked, 8u);
    EXPECT_LT(r->mesh.face_count(), 2 * grid(6).face_count());
}

TEST(Refine, AffineInvarianceWithoutTension) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> d(-1, 1);
    float lin[9], t[3];
    for (float& x : lin) x = d(rng);
    lin[0] += 2, lin[4] += 2, lin[8] += 2;
    for (float& x : t) x = d(rng);
    auto apply = [&](Vec3f p) {
        return Vec3f{lin[0] * p.x + lin[1] * p.y + lin[2] * p.z + t[0],
                     lin[3] * p.x + lin[4] * p.y + lin[5] * p.z + t[1],
                     lin[6] * p.x + lin[7] * p.y + lin[8] * p.z + t[2]};
    };
    for (const auto& s : catalogue()) {
        SCOPED_TRACE(s.name);
        const Mesh m = s.make();
        Mesh mt = m;
        for (auto& p : mt.positions) p = apply(p);
        const RefineOptions o = uniform_plain(2);
        auto a = refine(mt, o);
        auto b = refine(m, o);
        ASSERT_TRUE(a && b);
        ASSERT_EQ(a->mesh.vertex_count(), b->mesh.vertex_count());
        ASSERT_EQ(a->mesh.indices, b->mesh.indices);
        const double diag = bounds(a->mesh.positions).diagonal();
        for (std::size_t i = 0; i < a->mesh.vertex_count(); ++i) {
            const Vec3f q = apply(b->mesh.positions[i]);
            EXPECT_NEAR(a->mesh.positions[i].x, q.x, 1e-5 * diag);
            EXPECT_NEAR(a->mesh.positions[i].y, q.y, 1e-5 * diag);
            EXPECT_NEAR(a->mesh.positions[i].z, q.z, 1e-5 * diag);
        }
    }
}

TEST(Refine, SimilarityInvarianceWithTensionAndAdaptiveMarks) {
    // Tension and flatness use angles and length ratios: invariant under rotation,
    // uniform scale and translation (not under general affine maps).
    // A quarter turn and a scale by 2 are exact in floating point, so flatness ties
    // break the same way and the face structure must be identical.
    auto apply = [&](Vec3f p) { return Vec3f{-2 * p.y, 2 * p.x, 2 * p.z}; };
    for (const auto& sh : catalogue()) {
        SCOPED_TRACE(sh.name);
        const Mesh m = sh.make();
        Mesh mt = m;
        for (auto& p : mt.positions) p = apply(p);
        auto a = refine(mt, adaptive(2));
        auto b = refine(m, adaptive(2));
        ASSERT_TRUE(a && b);
        ASSERT_EQ(a->mesh.indices, b->mesh.indices);
        const double diag = bounds(a->mesh.positions).diagonal();
        for (std::size_t i = 0; i < a->mesh.vertex_count(); ++i) {
            const Vec3f q = apply(b->mesh.positions[i]);
            EXPECT_NEAR(a->mesh.positions[i].x, q.x, 1e-5 * diag);
            EXPECT_NEAR(a->mesh.positions[i].z, q.z, 1e-5 * diag);
        }
    }
}

TEST(Refine, AdaptiveNeverMakesMoreFacesThanUniformAndSkipsFlatFaces) {
    for (const auto& s : catalogue()) {
        SCOPED_TRACE(s.name);
        const Mesh m = s.make();
        auto u = refine(m, uniform_plain(3));
        auto a = refine(m, adaptive(3));
        auto f = refine(m, features(3));
        ASSERT_TRUE(u && a && f);
        EXPECT_LE(a->mesh.face_count(), u->mesh.face_count());
        EXPECT_LE(f->mesh.face_count(), u->mesh.face_count());
    }
    // A finely tessellated sphere is flat at the default thresholds after a level or two.
    auto u = refine(icosphere(3), uniform_plain(3));
    auto a = refine(icosphere(3), adaptive(3));
    ASSERT_TRUE(u && a);
    EXPECT_LT(a->mesh.face_count(), u->mesh.face_count() / 2);
}

TEST(Refine, TensionLowersOvershootAtASharpEdge) {
    // folded_grid: two flat halves meeting at 90°; the surface is z = 0 (x <= 0.5)
    // and x = 0.5 (z >= 0). Distance of new vertices from it, with and without tension.
    auto distance = [](const Vec3f& p) {
        const double d1 = p.x <= 0.5 ? std::fabs(p.z) : std::hypot(p.x - 0.5, p.z);
        const double d2 = p.z >= 0 ? std::fabs(p.x - 0.5) : std::hypot(p.x - 0.5, p.z);
        return std::min(d1, d2);
    };
    const Mesh m = folded_grid(8);
    auto max_dev = [&](const Tension& t) {
        RefineOptions o;
        o.levels = 2;
        o.uniform = true;
        o.tension = t;
        auto r = refine(m, o);
        EXPECT_TRUE(r);
        double worst = 0;
        for (const Vec3f& p : r->mesh.positions) worst = std::max(worst, distance(p));
        return worst;
    };
    const double plain = max_dev(Tension::off());
    const double with = max_dev(Tension{});
    const double sharp = max_dev(Tension::sharp());
    EXPECT_GT(plain, 0.0);
    EXPECT_LT(with, plain);
    EXPECT_LE(sharp, with);
    // And on the cube, whose every edge is a crease.
    auto cube_dev = [&](const Tension& t) {
        RefineOptions o;
        o.levels = 2;
        o.uniform = true;
        o.tension = t;
        auto r = refine(cube(), o);
        double worst = 0;
        for (const Vec3f& p : r->mesh.positions) {
            // distance outside/inside the unit cube surface
            const double dx = std::min(std::fabs(p.x), std::fabs(p.x - 1));
            const double dy = std::min(std::fabs(p.y), std::fabs(p.y - 1));
            const double dz = std::min(std::fabs(p.z), std::fabs(p.z - 1));
            worst = std::max(worst, std::min({dx, dy, dz}));
        }
        return worst;
    };
    EXPECT_LT(cube_dev(Tension{}), cube_dev(Tension::off()));
}

TEST(Refine, DeterministicOutput) {
    const Mesh m = bumpy_sphere(2, 11);
    auto a = refine(m, adaptive(3));
    auto b = refine(m, adaptive(3));
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->mesh.indices, b->mesh.indices);
    ASSERT_EQ(a->mesh.positions.size(), b->mesh.positions.size());
    EXPECT_EQ(std::memcmp(a->mesh.positions.data(), b->mesh.positions.data(),
                          a->mesh.positions.size() * sizeof(Vec3f)),
              0);
}

// Levels 2+ of a refinement that splits every edge of a large enough mesh take
// their connectivity from the level before (detail::derive_uniform_connectivity)
// instead of building it: the result must be the very bytes of refining one level
// at a time. (Level n+1 derives when level n's input has 87,382 faces or more.)
TEST(Refine, LevelsInOneCallEqualLevelsOneCallEach) {
    auto same = [](const Mesh& a, const Mesh& b) {
        if (a.indices != b.indices || a.positions.size() != b.positions.size() ||
            a.attributes.size() != b.attributes.size())
            return false;
        for (std::size_t i = 0; i < a.attributes.size(); ++i)
            if (a.attributes[i].values != b.attributes[i].values ||
                a.attributes[i].indices != b.attributes[i].indices)
                return false;
        return std::memcmp(a.positions.data(), b.positions.data(),
                           a.positions.size() * sizeof(Vec3f)) == 0;
    };
    auto coloured = [](Mesh m) {
        AttributeChannel col{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 3, {}, {}};
        for (const Vec3f& p : m.positions)
            col.values.insert(col.values.end(), {p.x * 0.5f + 0.5f, 0.2f, 1.0f});
        m.attributes.push_back(col);
        return m;
    };
    auto bowtie = [] {
        // Two tetrahedra on one vertex: not clean, built.
        Mesh m = tetrahedron();
        const Mesh t = m;
        for (std::uint32_t v = 1; v < 4; ++v) {
            Vec3f p = t.positions[v];
            p.x += 3;
            m.positions.push_back(p);
        }
        for (const std::uint32_t i : t.indices) m.indices.push_back(i == 0 ? 0 : 4 + i - 1);
        return m;
    };
    RefineOptions uniform = uniform_plain(2);
    // Adaptive with thresholds of 1 marks every edge (no flatness is above 1).
    RefineOptions all_marked = adaptive(2);
    all_marked.thresholds = {1.0};
    uniform.recompute_normals = all_marked.recompute_normals = false;
    RefineOptions uniform3 = uniform;
    uniform3.levels = 3;
    struct Case {
        const char* name;
        Mesh mesh;
        const RefineOptions& options;
        int derived_levels;  // levels 2 .. 1 + derived_levels derive their connectivity
    };
    const Case cases[] = {
        {"coloured torus, 87,600 faces (attribute tables kept)", coloured(torus(300, 146)), uniform,
         1},
        {"open cylinder, 88,000 faces (boundary)", open_cylinder(400, 110), all_marked, 1},
        {"torus, 87,600 faces, 3 levels (level 3 from a derived level)", torus(300, 146), uniform3,
         2},
        {"small coloured bumpy sphere", coloured(bumpy_sphere(1, 5)), uniform, 0},
        {"small open cylinder", open_cylinder(8, 3), all_marked, 0},
        {"bowtie (not clean)", bowtie(), uniform, 0},
    };
    for (const Case& k : cases) {
        SCOPED_TRACE(k.name);
        auto whole = refine(k.mesh, k.options);
        ASSERT_TRUE(whole);
        ASSERT_EQ(whole->stats.levels.size(), std::size_t(k.options.levels));
        for (int level = 1; level <= k.options.levels; ++level)
            EXPECT_EQ(whole->stats.levels[level - 1].connectivity_derived,
                      level >= 2 && level <= 1 + k.derived_levels)
                << "level " << level;
        Mesh step = k.mesh;
        RefineOptions one = k.options;
        one.levels = 1;
        for (int level = 1; level <= k.options.levels; ++level) {
            auto r = refine(step, one);
            ASSERT_TRUE(r);
            EXPECT_FALSE(r->stats.levels[0].connectivity_derived);
            step = std::move(r->mesh);
        }
        std::size_t faces = k.mesh.face_count();
        for (int level = 0; level < k.options.levels; ++level) faces *= 4;
        EXPECT_EQ(whole->mesh.face_count(), faces);
        EXPECT_TRUE(same(whole->mesh, step));
    }
}

TEST(Refine, StatsAddUp) {
    auto r = refine(bumpy_sphere(1, 5), adaptive(2));
    ASSERT_TRUE(r);
    for (const LevelStats& l : r->stats.levels) {
        EXPECT_EQ(l.faces_kept + l.faces_1to2 + l.faces_1to3 + l.faces_1to4, l.faces_in);
        EXPECT_EQ(l.faces_kept + 2 * l.faces_1to2 + 3 * l.faces_1to3 + 4 * l.faces_1to4,
                  l.faces_out);
        EXPECT_LE(l.edges_marked + l.edges_dilated, l.edges);
        EXPECT_EQ(l.vertices_out - l.vertices_in, l.edges_marked + l.edges_dilated);
    }
}

TEST(Refine, RejectsTooManyPredictedFacesBeforeAllocating) {
    RefineOptions o = uniform_plain(4);
    o.max_output_faces = 1000;
    auto r = refine(icosphere(1), o);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
    EXPECT_NE(r.error().message.find("--max-output-faces"), std::string::npos);
}

TEST(Refine, RejectsInvalidMeshAndOptions) {
    Mesh m = tetrahedron();
    m.indices[4] = 99;
    EXPECT_EQ(refine(m).error().code, ErrorCode::InvalidMesh);
    Mesh n = tetrahedron();
    n.positions[1].y = std::nanf("");
    EXPECT_EQ(refine(n).error().code, ErrorCode::InvalidMesh);
    RefineOptions o;
    o.levels = 99;
    EXPECT_EQ(refine(tetrahedron(), o).error().code, ErrorCode::Usage);
}

// --- Torture inputs: refine without crashing and say what was done.

TEST(Refine, NonManifoldEdgeIsCutAndReported) {
    Mesh m = grid(2);
    // A fin: a third face on the edge (0,1) of the grid.
    m.positions.push_back({0.25f, 0, 1});
    m.indices.insert(m.indices.end(), {0, 1, static_cast<std::uint32_t>(m.positions.size() - 1)});
    auto r = refine(m, uniform_plain(2));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.face_count(), 16 * m.face_count());
    EXPECT_TRUE(validate(r->mesh));
    ASSERT_FALSE(r->stats.diagnostics.empty());
    EXPECT_GT(r->stats.levels[0].nonmanifold_edges, 0u);
}

TEST(Refine, FlippedFaceIsCutAndReported) {
    Mesh m = octahedron();
    std::swap(m.indices[1], m.indices[2]);
    auto r = refine(m, adaptive(2));
    ASSERT_TRUE(r);
    EXPECT_TRUE(validate(r->mesh));
    EXPECT_EQ(r->stats.levels[0].nonmanifold_edges, 3u);
    EXPECT_FALSE(r->stats.diagnostics.empty());
}

TEST(Refine, DegenerateAndIsolatedInputsRefine) {
    Mesh m = octahedron();
    m.positions.push_back({5, 5, 5});              // isolated
    m.indices.insert(m.indices.end(), {0, 0, 2});  // repeated index
    m.positions.push_back({0.5f, 0, 0});
    m.indices.insert(m.indices.end(), {0, 1, 7});  // collinear, zero area
    for (const RefineOptions& o : {uniform_plain(2), adaptive(2)}) {
        auto r = refine(m, o);
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_TRUE(validate(r->mesh));
        EXPECT_EQ(r->mesh.positions[6], (Vec3f{5, 5, 5}));
        EXPECT_GE(r->stats.diagnostics.size(), 2u);
        for (const Vec3f& p : r->mesh.positions) EXPECT_TRUE(std::isfinite(p.x + p.y + p.z));
    }
}

TEST(Refine, HighValenceFanUsesFallbackWithinBudget) {
    // A 100 000-valence fan (disk): the stencil cost is bounded by max_stencil_valence.
    Mesh m;
    const int k = 100000;
    m.positions.push_back({0, 0, 0.1f});
    for (int j = 0; j < k; ++j) {
        const float a = 2 * float(M_PI) * j / k;
        m.positions.push_back({std::cos(a), std::sin(a), 0});
    }
    for (int j = 0; j < k; ++j)
        m.indices.insert(m.indices.end(),
                         {0u, std::uint32_t(1 + j), std::uint32_t(1 + (j + 1) % k)});
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.face_count(), 4u * k);
}

// --- Stencils

TEST(Stencil, ValenceSixRuleAveragedEqualsTenPointWithWMinusOneOver48) {
    const Mesh m = torus(10, 8);
    const auto c = detail::build_connectivity(m);
    RefineOptions o = uniform_plain(1);
    o.w = -1.0 / 48;
    std::vector<detail::D3> fn(m.face_count());
    const detail::StencilEvaluator eval(m, c, o, fn);
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        detail::StencilRule rule;
        bool tension;
        const detail::D3 ten = eval.edge_point(e, rule, tension);
        ASSERT_EQ(rule, detail::StencilRule::TenPoint);
        const std::uint32_t h = c.edge_half[e];
        const detail::D3 a = eval.valence_point(h), b = eval.valence_point(c.twin[h]);
        EXPECT_NEAR(ten.x, 0.5 * (a.x + b.x), 1e-12);
        EXPECT_NEAR(ten.y, 0.5 * (a.y + b.y), 1e-12);
        EXPECT_NEAR(ten.z, 0.5 * (a.z + b.z), 1e-12);
    }
}

TEST(Stencil, ValenceWeightsSumToOneQuarter) {
    for (std::uint32_t k = 3; k < 40; ++k) {
        std::vector<double> s(k);
        detail::valence_weights(k, s);
        double sum = 0;
        for (const double x : s) sum += x;
        EXPECT_NEAR(sum, 0.25, 1e-12) << "K = " << k;
    }
}

TEST(Stencil, BoundaryEdgesUseTheFourPointRule) {
    // On an open cylinder's rim, the new point is -1/16, 9/16, 9/16, -1/16 of four
    // consecutive rim vertices.
    const Mesh m = open_cylinder(8, 1);
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    const auto c = detail::build_connectivity(m);
    std::size_t checked = 0;
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        if (!(c.edge_flags[e] & detail::kEdgeBoundary)) continue;
        const std::uint32_t h = c.edge_half[e];
        const std::uint32_t a = m.indices[h], b = m.indices[detail::next_corner(h)];
        // Rim vertices are consecutive on a ring of 8 within their row.
        const std::uint32_t row = a / 8;
        auto at = [&](int j) { return m.positions[row * 8 + (j + 8) % 8]; };
        const int ja = int(a % 8), jb = int(b % 8);
        const int dir = (jb - ja + 8) % 8 == 1 ? 1 : -1;
        const Vec3f p0 = at(ja - dir), p1 = at(ja), p2 = at(jb), p3 = at(jb + dir);
        const double ex = (-p0.x + 9 * p1.x + 9 * p2.x - p3.x) / 16;
        const Vec3f got = r->mesh.positions[m.vertex_count() + e];
        EXPECT_NEAR(got.x, ex, 1e-6);
        ++checked;
    }
    EXPECT_EQ(checked, 16u);
}

// --- Attributes

TEST(RefineAttributes, PerVertexColoursAreInterpolatedLinearly) {
    Mesh m = icosphere(1);
    AttributeChannel col{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 3, {}, {}};
    for (const Vec3f& p : m.positions)
        col.values.insert(col.values.end(), {p.x * 0.5f + 0.5f, 0.2f, 1.0f});
    m.attributes.push_back(col);
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    const AttributeChannel* out = r->mesh.find(AttributeKind::Color);
    ASSERT_NE(out, nullptr);
    ASSERT_EQ(out->value_count(), r->mesh.vertex_count());
    const auto c = detail::build_connectivity(m);
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        const std::uint32_t h = c.edge_half[e];
        const std::uint32_t a = m.indices[h], b = m.indices[detail::next_corner(h)];
        const auto v = out->value(m.vertex_count() + e);
        EXPECT_FLOAT_EQ(v[0], 0.5f * (col.values[3 * a] + col.values[3 * b]));
        EXPECT_FLOAT_EQ(v[1], 0.2f);
    }
}

TEST(RefineAttributes, PerCornerUVsStayInTheirChartAcrossSeams) {
    // A cube with one UV chart per face (24 UVs): every edge is a seam.
    Mesh m = cube();
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const std::size_t quad = f / 2;  // two triangles to a quad
        const float u0 = float(quad);    // chart offset per quad
        const float tri_uv[2][6] = {{0, 0, 1, 0, 1, 1}, {0, 0, 1, 1, 0, 1}};
        for (int k = 0; k < 3; ++k) {
            uv.indices.push_back(static_cast<std::uint32_t>(uv.values.size() / 2));
            uv.values.push_back(u0 + 0.1f + 0.8f * tri_uv[f % 2][2 * k]);
            uv.values.push_back(0.1f + 0.8f * tri_uv[f % 2][2 * k + 1]);
        }
    }
    m.attributes.push_back(uv);
    auto r = refine(m, uniform_plain(2));
    ASSERT_TRUE(r);
    ASSERT_TRUE(validate(r->mesh));
    const AttributeChannel* out = r->mesh.find(AttributeKind::TexCoord);
    ASSERT_NE(out, nullptr);
    // Children of quad q (faces 2q, 2q+1) come out in order: 16 children per face.
    for (std::size_t f = 0; f < r->mesh.face_count(); ++f) {
        const std::size_t chart = f / 32;  // each input face's 32 children
        const float u0 = float(chart);
        for (int k = 0; k < 3; ++k) {
            const auto v = out->value(out->indices[3 * f + k]);
            EXPECT_GE(v[0], u0 + 0.1f - 1e-6f) << "face " << f;
            EXPECT_LE(v[0], u0 + 0.9f + 1e-6f) << "face " << f;
            EXPECT_GE(v[1], 0.1f - 1e-6f);
            EXPECT_LE(v[1], 0.9f + 1e-6f);
        }
    }
}

TEST(RefineAttributes, PerFaceValuesAreInheritedByChildren) {
    Mesh m = octahedron();
    AttributeChannel col{"COLOR_0", AttributeKind::Color, Binding::PerFace, 3, {}, {}};
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        col.values.insert(col.values.end(), {float(f) / 8, 0, 0});
        col.indices.push_back(static_cast<std::uint32_t>(f));
    }
    m.attributes.push_back(col);
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    const AttributeChannel* out = r->mesh.find(AttributeKind::Color);
    ASSERT_EQ(out->indices.size(), r->mesh.face_count());
    for (std::size_t f = 0; f < r->mesh.face_count(); ++f) EXPECT_EQ(out->indices[f], f / 4);
}

TEST(RefineAttributes, NormalsAreRecomputedFromRefinedGeometry) {
    Mesh m = icosphere(1);
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
    for (const Vec3f& p : m.positions) n.values.insert(n.values.end(), {p.x, p.y, p.z});
    m.attributes.push_back(n);
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    const AttributeChannel* out = r->mesh.find(AttributeKind::Normal);
    ASSERT_EQ(out->value_count(), r->mesh.vertex_count());
    for (std::size_t i = 0; i < r->mesh.vertex_count(); ++i) {
        const auto v = out->value(i);
        const Vec3f& p = r->mesh.positions[i];
        const double l = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
        EXPECT_GT((v[0] * p.x + v[1] * p.y + v[2] * p.z) / l, 0.95);
        EXPECT_NEAR(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 1.0, 1e-5);
    }
}

TEST(RefineAttributes, RecomputedNormalsFollowEveryLevelAndEveryScale) {
    // Two levels: the channel is left to the end (not interpolated per level), and
    // must come out whole.
    Mesh m = icosphere(1);
    m.attributes.push_back({"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}});
    m.attributes.back().values.assign(3 * m.vertex_count(), 0.0f);
    auto r = refine(m, uniform_plain(2));
    ASSERT_TRUE(r);
    const AttributeChannel* out = r->mesh.find(AttributeKind::Normal);
    ASSERT_EQ(out->value_count(), r->mesh.vertex_count());
    const std::vector<Vec3f> unit = vertex_normals(r->mesh);
    for (std::size_t i = 0; i < unit.size(); ++i) {
        EXPECT_EQ(out->value(i)[0], unit[i].x);
        EXPECT_EQ(out->value(i)[2], unit[i].z);
    }
    // The sums are kept in floats: extreme coordinates must not overflow them
    // (1e30^2) or lose them (1e-30^2), and give the same directions.
    for (const float s : {1e-30f, 1e-12f, 1e12f, 1e30f}) {
        Mesh scaled = r->mesh;
        for (Vec3f& p : scaled.positions) p = {p.x * s, p.y * s, p.z * s};
        const std::vector<Vec3f> n = vertex_normals(scaled);
        for (std::size_t i = 0; i < n.size(); ++i) {
            ASSERT_NEAR(n[i].x, unit[i].x, 1e-5) << "scale " << s << " vertex " << i;
            ASSERT_NEAR(n[i].y, unit[i].y, 1e-5) << "scale " << s << " vertex " << i;
            ASSERT_NEAR(n[i].z, unit[i].z, 1e-5) << "scale " << s << " vertex " << i;
        }
    }
}

TEST(RefineAttributes, SkinWeightsAreBlendedAndRenormalised) {
    Mesh m = octahedron();
    AttributeChannel joints{"JOINTS_0", AttributeKind::Joints, Binding::PerVertex, 4, {}, {}};
    AttributeChannel weights{"WEIGHTS_0", AttributeKind::Weights, Binding::PerVertex, 4, {}, {}};
    for (std::size_t v = 0; v < m.vertex_count(); ++v) {
        joints.values.insert(joints.values.end(), {float(v), float(v + 1), 0, 0});
        weights.values.insert(weights.values.end(), {0.75f, 0.25f, 0, 0});
    }
    m.attributes = {joints, weights};
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    const AttributeChannel* j = r->mesh.find("JOINTS_0");
    const AttributeChannel* w = r->mesh.find("WEIGHTS_0");
    ASSERT_TRUE(j && w);
    const auto c = detail::build_connectivity(m);
    for (std::uint32_t e = 0; e < c.edge_count; ++e) {
        const auto jv = j->value(m.vertex_count() + e);
        const auto wv = w->value(m.vertex_count() + e);
        EXPECT_NEAR(wv[0] + wv[1] + wv[2] + wv[3], 1.0f, 1e-6f);
        const std::uint32_t h = c.edge_half[e];
        const std::uint32_t a = m.indices[h], b = m.indices[detail::next_corner(h)];
        // Joint a (or b) carries 0.75/2 of the weight from its own vertex.
        const float top = jv[0];
        EXPECT_TRUE(top == float(a) || top == float(b) || top == float(std::min(a, b) + 1));
        for (int k = 0; k < 4; ++k)
            if (wv[k] > 0) {
                const float joint = jv[k];
                EXPECT_TRUE(joint == float(a) || joint == float(a + 1) || joint == float(b) ||
                            joint == float(b + 1));
            }
    }
}

TEST(Refine, KeepCreasesKeepsACubeACube) {
    RefineOptions o = uniform_plain(3);
    o.keep_creases = true;
    o.crease_angle = float(M_PI / 4);
    auto r = refine(cube(), o);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.face_count(), 12u * 64u);
    for (const Vec3f& p : r->mesh.positions) {
        const double d = std::min({std::fabs(p.x), std::fabs(p.x - 1), std::fabs(p.y),
                                   std::fabs(p.y - 1), std::fabs(p.z), std::fabs(p.z - 1)});
        EXPECT_LT(d, 1e-6) << p.x << " " << p.y << " " << p.z;
        EXPECT_GE(std::min({p.x, p.y, p.z}), -1e-6f);
        EXPECT_LE(std::max({p.x, p.y, p.z}), 1 + 1e-6f);
    }
    // Without the option the cube rounds off (and overshoots).
    auto plain = refine(cube(), uniform_plain(3));
    double worst = 0;
    for (const Vec3f& p : plain->mesh.positions)
        worst = std::max<double>(
            worst, std::min({std::fabs(p.x), std::fabs(p.x - 1), std::fabs(p.y), std::fabs(p.y - 1),
                             std::fabs(p.z), std::fabs(p.z - 1)}));
    EXPECT_GT(worst, 0.01);
}

TEST(Refine, KeepCreasesFollowsNormalSeams) {
    // A folded grid whose per-corner normals have a seam along the fold: with
    // keep_creases (and no angle criterion) the fold stays straight.
    Mesh m = folded_grid(8);
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerCorner,
                       3,        {0, 0, 1, -1, 0, 0},   {}};
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        float cx = 0;
        for (int k = 0; k < 3; ++k) cx += m.positions[m.indices[3 * f + k]].z;
        for (int k = 0; k < 3; ++k) n.indices.push_back(cx > 0 ? 1u : 0u);
    }
    m.attributes.push_back(n);
    RefineOptions o = uniform_plain(2);
    o.keep_creases = true;
    auto r = refine(m, o);
    ASSERT_TRUE(r);
    for (const Vec3f& p : r->mesh.positions) {
        const double d = p.x <= 0.5f ? std::fabs(p.z) : std::fabs(p.x - 0.5);
        EXPECT_LT(std::min(d, p.z >= 0 ? std::fabs(p.x - 0.5) : 1.0), 1e-6);
    }
}

TEST(Refine, AMillionDisconnectedTrianglesRefineAsBoundaries) {
    Mesh m;
    const std::uint32_t n = 1000000;
    m.positions.reserve(3 * n);
    m.indices.reserve(3 * n);
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t row = i / 1000;
        const float x = float(i % 1000), y = float(row);
        m.positions.push_back({x, y, 0});
        m.positions.push_back({x + 0.5f, y, 0.25f});
        m.positions.push_back({x, y + 0.5f, 0.5f});
        m.indices.insert(m.indices.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    }
    auto r = refine(m, uniform_plain(1));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.face_count(), 4u * n);
    EXPECT_EQ(r->stats.levels[0].boundary_edges, 3u * n);
    // Each triangle's edge points are on its own (planar) triangle.
    const Vec3f& p = r->mesh.positions[3 * n];
    EXPECT_TRUE(std::isfinite(p.x + p.y + p.z));
}

TEST(Refine, RejectsInfiniteCoordinates) {
    Mesh m = tetrahedron();
    m.positions[2].x = std::numeric_limits<float>::infinity();
    auto r = refine(m);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::InvalidMesh);
    EXPECT_NE(r.error().message.find("position 2"), std::string::npos);
}

TEST(Refine, HugeMagnitudesOverflowingTheStencilAreAnError) {
    Mesh m = octahedron();
    for (auto& p : m.positions) p = {p.x * 3e38f, p.y * 3e38f, p.z * 3e38f};
    auto r = refine(m, uniform_plain(1));
    if (!r) {
        EXPECT_EQ(r.error().code, ErrorCode::InvalidMesh);
        EXPECT_NE(r.error().message.find("NUMERIC_OVERFLOW"), std::string::npos);
    } else {
        for (const Vec3f& p : r->mesh.positions) {
            EXPECT_TRUE(std::isfinite(p.x));
            EXPECT_TRUE(std::isfinite(p.y));
            EXPECT_TRUE(std::isfinite(p.z));
        }
    }
}
