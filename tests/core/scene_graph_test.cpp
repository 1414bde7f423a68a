// SPDX-License-Identifier: Apache-2.0
// The one scene-graph home (src/core/scene_graph, flatten in scene.h, core/math.h):
// mirroring, shapes no node reaches, cycles and DEF/USE doubling chains, each run
// through flatten and compare, and the file-level mirror case (issue 23).
#include "core/scene_graph.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/math.h"
#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/meshpost.h"

namespace meshpost::test {
namespace {

// A tetrahedron at x = -2 and its mirror image (scale -1 1 1) at x = +2, both the
// same shape, as fixtures/wrl/mirror.wrl.
Scene mirror_scene() {
    Scene s;
    Shape shape;
    shape.mesh = tetrahedron();
    s.shapes.push_back(shape);
    Node left, right;
    left.transform.translation = {-2, 0, 0};
    left.shapes = {0};
    right.transform.translation = {2, 0, 0};
    right.transform.scale = {-1, 1, 1};
    right.shapes = {0};
    s.nodes = {left, right};
    s.roots = {0, 1};
    return s;
}

// The faces of `m` whose first vertex has x < 0 (left copy) or > 0 (right copy).
Mesh half(const Mesh& m, bool right) {
    Mesh out;
    out.positions = m.positions;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto [a, b, c] = m.face(f);
        if ((m.positions[a].x > 0) == right) out.indices.insert(out.indices.end(), {a, b, c});
    }
    return out;
}

TEST(SceneGraph, FlattenKeepsAMirroredCopyOutward) {
    const double volume = signed_volume(tetrahedron());
    ASSERT_GT(volume, 0);
    const Mesh flat = flatten(mirror_scene()).value();
    ASSERT_EQ(flat.face_count(), 8u);
    EXPECT_NEAR(signed_volume(half(flat, false)), volume, 1e-6);
    EXPECT_NEAR(signed_volume(half(flat, true)), volume, 1e-6);
}

TEST(SceneGraph, FlattenTurnsNormalsAndCornerValuesWithTheWinding) {
    Scene s = mirror_scene();
    Mesh& m = s.shapes[0].mesh;
    // Outward per-vertex normals (from the centroid) and a per-corner channel that
    // numbers the corners, to see that it follows the reversed winding.
    AttributeChannel normals;
    normals.name = "normal";
    normals.kind = AttributeKind::Normal;
    Vec3f centroid{0, 0, 0};
    for (const Vec3f& p : m.positions)
        centroid = {centroid.x + p.x / 4, centroid.y + p.y / 4, centroid.z + p.z / 4};
    for (const Vec3f& p : m.positions) {
        const detail::Vec3d n = detail::normalized(detail::to_d(p) - detail::to_d(centroid));
        normals.values.insert(normals.values.end(), {float(n.x), float(n.y), float(n.z)});
    }
    AttributeChannel corner;
    corner.name = "corner";
    corner.binding = Binding::PerCorner;
    corner.components = 1;
    for (std::uint32_t c = 0; c < m.indices.size(); ++c) {
        corner.values.push_back(float(c));
        corner.indices.push_back(c);
    }
    m.attributes = {normals, corner};
    Diagnostics losses;
    const Mesh flat = flatten(s, {}, &losses).value();
    const AttributeChannel* fn = flat.find(std::string_view("normal"));
    const AttributeChannel* fc = flat.find(std::string_view("corner"));
    ASSERT_TRUE(fn && fc);
    for (std::size_t c = 0; c < flat.indices.size(); ++c) {
        const std::uint32_t v = flat.indices[c];
        const std::uint32_t nv = fn->indices[c];
        const Vec3f p = flat.positions[v];
        const double cx = p.x > 0 ? 2 - centroid.x : -2 + centroid.x;
        const double outward = (p.x - cx) * fn->values[3 * nv] +
                               (p.y - centroid.y) * fn->values[3 * nv + 1] +
                               (p.z - centroid.z) * fn->values[3 * nv + 2];
        EXPECT_GT(outward, 0) << "corner " << c;
        // The corner value names the source corner; it must use the same vertex.
        const auto src = static_cast<std::size_t>(fc->values[fc->indices[c]]);
        EXPECT_EQ(v % 4, m.indices[src]) << "corner " << c;
    }
}

TEST(SceneGraph, CompareOfAFlattenedMirrorIsZeroDegrees) {
    const Scene s = mirror_scene();
    const Scene flat = Scene::from_mesh(flatten(s).value());
    const QualityReport r = compare(s, flat).value();
    EXPECT_NEAR(r.normal_mean_deg, 0, 1e-6);
    EXPECT_NEAR(r.hausdorff, 0, 1e-6);
}

TEST(SceneGraph, MirrorFixtureConvertsToObjAndComparesAtZeroDegrees) {
    const fs::path in = fs::path(MESHPOST_FIXTURES_DIR) / "wrl" / "mirror.wrl";
    const TempDir dir;
    const fs::path out = dir.path / "m.obj";
    const Decoded a = read_scene(in).value();
    ASSERT_TRUE(write_scene(a.scene, out).has_value());
    const Decoded b = read_scene(out).value();
    const QualityReport r = compare(a.scene, b.scene).value();
    EXPECT_NEAR(r.normal_mean_deg, 0, 1e-6);
    EXPECT_NEAR(r.normal_max_deg, 0, 1e-6);
    EXPECT_NEAR(r.hausdorff, 0, 1e-6);
}

TEST(SceneGraph, UnplacedShapesArePlacedOnceAtTheIdentity) {
    Scene s = mirror_scene();
    Shape loose;
    loose.mesh = octahedron();
    s.shapes.push_back(loose);
    EXPECT_EQ(detail::unplaced_shapes(s), std::vector<std::uint32_t>{1});
    Diagnostics notes;
    const Mesh flat = flatten(s, {}, &notes).value();
    EXPECT_EQ(flat.face_count(), 8u + octahedron().face_count());
    bool noted = false;
    for (const Diagnostic& d : notes)
        noted = noted || (d.kind == Diagnostic::Kind::Note &&
                          d.message.find("no node reaches") != std::string::npos);
    EXPECT_TRUE(noted);
    EXPECT_EQ(detail::count_instances(s).faces, 8u + octahedron().face_count());
    // Both writers follow the same policy: the shape is there once after a round trip.
    const TempDir dir;
    for (const char* ext : {"wrl", "glb", "obj"}) {
        const fs::path out = dir.path / (std::string("u.") + ext);
        ASSERT_TRUE(write_scene(s, out).has_value()) << ext;
        const Scene read = read_scene(out).value().scene;
        const Mesh back = flatten(read).value();
        EXPECT_EQ(back.face_count(), flat.face_count()) << ext;
        // And compare (scene against scene) places it the same way: a lossless trip.
        const QualityReport r = compare(s, read).value();
        EXPECT_NEAR(r.hausdorff, 0, 1e-6) << ext;
        EXPECT_NEAR(r.normal_max_deg, 0, 1e-6) << ext;
    }
}

TEST(SceneGraph, RejectsACycleEverywhere) {
    Scene s = mirror_scene();
    s.nodes[0].children = {1};
    s.nodes[1].children = {0};
    const Status graph = detail::check_graph(s);
    ASSERT_FALSE(graph);
    EXPECT_EQ(graph.error().code, ErrorCode::InvalidMesh);
    EXPECT_NE(graph.error().message.find("cycle"), std::string::npos);
    EXPECT_FALSE(flatten(s));
    EXPECT_FALSE(compare(s, mirror_scene()));
    const TempDir dir;
    for (const char* ext : {"wrl", "glb", "obj"}) {
        const fs::path out = dir.path / (std::string("c.") + ext);
        const auto w = write_scene(s, out);
        ASSERT_FALSE(w) << ext;
        EXPECT_EQ(w.error().code, ErrorCode::InvalidMesh) << ext;
        EXPECT_FALSE(fs::exists(out)) << ext;
    }
}

TEST(SceneGraph, RejectsIndicesPastTheirArrays) {
    Scene s = mirror_scene();
    s.roots.push_back(7);
    EXPECT_FALSE(detail::check_graph(s));
    s = mirror_scene();
    s.nodes[0].children = {9};
    EXPECT_FALSE(detail::check_graph(s));
    s = mirror_scene();
    s.nodes[1].shapes = {3};
    EXPECT_FALSE(detail::check_graph(s));
    EXPECT_FALSE(flatten(s));
}

TEST(SceneGraph, DefUseDoublingChainIsCountedNotWalked) {
    // Node k has node k+1 as both of its children: 2^40 instances of one triangle.
    Scene s;
    Shape shape;
    shape.mesh = tetrahedron();
    s.shapes.push_back(shape);
    constexpr std::uint32_t kDepth = 40;
    for (std::uint32_t k = 0; k < kDepth; ++k) {
        Node n;
        if (k + 1 < kDepth)
            n.children = {k + 1, k + 1};
        else
            n.shapes = {0};
        s.nodes.push_back(n);
    }
    s.roots = {0};
    ASSERT_TRUE(detail::check_graph(s));
    EXPECT_FALSE(detail::is_forest(s));
    EXPECT_GT(detail::count_instances(s).faces, detail::kMaxFlattenedFaces);
    const auto flat = flatten(s);
    ASSERT_FALSE(flat);
    EXPECT_EQ(flat.error().code, ErrorCode::LimitExceeded);
    EXPECT_FALSE(compare(s, s));
}

TEST(SceneGraph, ToForestCopiesSharedNodesInPreOrder) {
    // 0 -> {1, 2}, 1 -> {3}, 2 -> {3}: node 3 is shared.
    Scene s;
    s.nodes.resize(4);
    for (std::uint32_t i = 0; i < 4; ++i) s.nodes[i].name = std::to_string(i);
    s.nodes[0].children = {1, 2};
    s.nodes[1].children = {3};
    s.nodes[2].children = {3};
    s.roots = {0};
    EXPECT_FALSE(detail::is_forest(s));
    const Scene f = detail::to_forest(s);
    EXPECT_TRUE(detail::is_forest(f));
    std::vector<std::string> names;
    for (const Node& n : f.nodes) names.push_back(n.name);
    EXPECT_EQ(names, (std::vector<std::string>{"0", "1", "3", "2", "3"}));
    EXPECT_EQ(f.nodes[0].children, (std::vector<std::uint32_t>{1, 3}));
    EXPECT_EQ(f.nodes[3].children, (std::vector<std::uint32_t>{4}));
}

TEST(CoreMath, MatricesAndQuaternions) {
    using namespace detail;
    Transform t;
    t.translation = {1, 2, 3};
    t.scale = {-1, 2, 1};
    const Mat4 m = t.to_matrix();
    EXPECT_EQ(mul(kIdentity4, m), m);
    EXPECT_LT(det3(m), 0);
    const Vec3d p = apply_point(m, {1, 1, 1});
    EXPECT_DOUBLE_EQ(p.x, 0);
    EXPECT_DOUBLE_EQ(p.y, 4);
    EXPECT_DOUBLE_EQ(p.z, 4);
    const auto q = axis_angle_to_quaternion({0, 0, 2, M_PI / 2});
    const auto aa = quaternion_to_axis_angle(q);
    EXPECT_NEAR(aa[2], 1, 1e-12);
    EXPECT_NEAR(aa[3], M_PI / 2, 1e-12);
    EXPECT_EQ(normalized(Vec3d{}).x, 0);
    EXPECT_DOUBLE_EQ(norm(cross({1, 0, 0}, {0, 1, 0})), 1);
}

}  // namespace
}  // namespace meshpost::test
