// build_connectivity() takes a per-vertex path for meshes without degenerate faces,
// creases or high-degree vertices; it must give exactly what the general path
// (each edge searched from both endpoints' lists) gives, field by field, edge ids
// and their order included, on regular, open, non-manifold and random meshes.
#include "refine/connectivity.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "helpers.h"
#include "meshpost/io.h"

namespace meshpost {
namespace {

using detail::build_connectivity;
using detail::build_connectivity_general;

void expect_same(const Mesh& m, const std::string& what) {
    SCOPED_TRACE(what);
    const detail::Connectivity a = build_connectivity(m), b = build_connectivity_general(m);
    EXPECT_EQ(a.vertex_count, b.vertex_count);
    EXPECT_EQ(a.face_count, b.face_count);
    ASSERT_EQ(a.edge_count, b.edge_count);
    EXPECT_EQ(a.twin, b.twin);
    EXPECT_EQ(a.across, b.across);
    EXPECT_EQ(a.edge_of, b.edge_of);
    EXPECT_EQ(a.edge_half, b.edge_half);
    EXPECT_EQ(a.edge_flags, b.edge_flags);
    EXPECT_EQ(a.vertex_kind, b.vertex_kind);
    EXPECT_EQ(a.vertex_out, b.vertex_out);
    EXPECT_EQ(a.valence, b.valence);
    EXPECT_EQ(a.boundary_next, b.boundary_next);
    EXPECT_EQ(a.boundary_degree, b.boundary_degree);
    EXPECT_EQ(a.boundary_edges, b.boundary_edges);
    EXPECT_EQ(a.nonmanifold_edges, b.nonmanifold_edges);
    EXPECT_EQ(a.nonmanifold_vertices, b.nonmanifold_vertices);
}

Mesh from(std::vector<std::uint32_t> indices) {
    Mesh m;
    std::uint32_t n = 0;
    for (std::uint32_t i : indices) n = std::max(n, i + 1);
    for (std::uint32_t i = 0; i < n; ++i) m.positions.push_back({float(i), float(i * i % 7), 0});
    m.indices = std::move(indices);
    return m;
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnTestShapes) {
    expect_same(test::tetrahedron(), "tetrahedron");
    expect_same(test::octahedron(), "octahedron");
    expect_same(test::icosphere(3), "icosphere");
    expect_same(test::torus(12, 9), "torus");
    expect_same(test::cube(), "cube");
    expect_same(test::open_cylinder(10, 4), "open cylinder");
    expect_same(test::grid(7), "grid");
    expect_same(test::folded_grid(6), "folded grid");
    for (int k : {3, 4, 5, 7, 8, 12, 40}) expect_same(test::bipyramid(k), "bipyramid");
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnNonManifoldMeshes) {
    // Three faces on edge (0, 1); two faces of opposite orientation; a bowtie
    // vertex (two fans at 0); a duplicated face; an isolated vertex (5 of 0..5).
    expect_same(from({0, 1, 2, 1, 0, 3, 0, 1, 4}), "fin");
    expect_same(from({0, 1, 2, 0, 1, 3}), "flipped");
    expect_same(from({0, 1, 2, 0, 3, 4}), "bowtie");
    expect_same(from({0, 1, 2, 0, 1, 2, 2, 1, 3}), "duplicate face");
    expect_same(from({0, 1, 2, 2, 1, 3, 3, 4, 2}), "with isolated vertex 5");
    // The downward-only edges (all half-edges from the higher vertex) get ids
    // after the others, in half-edge order.
    expect_same(from({3, 2, 0, 4, 1, 0, 2, 1, 4}), "downward edges");
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnRandomTriangleSoups) {
    // Few vertices and many faces: fins, flips, bowties, duplicates everywhere.
    std::mt19937 rng(7);
    for (int round = 0; round < 400; ++round) {
        const std::uint32_t nv = 4 + rng() % 12, nf = 1 + rng() % 30;
        std::vector<std::uint32_t> ix;
        while (ix.size() < 3 * nf) {
            const std::uint32_t a = rng() % nv, b = rng() % nv, c = rng() % nv;
            if (a != b && b != c && c != a) ix.insert(ix.end(), {a, b, c});
        }
        expect_same(from(ix), "soup " + std::to_string(round));
        if (HasFailure()) return;
    }
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnDamagedShapes) {
    // An icosphere with faces removed (holes: boundary vertices, some pinched) or
    // flipped (cut edges around them).
    std::mt19937 rng(11);
    for (int round = 0; round < 40; ++round) {
        Mesh m = test::icosphere(2);
        std::vector<std::uint32_t> ix;
        for (std::size_t f = 0; f < m.face_count(); ++f) {
            const unsigned r = rng() % 10;
            if (r == 0) continue;
            const auto [a, b, c] = m.face(f);
            if (r == 1)
                ix.insert(ix.end(), {a, c, b});
            else
                ix.insert(ix.end(), {a, b, c});
        }
        m.indices = ix;
        expect_same(m, "damaged icosphere " + std::to_string(round));
    }
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnSharedModels) {
    const char* models[] = {"common-3d-test-models/stanford-bunny.obj",
                            "libigl-tutorial-data/3holes.off", "common-3d-test-models/fandisk.obj"};
    int ran = 0;
    for (const char* rel : models) {
        const auto path = test::shared_model(rel);
        if (path.empty()) continue;
        auto d = read_scene(path);
        ASSERT_TRUE(d) << d.error().to_string();
        ASSERT_FALSE(d->scene.shapes.empty());
        expect_same(d->scene.shapes[0].mesh, rel);
        ++ran;
    }
    if (ran == 0) GTEST_SKIP() << "../shared/models is absent: no real meshes to compare";
}

}  // namespace
}  // namespace meshpost
