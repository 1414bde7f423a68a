// SPDX-License-Identifier: Apache-2.0
// The glTF writer's GPU preparation (src/io/gltf/gpu_mesh.cpp) and indexed output
// (issue #21): normals added where a mesh has none, meshoptimizer's cache/fetch order
// that keeps every face, winding and corner value, and equal corners welded.
#include "io/gltf/gpu_mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <deque>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <vector>

#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;
using detail::GpuMeshOptions;
using detail::GpuMeshStats;
using detail::prepare_for_gpu;

namespace {

// Each face as its corners' (position, texcoord) values, rotated so that the smallest
// corner comes first (same triangle, same winding), sorted: equal for two meshes that
// hold the same faces in any order.
using Corner = std::array<float, 5>;
std::vector<std::array<Corner, 3>> face_set(const Mesh& m) {
    const AttributeChannel* uv = m.find("TEXCOORD_0");
    std::vector<std::array<Corner, 3>> faces;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        std::array<Corner, 3> t{};
        for (int k = 0; k < 3; ++k) {
            const Vec3f p = m.positions[m.indices[3 * f + k]];
            const auto u = uv->value(uv->indices[3 * f + k]);
            t[k] = {p.x, p.y, p.z, u[0], u[1]};
        }
        std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
        faces.push_back(t);
    }
    std::sort(faces.begin(), faces.end());
    return faces;
}

// Cache misses per triangle of a 16-entry FIFO (as tools/checks/node/gltf-census.mjs).
double acmr(const Mesh& m) {
    std::deque<std::uint32_t> fifo;
    std::set<std::uint32_t> in;
    std::size_t misses = 0;
    for (const std::uint32_t i : m.indices) {
        if (in.count(i)) continue;
        ++misses;
        fifo.push_back(i);
        in.insert(i);
        if (fifo.size() > 16) {
            in.erase(fifo.front());
            fifo.pop_front();
        }
    }
    return double(misses) / double(m.face_count());
}

Mesh shuffled_sphere() {
    Mesh m = uv_sphere(24, 32);
    m.attributes.erase(m.attributes.begin());  // no NORMAL: the writer must add one
    // Shuffle the faces (with their texcoord corners) so that the input order is bad.
    std::vector<std::size_t> order(m.face_count());
    for (std::size_t f = 0; f < order.size(); ++f) order[f] = f;
    std::mt19937 rng(7);
    std::shuffle(order.begin(), order.end(), rng);
    Mesh s = m;
    AttributeChannel& uv = s.attributes[0];
    for (std::size_t j = 0; j < order.size(); ++j)
        for (int k = 0; k < 3; ++k) {
            s.indices[3 * j + k] = m.indices[3 * order[j] + k];
            uv.indices[3 * j + k] = m.attributes[0].indices[3 * order[j] + k];
        }
    return s;
}

}  // namespace

TEST(GpuMesh, ReorderKeepsEveryFaceWindingAndCornerValueAndCutsCacheMisses) {
    const Mesh in = shuffled_sphere();
    ASSERT_TRUE(validate(in));
    GpuMeshOptions o;
    o.add_normals = false;
    GpuMeshStats st;
    const Mesh out = prepare_for_gpu(in, o, st);
    ASSERT_TRUE(validate(out));
    EXPECT_TRUE(st.reordered);
    EXPECT_FALSE(st.normals_added);
    EXPECT_EQ(out.face_count(), in.face_count());
    EXPECT_EQ(out.vertex_count(), in.vertex_count());
    EXPECT_EQ(face_set(out), face_set(in));
    // Fetch order: vertices numbered in order of first use.
    std::uint32_t next = 0;
    for (const std::uint32_t i : out.indices) {
        ASSERT_LE(i, next);
        if (i == next) ++next;
    }
    EXPECT_LT(acmr(out), 0.8) << "before " << acmr(in);
    EXPECT_GT(acmr(in), 1.5);
}

TEST(GpuMesh, AddsNormalsSplitAtCreasesOnlyWhenThereAreNone) {
    // A cube: 90-degree edges are above the 50-degree feature angle, so every corner
    // takes its own face's normal.
    Mesh cube;
    cube.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                      {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    cube.indices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                    1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
    GpuMeshStats st;
    const Mesh out = prepare_for_gpu(cube, GpuMeshOptions{}, st);
    EXPECT_TRUE(st.normals_added);
    const AttributeChannel* n = out.find(AttributeKind::Normal);
    ASSERT_NE(n, nullptr);
    EXPECT_EQ(n->binding, Binding::PerCorner);
    for (std::size_t f = 0; f < out.face_count(); ++f) {
        const Vec3f a = out.positions[out.indices[3 * f]],
                    b = out.positions[out.indices[3 * f + 1]],
                    c = out.positions[out.indices[3 * f + 2]];
        const Vec3f e1{b.x - a.x, b.y - a.y, b.z - a.z}, e2{c.x - a.x, c.y - a.y, c.z - a.z};
        const Vec3f fn{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z,
                       e1.x * e2.y - e1.y * e2.x};
        for (int k = 0; k < 3; ++k) {
            const auto v = n->value(n->indices[3 * f + k]);
            EXPECT_NEAR(v[0] * fn.x + v[1] * fn.y + v[2] * fn.z, 1.0, 1e-6) << "face " << f;
        }
    }
    // A mesh with normals keeps them as they are.
    Mesh sphere = uv_sphere();
    GpuMeshStats st2;
    const Mesh same = prepare_for_gpu(sphere, GpuMeshOptions{}, st2);
    EXPECT_FALSE(st2.normals_added);
    EXPECT_EQ(same.find(AttributeKind::Normal)->values.size(),
              sphere.find(AttributeKind::Normal)->values.size());
}

TEST(GltfIndexedOutput, EqualCornersShareOneVertexAndNormalsAreWrittenUnlessTurnedOff) {
    // Per-corner texcoords with one value index per corner (as refinement gives), all
    // values equal per vertex: the output must be indexed, one glTF vertex a position.
    Mesh m = uv_sphere();
    m.attributes.erase(m.attributes.begin());
    AttributeChannel& uv = m.attributes[0];
    AttributeChannel soup = uv;
    soup.values.clear();
    soup.indices.clear();
    for (std::size_t c = 0; c < m.indices.size(); ++c) {
        const std::uint32_t v = m.indices[c];
        soup.values.insert(soup.values.end(), {float(v) / 512, 0.5f});
        soup.indices.push_back(static_cast<std::uint32_t>(c));
    }
    uv = soup;
    for (const bool normals : {true, false}) {
        SCOPED_TRACE(normals ? "normals" : "--no-normals");
        WriteOptions wo;
        wo.format = Format::Glb;
        wo.add_normals = normals;
        Diagnostics d;
        auto bytes = encode_scene(Scene::from_mesh(m, "soup"), wo, d);
        ASSERT_TRUE(bytes) << bytes.error().to_string();
        auto back = read_scene(*bytes, "soup.glb");
        ASSERT_TRUE(back) << back.error().to_string();
        ASSERT_EQ(back->scene.shapes.size(), 1u);
        const Mesh& r = back->scene.shapes[0].mesh;
        EXPECT_EQ(r.face_count(), m.face_count());
        EXPECT_EQ(r.find(AttributeKind::Normal) != nullptr, normals);
        // The glTF vertex count: the POSITION accessor's count in the GLB's JSON.
        std::uint32_t json_length = 0;
        std::memcpy(&json_length, bytes->data() + 12, 4);
        const std::string text(bytes->begin() + 20, bytes->begin() + 20 + json_length);
        const auto j = nlohmann::json::parse(text);
        const std::size_t pos = j["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
        // The sphere's poles: texcoords (v/512, 0.5) are per vertex, so one glTF vertex
        // per position (the crease-free sphere's normals are smooth).
        EXPECT_EQ(j["accessors"][pos]["count"].get<std::size_t>(), m.vertex_count());
    }
}
