// SPDX-License-Identifier: Apache-2.0
// Threads inside a level (RefineOptions::threads): the refined mesh is the same,
// array for array and bit for bit, for any thread count.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "io_helpers.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

// A bumpy open grid of n x n quads (2 n^2 triangles) with per-vertex texture
// coordinates: boundary edges, corners and interior vertices of valence 6.
Mesh bumpy_grid(std::uint32_t n) {
    Mesh m;
    AttributeChannel uv;
    uv.name = "TEXCOORD_0";
    uv.kind = AttributeKind::TexCoord;
    uv.binding = Binding::PerVertex;
    uv.components = 2;
    for (std::uint32_t j = 0; j <= n; ++j)
        for (std::uint32_t i = 0; i <= n; ++i) {
            const float x = float(i) / float(n), y = float(j) / float(n);
            m.positions.push_back({x, y, 0.05f * std::sin(17 * x) * std::cos(13 * y)});
            uv.values.push_back(x);
            uv.values.push_back(y);
        }
    for (std::uint32_t j = 0; j < n; ++j)
        for (std::uint32_t i = 0; i < n; ++i) {
            const std::uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    m.attributes.push_back(std::move(uv));
    return m;
}

template <class V>
bool same_bytes(const V& a, const V& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

void expect_identical(const Refined& a, const Refined& b, unsigned threads) {
    SCOPED_TRACE("threads " + std::to_string(threads));
    EXPECT_TRUE(same_bytes(a.mesh.positions, b.mesh.positions));
    EXPECT_TRUE(same_bytes(a.mesh.indices, b.mesh.indices));
    ASSERT_EQ(a.mesh.attributes.size(), b.mesh.attributes.size());
    for (std::size_t i = 0; i < a.mesh.attributes.size(); ++i) {
        EXPECT_EQ(a.mesh.attributes[i].name, b.mesh.attributes[i].name);
        EXPECT_TRUE(same_bytes(a.mesh.attributes[i].values, b.mesh.attributes[i].values)) << i;
        EXPECT_TRUE(same_bytes(a.mesh.attributes[i].indices, b.mesh.attributes[i].indices)) << i;
    }
    ASSERT_EQ(a.stats.levels.size(), b.stats.levels.size());
    for (std::size_t l = 0; l < a.stats.levels.size(); ++l) {
        const LevelStats &x = a.stats.levels[l], &y = b.stats.levels[l];
        EXPECT_EQ(x.edges, y.edges);
        EXPECT_EQ(x.faces_out, y.faces_out);
        EXPECT_EQ(x.vertices_out, y.vertices_out);
        EXPECT_EQ(x.tension_edges, y.tension_edges);
        EXPECT_EQ(x.fallback_edges, y.fallback_edges);
        EXPECT_EQ(x.bounded_edges, y.bounded_edges);
    }
    ASSERT_EQ(a.stats.diagnostics.size(), b.stats.diagnostics.size());
    for (std::size_t i = 0; i < a.stats.diagnostics.size(); ++i)
        EXPECT_EQ(a.stats.diagnostics[i].message, b.stats.diagnostics[i].message);
}

void expect_thread_independent(const Mesh& m, RefineOptions o) {
    o.threads = 1;
    auto one = refine(m, o);
    ASSERT_TRUE(one) << one.error().message;
    for (const unsigned t : {2u, 3u, 7u}) {
        o.threads = t;
        auto many = refine(m, o);
        ASSERT_TRUE(many) << many.error().message;
        expect_identical(*one, *many, t);
    }
}

RefineOptions uniform(int levels, bool tension) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = true;
    if (!tension) o.tension = Tension::off();
    return o;
}

}  // namespace

// Every table of the connectivity, built on 1 and on 2, 3, 7 threads; the grid has
// boundary edges that only go downwards (numbered after the others).
TEST(RefineThreads, ConnectivityIsIdenticalForAnyThreadCount) {
    Mesh grid = bumpy_grid(300);
    // A hole (two faces gone) and a flipped face: cut edges inside the ranges.
    grid.indices.erase(grid.indices.begin() + 90'000, grid.indices.begin() + 90'006);
    std::swap(grid.indices[200'001], grid.indices[200'002]);
    const detail::Connectivity one = detail::build_connectivity(grid, {}, 1);
    for (const unsigned t : {2u, 3u, 7u}) {
        SCOPED_TRACE("threads " + std::to_string(t));
        const detail::Connectivity c = detail::build_connectivity(grid, {}, t);
        EXPECT_EQ(c.edge_count, one.edge_count);
        EXPECT_TRUE(same_bytes(c.twin, one.twin));
        EXPECT_TRUE(same_bytes(c.across, one.across));
        EXPECT_TRUE(same_bytes(c.edge_of, one.edge_of));
        EXPECT_TRUE(same_bytes(c.edge_half, one.edge_half));
        EXPECT_TRUE(same_bytes(c.edge_flags, one.edge_flags));
        EXPECT_TRUE(same_bytes(c.vertex_kind, one.vertex_kind));
        EXPECT_TRUE(same_bytes(c.vertex_out, one.vertex_out));
        EXPECT_TRUE(same_bytes(c.valence, one.valence));
        EXPECT_TRUE(same_bytes(c.boundary_next, one.boundary_next));
        EXPECT_TRUE(same_bytes(c.boundary_degree, one.boundary_degree));
        EXPECT_EQ(c.boundary_edges, one.boundary_edges);
        EXPECT_EQ(c.nonmanifold_edges, one.nonmanifold_edges);
        EXPECT_EQ(c.nonmanifold_vertices, one.nonmanifold_vertices);
    }
    EXPECT_GT(one.nonmanifold_edges, 0u);
}

// 2 x 200^2 = 80,000 faces: 2 chunks at level 1, all 7 threads at level 2 (320,000).
TEST(RefineThreads, UniformGridIsIdenticalForAnyThreadCount) {
    const Mesh grid = bumpy_grid(200);
    expect_thread_independent(grid, uniform(2, true));
    expect_thread_independent(grid, uniform(1, false));
}

TEST(RefineThreads, AdaptiveGridIsIdenticalForAnyThreadCount) {
    expect_thread_independent(bumpy_grid(200), RefineOptions{});
}

// The bunny (69,451 faces, holes, unreferenced vertices) two uniform levels and
// adaptive: level 2 refines 277,804 faces on 7 threads.
TEST(RefineThreads, BunnyIsIdenticalForAnyThreadCount) {
    const fs::path path = kModels / "common-3d-test-models" / "stanford-bunny.obj";
    MESHPOST_SKIP_WITHOUT(path);
    auto scene = read_scene(path);
    ASSERT_TRUE(scene) << scene.error().message;
    ASSERT_FALSE(scene->scene.shapes.empty());
    const Mesh& bunny = scene->scene.shapes[0].mesh;
    expect_thread_independent(bunny, uniform(2, false));
    expect_thread_independent(bunny, uniform(2, true));
    expect_thread_independent(bunny, RefineOptions{});
}

// A one-shape scene hands its threads to the shape's levels: same result.
TEST(RefineThreads, SceneWithOneShapeIsIdenticalForAnyThreadCount) {
    Scene s;
    Shape shape;
    shape.mesh = bumpy_grid(200);
    s.shapes.push_back(std::move(shape));
    const RefineOptions o = uniform(2, true);
    auto one = refine(s, o, 1);
    ASSERT_TRUE(one);
    for (const unsigned t : {2u, 7u}) {
        auto many = refine(s, o, t);
        ASSERT_TRUE(many);
        EXPECT_TRUE(
            same_bytes(one->scene.shapes[0].mesh.positions, many->scene.shapes[0].mesh.positions));
        EXPECT_TRUE(
            same_bytes(one->scene.shapes[0].mesh.indices, many->scene.shapes[0].mesh.indices));
    }
}
