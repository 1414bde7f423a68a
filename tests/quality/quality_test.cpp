// SPDX-License-Identifier: Apache-2.0
// compare(): surface distances on pairs with known answers.
#include "meshpost/quality.h"

#include <gtest/gtest.h>

#include <cmath>

#include "helpers.h"
#include "meshpost/scene.h"
#include "quality/bvh.h"

namespace meshpost {
namespace {

Mesh scaled(Mesh m, float s) {
    for (auto& p : m.positions) p = {p.x * s, p.y * s, p.z * s};
    return m;
}

Mesh translated(Mesh m, Vec3f t) {
    for (auto& p : m.positions) p = {p.x + t.x, p.y + t.y, p.z + t.z};
    return m;
}

QualityReport must_compare(const Mesh& a, const Mesh& b, QualityOptions o = {}) {
    auto r = compare(a, b, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().to_string());
    return r ? *r : QualityReport{};
}

TEST(QualityBvh, ClosestPointOnTriangleRegions) {
    using detail::Vec3d;
    const Vec3d a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
    auto near = [](Vec3d p, Vec3d q) {
        return std::abs(p.x - q.x) + std::abs(p.y - q.y) + std::abs(p.z - q.z) < 1e-12;
    };
    EXPECT_TRUE(near(detail::closest_point_on_triangle({0.2, 0.2, 3}, a, b, c), {0.2, 0.2, 0}));
    EXPECT_TRUE(near(detail::closest_point_on_triangle({-1, -1, 0}, a, b, c), a));
    EXPECT_TRUE(near(detail::closest_point_on_triangle({2, -1, 0}, a, b, c), b));
    EXPECT_TRUE(near(detail::closest_point_on_triangle({0.5, -1, 1}, a, b, c), {0.5, 0, 0}));
    EXPECT_TRUE(near(detail::closest_point_on_triangle({1, 1, 0}, a, b, c), {0.5, 0.5, 0}));
    // Degenerate triangles fall back to their edges, never NaN.
    EXPECT_TRUE(near(detail::closest_point_on_triangle({0.5, 1, 0}, a, b, b), {0.5, 0, 0}));
    EXPECT_TRUE(near(detail::closest_point_on_triangle({3, 1, 0}, a, a, a), a));
}

TEST(QualityBvh, MatchesBruteForce) {
    const Mesh m = test::bumpy_sphere(3, 7);
    const detail::TriangleBvh bvh(m);
    std::uint64_t s = 12345;
    auto rnd = [&] {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        return double(s >> 11) * 0x1.0p-53 * 4 - 2;
    };
    for (int i = 0; i < 500; ++i) {
        const detail::Vec3d p{rnd(), rnd(), rnd()};
        double best = 1e300;
        for (std::size_t f = 0; f < m.face_count(); ++f) {
            const auto [i0, i1, i2] = m.face(f);
            const auto q = detail::closest_point_on_triangle(p, detail::to_d(m.positions[i0]),
                                                             detail::to_d(m.positions[i1]),
                                                             detail::to_d(m.positions[i2]));
            best = std::min(best, detail::dot(p - q, p - q));
        }
        EXPECT_DOUBLE_EQ(bvh.closest(p).distance2, best);
        EXPECT_DOUBLE_EQ(bvh.closest(p, static_cast<std::uint32_t>(i % m.face_count())).distance2,
                         best);
    }
}

TEST(Quality, DistanceToItselfIsZero) {
    const Mesh m = test::torus(40, 20);
    const QualityReport r = must_compare(m, m);
    EXPECT_LT(r.rel(r.hausdorff), 1e-6);
    EXPECT_LT(r.rel(r.rms), 1e-7);
    EXPECT_LT(r.normal_max_deg, 0.1);
    EXPECT_EQ(r.faces_a, m.face_count());
    EXPECT_EQ(r.vertices_b, m.vertex_count());
    EXPECT_GE(r.a_to_b.area_samples, 200'000u);
    EXPECT_EQ(r.a_to_b.vertex_samples, m.vertex_count());
}

TEST(Quality, ScaledSphereIsOnePercentOfTheRadius) {
    const Mesh a = test::icosphere(4);
    const Mesh b = scaled(a, 1.01f);
    const QualityReport r = must_compare(a, b);
    // Radius 1: every point of b is 0.01 out along the normal of a's facet at the
    // vertices; between vertices the facets differ by at most 1% of their own
    // (sub-unit) distance from the centre.
    EXPECT_NEAR(r.hausdorff, 0.01, 1e-4);
    EXPECT_NEAR(r.a_to_b.max, 0.01, 1e-4);
    EXPECT_GT(r.a_to_b.mean, 0.0095);
    // Same facet directions; samples near an edge may find the neighbouring facet.
    EXPECT_LT(r.normal_mean_deg, 2.0);
    EXPECT_NEAR(r.diagonal, 2 * std::sqrt(3.0), 0.05);
}

TEST(Quality, HausdorffIsSymmetric) {
    const Mesh a = test::bumpy_sphere(3, 1);
    const Mesh b = test::icosphere(2);
    const QualityReport ab = must_compare(a, b);
    const QualityReport ba = must_compare(b, a);
    EXPECT_DOUBLE_EQ(ab.hausdorff, ba.hausdorff);
    EXPECT_DOUBLE_EQ(ab.a_to_b.max, ba.b_to_a.max);
    EXPECT_DOUBLE_EQ(ab.b_to_a.max, ba.a_to_b.max);
    EXPECT_DOUBLE_EQ(ab.rms, ba.rms);
    EXPECT_GT(ab.hausdorff, 0);
}

TEST(Quality, ParallelPlanesAtDistanceD) {
    const Mesh a = test::grid(10);
    const Mesh b = translated(test::grid(7), {0, 0, 0.25f});
    const QualityReport r = must_compare(a, b);
    EXPECT_NEAR(r.hausdorff, 0.25, 1e-6);
    EXPECT_NEAR(r.a_to_b.mean, 0.25, 1e-6);
    EXPECT_NEAR(r.b_to_a.rms, 0.25, 1e-6);
    EXPECT_NEAR(r.normal_max_deg, 0, 1e-3);
    // Shifted sideways as well: points of the overhang measure to the edge.
    const Mesh c = translated(test::grid(4), {0.5f, 0, 0.25f});
    const QualityReport s = must_compare(a, c);
    EXPECT_NEAR(s.b_to_a.max, std::sqrt(0.25 * 0.25 + 0.5 * 0.5), 1e-3);
    EXPECT_NEAR(s.a_to_b.max, std::sqrt(0.25 * 0.25 + 0.5 * 0.5), 1e-3);
}

TEST(Quality, FlippedFacesShowAsNormalDeviation) {
    const Mesh a = test::icosphere(2);
    Mesh b = a;
    for (std::size_t f = 0; f < b.face_count(); ++f)
        std::swap(b.indices[3 * f + 1], b.indices[3 * f + 2]);
    const QualityReport r = must_compare(a, b);
    EXPECT_LT(r.hausdorff, 1e-6);
    EXPECT_NEAR(r.normal_mean_deg, 180, 1);
}

TEST(Quality, DeterministicWhateverTheThreadCount) {
    const Mesh a = test::bumpy_sphere(4, 3);
    const Mesh b = test::icosphere(3);
    const QualityReport r1 = must_compare(a, b, {.samples = 50'000, .threads = 1});
    const QualityReport r4 = must_compare(a, b, {.samples = 50'000, .threads = 4});
    EXPECT_EQ(r1.hausdorff, r4.hausdorff);
    EXPECT_EQ(r1.a_to_b.mean, r4.a_to_b.mean);
    EXPECT_EQ(r1.b_to_a.rms, r4.b_to_a.rms);
    EXPECT_EQ(r1.normal_mean_deg, r4.normal_mean_deg);
    EXPECT_EQ(r1.a_to_b.area_samples, 50'000u);
}

TEST(Quality, RejectsEmptyAndInvalidMeshes) {
    const Mesh good = test::tetrahedron();
    Mesh bad = good;
    bad.indices[0] = 99;
    auto r = compare(good, bad);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidMesh);
    EXPECT_NE(r.error().message.find("mesh B"), std::string::npos);
    auto e = compare(Mesh{}, good);
    ASSERT_FALSE(e.has_value());
    EXPECT_NE(e.error().message.find("mesh A"), std::string::npos);
}

TEST(Quality, SceneAppliesNodeTransforms) {
    const Mesh m = test::icosphere(2);
    const Scene a = Scene::from_mesh(m);
    Scene b = Scene::from_mesh(m);
    b.nodes[b.roots[0]].transform.translation = {0, 0, 0.5};
    const QualityReport r = compare(a, b).value();
    EXPECT_NEAR(r.hausdorff, 0.5, 0.02);
    // Two instances of one shape are both counted.
    Scene c = Scene::from_mesh(m);
    Node extra;
    extra.shapes = {0};
    extra.transform.scale = {2, 2, 2};
    c.nodes.push_back(extra);
    c.roots.push_back(static_cast<std::uint32_t>(c.nodes.size() - 1));
    EXPECT_EQ(flatten(c, {.keep_attributes = false}).value().face_count(), 2 * m.face_count());
}

}  // namespace
}  // namespace meshpost

namespace meshpost {
namespace {

TEST(Quality, LocalSearchFindsTheMaximumBetweenSamples) {
    // A long sliver from x = 0 to 2; B: two small triangles at its ends. The
    // farthest point of A from B is its apex (1, 0.01), 0.9067 from B.
    Mesh a;
    a.positions = {{0, 0, 0}, {2, 0, 0}, {1, 0.01f, 0}};
    a.indices = {0, 1, 2};
    Mesh b;
    b.positions = {{-0.1f, -0.1f, 0}, {0.1f, -0.1f, 0}, {0, 0.1f, 0},
                   {1.9f, -0.1f, 0},  {2.1f, -0.1f, 0}, {2, 0.1f, 0}};
    b.indices = {0, 1, 2, 3, 4, 5};
    // Seven samples: far too few to land on the middle by chance.
    const QualityReport r =
        compare(a, b, {.samples = 7, .sample_vertices = false, .sample_edges = false}).value();
    EXPECT_NEAR(r.a_to_b.max, std::sqrt(0.81 + 0.0121), 1e-3);  // apex (1, 0.01) to (0.1, -0.1)
    EXPECT_GE(r.a_to_b.max_refinement, 0.0);
}

}  // namespace
}  // namespace meshpost
