// SPDX-License-Identifier: Apache-2.0
// The position grid of KHR_draco_mesh_compression primitives (issue #21, item 5):
// read into Mesh::quantization as the .drc reader does, so that the refiner's
// decoded-error bound (--error-slack) and --restore know the step; and kept by
// flatten() where it still holds.
#include <gtest/gtest.h>

#include <cmath>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/scene.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

// Every coordinate of every vertex is origin + k * step for an integer k (up to the
// float rounding of Draco's own dequantization), and inside origin + [0, range].
void expect_on_grid(const Mesh& m) {
    const Quantization& q = m.quantization;
    ASSERT_TRUE(q.is_set());
    ASSERT_TRUE(q.has_grid);
    for (const Vec3f& p : m.positions) {
        const float c[3] = {p.x, p.y, p.z};
        for (int a = 0; a < 3; ++a) {
            const double k = (c[a] - q.origin[a]) / q.step;
            EXPECT_NEAR(k, std::round(k), 1e-3) << "axis " << a;
            EXPECT_GE(k, -1e-3);
            EXPECT_LE(k * q.step, q.range * (1 + 1e-6) + 1e-9);
        }
    }
}

Scene one_shape(Mesh m) {
    Scene s;
    Shape sh;
    sh.name = "shape";
    sh.mesh = std::move(m);
    s.shapes.push_back(std::move(sh));
    Node n;
    n.name = "node";
    n.shapes = {0};
    s.nodes.push_back(std::move(n));
    s.roots = {0};
    return s;
}

}  // namespace

TEST(GltfQuantization, DracoPrimitivesOfAGltfCarryTheirPositionGrid) {
    TempDir tmp;
    for (const int bits : {8, 11, 14}) {
        SCOPED_TRACE(bits);
        const fs::path out = tmp.path / ("torus" + std::to_string(bits) + ".glb");
        WriteOptions wo;
        wo.draco = true;
        wo.draco_position_bits = bits;
        auto w = write_scene(one_shape(torus(24, 12)), out, wo);
        ASSERT_TRUE(w) << w.error().to_string();
        auto d = read_scene(out);
        ASSERT_TRUE(d) << d.error().to_string();
        ASSERT_EQ(d->scene.shapes.size(), 1u);
        const Mesh& m = d->scene.shapes[0].mesh;
        EXPECT_EQ(m.quantization.bits, bits);
        // Draco quantizes the bounding box: range = its largest side, step = range / (2^b - 1).
        const Bounds b = bounds(m.positions);
        const double side = std::max({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z});
        EXPECT_NEAR(m.quantization.range, side, 1e-5 * side);
        EXPECT_NEAR(m.quantization.step, side / ((1 << bits) - 1), 1e-5 * side / (1 << bits));
        expect_on_grid(m);
    }
    // A plain (not Draco-compressed) glTF has no grid.
    const fs::path plain = tmp.path / "plain.glb";
    ASSERT_TRUE(write_scene(one_shape(torus(24, 12)), plain));
    auto d = read_scene(plain);
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_FALSE(d->scene.shapes[0].mesh.quantization.is_set());
}

TEST(GltfQuantization, BoxDracoGlbHasItsStep) {
    const fs::path box = shared_model("draco-testdata/Box_Draco.glb");
    if (!fs::exists(box)) GTEST_SKIP() << "no " << box << " (../shared/models)";
    auto d = read_scene(box);
    ASSERT_TRUE(d) << d.error().to_string();
    ASSERT_FALSE(d->scene.shapes.empty());
    for (const Shape& s : d->scene.shapes) expect_on_grid(s.mesh);
}

TEST(GltfQuantization, FlattenKeepsTheGridOnlyWhereItHolds) {
    Mesh m = torus(8, 6);
    m.quantization.step = 0.01;
    m.quantization.bits = 8;
    m.quantization.range = 2.55;
    m.quantization.has_grid = true;
    Scene s = one_shape(m);
    // Two instances at the identity: the same grid.
    s.nodes.push_back(s.nodes[0]);
    s.roots = {0, 1};
    auto f = flatten(s);
    ASSERT_TRUE(f) << f.error().to_string();
    EXPECT_EQ(f->quantization.step, 0.01);
    EXPECT_TRUE(f->quantization.has_grid);
    // One scaled by 2 and shifted: the cell size only, and it differs (none).
    s.nodes[1].transform.scale = {2, 2, 2};
    f = flatten(s);
    ASSERT_TRUE(f) << f.error().to_string();
    EXPECT_FALSE(f->quantization.is_set());
    // Both scaled by -2 / 2 (a mirror is still an axis scale) and translated: step 0.02.
    s.nodes[0].transform.scale = {-2, 2, 2};
    s.nodes[1].transform.translation = {1, 0, 0};
    f = flatten(s);
    ASSERT_TRUE(f) << f.error().to_string();
    EXPECT_DOUBLE_EQ(f->quantization.step, 0.02);
    EXPECT_FALSE(f->quantization.has_grid);
    // A rotation: no axis-aligned cells any more.
    s.nodes[0].transform.scale = {1, 1, 1};
    s.nodes[0].transform.rotation = {0, 0, std::sin(0.25), std::cos(0.25)};
    f = flatten(s);
    ASSERT_TRUE(f) << f.error().to_string();
    EXPECT_FALSE(f->quantization.is_set());
}
