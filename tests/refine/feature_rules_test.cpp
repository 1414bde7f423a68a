// SPDX-License-Identifier: Apache-2.0
// The default rules (RefineRules::Features, docs/algorithm.md): creases, corners,
// bounded offsets, split normals; each test also shows what the paper's rules do.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "helpers.h"
#include "meshpost/refine.h"

namespace meshpost {
namespace {

using test::cube;
using test::folded_grid;
using test::grid;

// Every edge marked at every level (t > 1), with the given rules.
RefineOptions all_edges(int levels, RefineRules rules = RefineRules::Features) {
    RefineOptions o;
    o.levels = levels;
    o.thresholds = {2.0};
    o.rules = rules;
    return o;
}

double diagonal(const Mesh& m) { return bounds(m.positions).diagonal(); }

// Distance of p from the surface of the unit cube [0,1]^3 (inside or out).
double cube_distance(const Vec3f& p) {
    const double inside = std::min({std::fabs(p.x), std::fabs(p.x - 1), std::fabs(p.y),
                                    std::fabs(p.y - 1), std::fabs(p.z), std::fabs(p.z - 1)});
    const double ox = std::max({0.0, -double(p.x), double(p.x) - 1});
    const double oy = std::max({0.0, -double(p.y), double(p.y) - 1});
    const double oz = std::max({0.0, -double(p.z), double(p.z) - 1});
    const double outside = std::sqrt(ox * ox + oy * oy + oz * oz);
    return outside > 0 ? outside : inside;
}

// Distance from the folded grid's surface: z = 0 for x <= 0.5, x = 0.5 for z >= 0.
double fold_distance(const Vec3f& p) {
    const double d1 = p.x <= 0.5 ? std::fabs(p.z) : std::hypot(p.x - 0.5, p.z);
    const double d2 = p.z >= 0 ? std::fabs(p.x - 0.5) : std::hypot(p.x - 0.5, p.z);
    return std::min(d1, d2);
}

// Point-triangle distance (Ericson, Real-Time Collision Detection 5.1.5).
double point_triangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
    auto sub = [](const Vec3f& u, const Vec3f& v) {
        return std::array<double, 3>{double(u.x) - v.x, double(u.y) - v.y, double(u.z) - v.z};
    };
    auto dot = [](const std::array<double, 3>& u, const std::array<double, 3>& v) {
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    };
    const auto ab = sub(b, a), ac = sub(c, a), ap = sub(p, a);
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    auto at = [&](double v, double w) {
        std::array<double, 3> q{a.x + v * ab[0] + w * ac[0], a.y + v * ab[1] + w * ac[1],
                                a.z + v * ab[2] + w * ac[2]};
        const double dx = p.x - q[0], dy = p.y - q[1], dz = p.z - q[2];
        return std::sqrt(dx * dx + dy * dy + dz * dz);
    };
    if (d1 <= 0 && d2 <= 0) return at(0, 0);
    const auto bp = sub(p, b);
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return at(1, 0);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return at(d1 / (d1 - d3), 0);
    const auto cp = sub(p, c);
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return at(0, 1);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return at(0, d2 / (d2 - d6));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return at(1 - w, w);
    }
    const double denom = 1.0 / (va + vb + vc);
    return at(vb * denom, vc * denom);
}

// The largest distance of a refined vertex from the input's surface.
double max_distance_from(const Mesh& input, const Mesh& refined) {
    double worst = 0;
    for (const Vec3f& p : refined.positions) {
        double best = 1e300;
        for (std::size_t f = 0; f < input.face_count(); ++f)
            best = std::min(best, point_triangle(p, input.positions[input.indices[3 * f]],
                                                 input.positions[input.indices[3 * f + 1]],
                                                 input.positions[input.indices[3 * f + 2]]));
        worst = std::max(worst, best);
    }
    return worst;
}

TEST(FeatureRules, ACubeStaysACubeWithFlatFaces) {
    const Mesh m = cube();
    const double diag = diagonal(m);
    for (const RefineOptions& o : {RefineOptions{}, all_edges(3)}) {
        auto r = refine(m, o);
        ASSERT_TRUE(r);
        double worst = 0;
        for (const Vec3f& p : r->mesh.positions) worst = std::max(worst, cube_distance(p));
        EXPECT_LE(worst, 1e-6 * diag);
    }
    // Every edge marked, 3 levels: every face split 1->4 three times.
    auto r = refine(m, all_edges(3));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.face_count(), 12u * 64u);
    // The paper's rules round it into a pillow.
    auto paper = refine(m, all_edges(3, RefineRules::Paper));
    ASSERT_TRUE(paper);
    double worst = 0;
    for (const Vec3f& p : paper->mesh.positions) worst = std::max(worst, cube_distance(p));
    EXPECT_GT(worst, 0.01 * diag);
}

TEST(FeatureRules, AFoldedGridsCreaseStaysStraight) {
    const Mesh m = folded_grid(8);
    auto r = refine(m, all_edges(2));
    ASSERT_TRUE(r);
    double worst = 0;
    std::size_t on_crease = 0;
    for (const Vec3f& p : r->mesh.positions) {
        worst = std::max(worst, fold_distance(p));
        // Vertices on the crease line (x = 0.5, z = 0) stay on it.
        if (std::fabs(p.x - 0.5) < 1e-6 && std::fabs(p.z) < 1e-6) ++on_crease;
    }
    EXPECT_LE(worst, 1e-6 * diagonal(m));
    EXPECT_EQ(on_crease, 4u * 8 + 1);  // 9 old crease vertices, 8 + 16 new ones
    auto paper = refine(m, all_edges(2, RefineRules::Paper));
    ASSERT_TRUE(paper);
    double paper_worst = 0;
    for (const Vec3f& p : paper->mesh.positions)
        paper_worst = std::max(paper_worst, fold_distance(p));
    EXPECT_GT(paper_worst, 1e-3);
}

TEST(FeatureRules, ANeedleTriangleDoesNotSpike) {
    // An octahedron with one apex pulled 20 units out: its four faces there are
    // needles, whose stencils reach across the whole shape.
    Mesh m = test::octahedron();
    std::size_t far = 0;
    for (std::size_t v = 0; v < m.positions.size(); ++v)
        if (m.positions[v].x > 0.5f) far = v;
    m.positions[far].x = 20;
    const double diag = diagonal(m);
    auto r = refine(m, all_edges(2));
    auto paper = refine(m, all_edges(2, RefineRules::Paper));
    ASSERT_TRUE(r && paper);
    const double ours = max_distance_from(m, r->mesh);
    const double theirs = max_distance_from(m, paper->mesh);
    // Measured: 0.116 against the paper's 0.217 (diagonal 20.9).
    EXPECT_LT(ours, 0.6 * theirs);
    // Every new point lies within one sagitta of its edge's midpoint (at most
    // L/2 * tan(45 deg), L the edge length); in practice much less.
    EXPECT_LT(ours, 0.01 * diag) << theirs / diag;
}

TEST(FeatureRules, ABoundaryHairpinDoesNotOvershoot) {
    // A long thin open strip (one boundary loop turning by 90 degrees twice at each
    // end): the 4-point rule on an end edge reaches the far end and pushes the new
    // point out by 1/8 of the strip's length.
    Mesh m;
    m.positions = {{0, 0, 0}, {5, 0, 0}, {10, 0, 0}, {10, 0.2f, 0}, {5, 0.2f, 0}, {0, 0.2f, 0}};
    m.indices = {0, 1, 4, 0, 4, 5, 1, 2, 3, 1, 3, 4};
    const Bounds in = bounds(m.positions);
    auto grows = [&](const Mesh& out) {
        const Bounds b = bounds(out.positions);
        return std::max({in.min.x - b.min.x, b.max.x - in.max.x, in.min.y - b.min.y,
                         b.max.y - in.max.y, std::fabs(b.min.z), std::fabs(b.max.z)});
    };
    auto r = refine(m, all_edges(2));
    auto paper = refine(m, all_edges(2, RefineRules::Paper));
    ASSERT_TRUE(r && paper);
    EXPECT_LE(grows(r->mesh), 1e-6);
    EXPECT_GT(grows(paper->mesh), 0.1);
}

// A cube with per-corner normals, one value per side (as Box.glb: split normals).
Mesh cube_with_split_normals() {
    Mesh m = cube();
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerCorner, 3, {}, {}};
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const std::array<double, 3> u = test::unit_face_normal(m, f);
        const auto value = std::uint32_t(n.values.size() / 3);
        n.values.insert(n.values.end(), {float(u[0]), float(u[1]), float(u[2])});
        for (int k = 0; k < 3; ++k) n.indices.push_back(value);
    }
    m.attributes.push_back(n);
    return m;
}

TEST(FeatureRules, SplitNormalsStaySplit) {
    const Mesh m = cube_with_split_normals();
    for (const RefineOptions& o : {RefineOptions{}, all_edges(2)}) {
        auto r = refine(m, o);
        ASSERT_TRUE(r);
        const AttributeChannel* n = r->mesh.find(AttributeKind::Normal);
        ASSERT_TRUE(n);
        ASSERT_EQ(n->binding, Binding::PerCorner);
        // Every corner's normal is its face's axis: the cube's edges stay hard.
        for (std::size_t f = 0; f < r->mesh.face_count(); ++f) {
            const Vec3f& a = r->mesh.positions[r->mesh.indices[3 * f]];
            const Vec3f& b = r->mesh.positions[r->mesh.indices[3 * f + 1]];
            const Vec3f& c = r->mesh.positions[r->mesh.indices[3 * f + 2]];
            const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
            const double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
            const double fn[3] = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
            const double l = std::sqrt(fn[0] * fn[0] + fn[1] * fn[1] + fn[2] * fn[2]);
            ASSERT_GT(l, 0);
            for (int k = 0; k < 3; ++k) {
                const float* v = n->values.data() + 3 * std::size_t(n->indices[3 * f + k]);
                const double d = (v[0] * fn[0] + v[1] * fn[1] + v[2] * fn[2]) / l;
                EXPECT_GT(d, 1 - 1e-6) << "face " << f << " corner " << k;
            }
        }
    }
    // The paper's rules recompute smooth normals (crease angle 180 degrees).
    auto paper = refine(m, all_edges(1, RefineRules::Paper));
    ASSERT_TRUE(paper);
    const AttributeChannel* n = paper->mesh.find(AttributeKind::Normal);
    ASSERT_TRUE(n);
    const float* v0 = n->values.data() + 3 * std::size_t(n->indices[0]);
    EXPECT_LT(std::max({std::fabs(v0[0]), std::fabs(v0[1]), std::fabs(v0[2])}), 0.99f);
}

TEST(FeatureRules, FlatnessSummaryCountsWhatLevelOneMarks) {
    // The 10-face open box of the review (a cube without its top), and others.
    Mesh box = cube();
    box.indices.resize(3 * 2);  // keep faces 0, 1 (the bottom) ...
    {
        const Mesh c = cube();
        box.indices.assign(c.indices.begin(), c.indices.begin() + 3 * 2);
        box.indices.insert(box.indices.end(), c.indices.begin() + 3 * 4, c.indices.end());
    }
    ASSERT_EQ(box.face_count(), 10u);
    for (const Mesh& m : {box, cube(), grid(6), folded_grid(8), cube_with_split_normals(),
                          test::bumpy_sphere(2, 5), test::open_cylinder(12, 4)}) {
        for (const RefineRules rules : {RefineRules::Features, RefineRules::Paper})
            for (const double t : {0.75, 0.9, 0.99}) {
                RefineOptions o;
                o.rules = rules;
                o.levels = 1;
                o.dilate = false;
                o.thresholds = {t};
                const FlatnessSummary s = summarize_flatness(m, t, o);
                auto r = refine(m, o);
                ASSERT_TRUE(r);
                EXPECT_EQ(s.rough_edges, r->stats.levels[0].edges_marked);
                EXPECT_EQ(s.edges, r->stats.levels[0].edges);
            }
    }
    // The open box: the 4 rim corners turn by 90 degrees (4 rim edges rough: each
    // rim edge's two ends), the 4 walls meet the bottom and each other at 90 degrees
    // (8 edges): 12 rough edges under the paper's rules (meshpost info said 8, its
    // own copy of the test counting interior edges only).
    RefineOptions paper;
    paper.rules = RefineRules::Paper;
    EXPECT_EQ(summarize_flatness(box, 0.75, paper).rough_edges, 12u);
}

TEST(FeatureRules, PaperRulesAreTheDefaultsOfBefore) {
    // Paper mode ignores every feature option: the same points whatever they are.
    const Mesh m = test::bumpy_sphere(2, 7);
    RefineOptions a;
    a.rules = RefineRules::Paper;
    RefineOptions b = a;
    b.feature_angle = 0.1f;
    b.offset_slack = 0;
    auto ra = refine(m, a), rb = refine(m, b);
    ASSERT_TRUE(ra && rb);
    EXPECT_EQ(ra->mesh.positions.size(), rb->mesh.positions.size());
    EXPECT_TRUE(std::equal(
        ra->mesh.positions.begin(), ra->mesh.positions.end(), rb->mesh.positions.begin(),
        [](const Vec3f& p, const Vec3f& q) { return p.x == q.x && p.y == q.y && p.z == q.z; }));
}

TEST(FeatureRules, SmoothShapesAreStillSmoothed) {
    // The bounds do not stop the butterfly on a smooth, well-shaped mesh: an
    // icosphere's new points lie closer to the sphere than the edge midpoints, as
    // closely as under the paper's rules.
    const Mesh m = test::icosphere(1);
    auto mean_radial_error = [&](const Mesh& out) {
        double sum = 0;
        for (std::size_t v = m.vertex_count(); v < out.vertex_count(); ++v) {
            const Vec3f& p = out.positions[v];
            sum += std::fabs(std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z) -
                             1.0);
        }
        return sum / double(out.vertex_count() - m.vertex_count());
    };
    auto r = refine(m, all_edges(1));
    auto paper = refine(m, all_edges(1, RefineRules::Paper));
    RefineOptions mid = all_edges(1);
    mid.offset_slack = 0;  // every new point at its edge's midpoint
    auto midpoints = refine(m, mid);
    ASSERT_TRUE(r && paper && midpoints);
    EXPECT_LT(mean_radial_error(r->mesh), 0.9 * mean_radial_error(midpoints->mesh));
    EXPECT_NEAR(mean_radial_error(r->mesh), mean_radial_error(paper->mesh), 1e-3);
}

// A shape's creaseAngle (VRML/X3D) is each angle's default; an angle the caller sets
// (the CLI's --feature-angle / --crease-angle) applies to every shape instead.
TEST(FeatureRules, AGivenAngleIsNotReplacedByTheShapesCreaseAngle) {
    Scene scene;
    scene.shapes.push_back({});
    scene.shapes[0].mesh = cube();
    scene.shapes[0].crease_angle = 0.5f;  // about 29 degrees: every cube edge is a crease
    scene.nodes.push_back({});
    scene.nodes[0].shapes = {0};
    scene.roots = {0};
    RefineOptions o;
    o.levels = 1;
    o.dilate = false;
    o.feature_angle = o.crease_angle = 2.1f;  // about 120 degrees: no cube edge is
    const RefineOptions from_shape = options_for_shape(o, scene.shapes[0]);
    EXPECT_EQ(from_shape.feature_angle, 0.5f);
    EXPECT_EQ(from_shape.crease_angle, 0.5f);
    RefineOptions given = o;
    given.feature_angle_from_shape = false;
    given.crease_angle_from_shape = false;
    EXPECT_EQ(options_for_shape(given, scene.shapes[0]).feature_angle, 2.1f);
    EXPECT_EQ(options_for_shape(given, scene.shapes[0]).crease_angle, 2.1f);
    // refine(scene) gives each shape exactly those options: the same mesh as refining the
    // shape's mesh alone with them, and the two differ on the cube.
    for (const RefineOptions& opt : {o, given}) {
        auto whole = refine(scene, opt);
        ASSERT_TRUE(whole) << whole.error().to_string();
        auto alone = refine(scene.shapes[0].mesh, options_for_shape(opt, scene.shapes[0]));
        ASSERT_TRUE(alone) << alone.error().to_string();
        EXPECT_EQ(whole->scene.shapes[0].mesh.positions, alone->mesh.positions);
        EXPECT_EQ(whole->scene.shapes[0].mesh.indices, alone->mesh.indices);
    }
    auto a = refine(scene.shapes[0].mesh, from_shape);
    auto b = refine(scene.shapes[0].mesh, options_for_shape(given, scene.shapes[0]));
    ASSERT_TRUE(a && b);
    EXPECT_NE(a->stats.levels.at(0).edges_marked, b->stats.levels.at(0).edges_marked);
}

}  // namespace
}  // namespace meshpost
