// SPDX-License-Identifier: Apache-2.0
// The position grid of KHR_draco_mesh_compression primitives (issue #21, item 5):
// read into Mesh::quantization as the .drc reader does, so that the refiner's
// decoded-error bound (--error-slack) and --restore know the step; and kept by
// flatten() where it still holds.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "helpers.h"
#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"
#include "meshpost/scene.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;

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
    const TempDir tmp;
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

namespace {

// A quad of 4 vertices: positions as SHORT (normalized or not), normals as normalized
// BYTE, texture coordinates as normalized USHORT (KHR_mesh_quantization), or the same
// values dequantized as floats (`as_float`), under a node scale that undoes the
// quantization.
nlohmann::json quantized_quad(bool normalized, bool as_float) {
    const std::int16_t p[12] = {0, 0, 0, 1000, 0, 0, 1000, 1000, 10, 0, 1000, 10};
    const std::int8_t n[12] = {0, 0, 127, 0, 0, 127, 0, -20, 120, 0, -20, 120};
    const std::uint16_t t[8] = {0, 0, 65535, 0, 65535, 65535, 0, 40000};
    std::vector<std::uint8_t> b;
    std::size_t views[4];
    auto add = [&](auto&& fill) {
        while (b.size() % 4 != 0) b.push_back(0);
        const std::size_t at = b.size();
        fill();
        return at;
    };
    auto raw = [&](const void* data, std::size_t size) {
        const auto* c = static_cast<const std::uint8_t*>(data);
        b.insert(b.end(), c, c + size);
    };
    std::vector<float> fp, fn, ft;
    for (const std::int16_t x : p)
        fp.push_back(static_cast<float>(normalized ? std::max(x / 32767.0, -1.0) : x));
    for (const std::int8_t x : n) fn.push_back(static_cast<float>(std::max(x / 127.0, -1.0)));
    for (int v = 0; v < 4; ++v) {  // unit normals in float, as the validator wants them
        const double l =
            std::sqrt(double{fn[3 * v]} * fn[3 * v] + double{fn[3 * v + 1]} * fn[3 * v + 1] +
                      double{fn[3 * v + 2]} * fn[3 * v + 2]);
        for (int c = 0; c < 3; ++c) fn[3 * v + c] = static_cast<float>(fn[3 * v + c] / l);
    }
    for (const std::uint16_t x : t) ft.push_back(static_cast<float>(x / 65535.0));
    views[0] = add([&] { as_float ? raw(fp.data(), 48) : raw(p, 24); });
    views[1] = add([&] { as_float ? raw(fn.data(), 48) : raw(n, 12); });
    views[2] = add([&] { as_float ? raw(ft.data(), 32) : raw(t, 16); });
    const std::uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
    views[3] = add([&] { raw(idx, 12); });
    while (b.size() % 4 != 0) b.push_back(0);
    const std::size_t lens[4] = {as_float ? 48u : 24u, as_float ? 48u : 12u, as_float ? 32u : 16u,
                                 12u};
    nlohmann::json bv = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) bv.push_back(buffer_view(views[i], lens[i]));
    const double s = normalized ? 32767.0 / 1000 : 1.0 / 1000;
    nlohmann::json pos = {{"bufferView", 0}, {"count", 4}, {"type", "VEC3"}};
    nlohmann::json nor = {{"bufferView", 1}, {"count", 4}, {"type", "VEC3"}};
    nlohmann::json tex = {{"bufferView", 2}, {"count", 4}, {"type", "VEC2"}};
    if (as_float) {
        pos["componentType"] = nor["componentType"] = tex["componentType"] = 5126;
        pos["min"] = {fp[0], fp[1], fp[2]};
        pos["max"] = {fp[3], fp[7], fp[8]};
    } else {
        pos["componentType"] = 5122;
        pos["normalized"] = normalized;
        pos["min"] = {0, 0, 0};
        pos["max"] = {1000, 1000, 10};
        nor["componentType"] = 5120;
        nor["normalized"] = true;
        tex["componentType"] = 5123;
        tex["normalized"] = true;
    }
    nlohmann::json j = {{"asset", {{"version", "2.0"}}},
                        {"scene", 0},
                        {"scenes", {{{"nodes", {0}}}}},
                        {"nodes", {{{"mesh", 0}, {"scale", {s, s, s}}}}},
                        {"meshes",
                         {{{"primitives",
                            {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}},
                              {"indices", 3}}}}}}},
                        {"buffers", {embedded_buffer(b)}},
                        {"bufferViews", bv},
                        {"accessors", {pos, nor, tex, accessor(3, 5123, 6, "SCALAR")}}};
    if (!as_float) {
        j["extensionsUsed"] = {"KHR_mesh_quantization"};
        j["extensionsRequired"] = {"KHR_mesh_quantization"};
    }
    return j;
}

}  // namespace

TEST(GltfQuantization, MeshQuantizationIntegerAccessorsReadAsTheirFloatValues) {
    const TempDir tmp;
    for (const bool normalized : {false, true}) {
        SCOPED_TRACE(normalized ? "normalized SHORT positions" : "SHORT positions");
        Scene got[2];
        for (const bool as_float : {false, true}) {
            const fs::path in = tmp.path / (std::string(as_float ? "float" : "quantized") +
                                            (normalized ? "_n" : "") + ".gltf");
            const std::string text = quantized_quad(normalized, as_float).dump();
            write_bytes(in, as_bytes(text));
            auto d = read_scene(in);
            ASSERT_TRUE(d) << d.error().to_string();
            got[as_float] = std::move(d->scene);
        }
        // The integer accessors read as exactly the mesh of their dequantized floats.
        ASSERT_EQ(got[0].shapes.size(), 1u);
        ASSERT_EQ(got[1].shapes.size(), 1u);
        const Mesh& q = got[0].shapes[0].mesh;
        const Mesh& f = got[1].shapes[0].mesh;
        EXPECT_EQ(q.positions, f.positions);
        EXPECT_EQ(q.indices, f.indices);
        ASSERT_EQ(q.attributes.size(), f.attributes.size());
        for (std::size_t a = 0; a < q.attributes.size(); ++a) {
            EXPECT_EQ(q.attributes[a].name, f.attributes[a].name);
            for (std::size_t k = 0; k < q.attributes[a].values.size(); ++k)
                EXPECT_NEAR(q.attributes[a].values[k], f.attributes[a].values[k], 1e-6)
                    << q.attributes[a].name << " " << k;
        }
        EXPECT_EQ(got[0].nodes[0].transform.scale, got[1].nodes[0].transform.scale);
        // The grid: one integer step in the mesh's own coordinates.
        EXPECT_DOUBLE_EQ(q.quantization.step, normalized ? 1.0 / 32767 : 1.0);
        EXPECT_FALSE(f.quantization.is_set());
        // And the output (floats) validates.
        const fs::path out = tmp.path / "out.glb";
        ASSERT_TRUE(write_scene(got[0], out));
        if (node_tools_missing("gltf-validator").empty()) {
            const auto r = run_node("validate-gltf.mjs", quote(out));
            const auto v = nlohmann::json::parse(r.out);
            EXPECT_EQ(v["errors"], 0) << r.out;
        }
    }
}
