// SPDX-License-Identifier: Apache-2.0
// build_connectivity() takes a per-vertex path for meshes without degenerate faces,
// creases or high-degree vertices; it must give exactly what the general path
// (each edge searched from both endpoints' lists) gives, field by field, edge ids
// and their order included, on regular, open, non-manifold and random meshes.
#include "refine/connectivity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>

#include "helpers.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

namespace meshpost {
namespace {

using detail::build_connectivity;
using detail::build_connectivity_general;

void expect_equal(const detail::Connectivity& a, const detail::Connectivity& b) {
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
    EXPECT_EQ(a.degenerate_faces, b.degenerate_faces);
}

void expect_same(const Mesh& m, const std::string& what) {
    SCOPED_TRACE(what);
    expect_equal(build_connectivity(m), build_connectivity_general(m));
}

// One uniform level as refine emits it (the layout derive_uniform_connectivity
// assumes).
Mesh split(const Mesh& m) {
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    o.recompute_normals = false;
    auto r = refine(m, o);
    EXPECT_TRUE(r) << (r ? "" : r.error().to_string());
    return r ? std::move(r->mesh) : Mesh{};
}

// Derives the connectivity of `levels` uniform splits of m in turn, each from the
// last, and checks it against the connectivity built from the split mesh; returns
// whether the derivation applied (a mesh that is not clean is refused).
bool expect_derived(const Mesh& m, const std::string& what, int levels = 2) {
    SCOPED_TRACE(what);
    Mesh parent = m;
    detail::Connectivity pc = build_connectivity(parent);
    for (int level = 1; level <= levels; ++level) {
        Mesh child = split(parent);
        auto packed = detail::PackedParent::pack(parent.indices, pc);
        if (!packed) return false;
        auto derived = detail::derive_uniform_connectivity(*packed, child);
        EXPECT_TRUE(derived);
        if (!derived) return false;
        const detail::Connectivity built = build_connectivity(child);
        SCOPED_TRACE("level " + std::to_string(level));
        expect_equal(*derived, built);
        expect_equal(*derived, build_connectivity_general(child));
        if (::testing::Test::HasFailure()) return true;
        parent = std::move(child);
        pc = std::move(*derived);  // the next level derives from the derived one
    }
    return true;
}

Mesh from(std::vector<std::uint32_t> indices) {
    Mesh m;
    std::uint32_t n = 0;
    for (const std::uint32_t i : indices) n = std::max(n, i + 1);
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
    for (const int k : {3, 4, 5, 7, 8, 12, 40}) expect_same(test::bipyramid(k), "bipyramid");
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

// Calls f on the first shape of each shared model present; returns how many.
int for_each_shared_model(const std::function<void(const Mesh&, const char*)>& f) {
    const char* models[] = {"common-3d-test-models/stanford-bunny.obj",
                            "libigl-tutorial-data/3holes.off", "common-3d-test-models/fandisk.obj"};
    int ran = 0;
    for (const char* rel : models) {
        const auto path = test::shared_model(rel);
        if (path.empty()) continue;
        auto d = read_scene(path);
        EXPECT_TRUE(d) << d.error().to_string();
        if (!d || d->scene.shapes.empty()) {
            ADD_FAILURE() << rel << " gave no shape";
            continue;
        }
        f(d->scene.shapes[0].mesh, rel);
        ++ran;
    }
    return ran;
}

TEST(Connectivity, PerVertexPathEqualsGeneralOnSharedModels) {
    if (for_each_shared_model([](const Mesh& m, const char* rel) { expect_same(m, rel); }) == 0)
        GTEST_SKIP() << "../shared/models is absent: no real meshes to compare";
}

// A uniform level's connectivity is derived from its parent's (levels 2+ of a
// uniform refinement): it must equal what building it from the split mesh gives.
TEST(DerivedConnectivity, EqualsBuiltOnTestShapes) {
    EXPECT_TRUE(expect_derived(test::tetrahedron(), "tetrahedron", 3));
    EXPECT_TRUE(expect_derived(test::octahedron(), "octahedron", 3));
    EXPECT_TRUE(expect_derived(test::icosphere(2), "icosphere"));
    EXPECT_TRUE(expect_derived(test::torus(12, 9), "torus"));
    EXPECT_TRUE(expect_derived(test::cube(), "cube", 3));
    EXPECT_TRUE(expect_derived(test::open_cylinder(10, 4), "open cylinder", 3));
    EXPECT_TRUE(expect_derived(test::grid(7), "grid", 3));
    EXPECT_TRUE(expect_derived(test::folded_grid(6), "folded grid"));
    EXPECT_TRUE(expect_derived(from({0, 1, 2}), "one triangle", 3));
    EXPECT_TRUE(expect_derived(from({0, 1, 2, 2, 1, 3, 3, 4, 2}), "strip and isolated vertex", 3));
    // Vertex numbers that do not follow the faces: edges that only go downwards.
    EXPECT_TRUE(expect_derived(from({3, 2, 1, 3, 1, 0}), "downward edges", 3));
    for (const int k : {3, 4, 5, 7, 8, 12, 40, 70}) {
        // 70: a vertex of degree over 64, whose child is built on the general path.
        EXPECT_TRUE(expect_derived(test::bipyramid(k), "bipyramid " + std::to_string(k)));
    }
}

TEST(DerivedConnectivity, EqualsBuiltOnShuffledAndDamagedShapes) {
    // Vertex and face orders scrambled (edge ids then come from anywhere in the
    // lists), faces removed (holes); the meshes that stay clean are derived.
    std::mt19937 rng(5);
    int derived = 0, refused = 0;
    for (int round = 0; round < 60; ++round) {
        Mesh m = round % 2 ? test::icosphere(1) : test::torus(7, 5);
        std::vector<std::uint32_t> perm(m.vertex_count());
        for (std::uint32_t i = 0; i < perm.size(); ++i) perm[i] = i;
        std::shuffle(perm.begin(), perm.end(), rng);
        std::vector<std::array<std::uint32_t, 3>> faces;
        for (std::size_t f = 0; f < m.face_count(); ++f) {
            if (round >= 20 && rng() % 24 == 0) continue;
            const auto [a, b, c] = m.face(f);
            // Rotate the corners too: which half-edge of a face comes first.
            std::array<std::uint32_t, 3> t{perm[a], perm[b], perm[c]};
            std::rotate(t.begin(), t.begin() + rng() % 3, t.end());
            faces.push_back(t);
        }
        std::shuffle(faces.begin(), faces.end(), rng);
        Mesh s;
        s.positions.resize(m.vertex_count());
        for (std::uint32_t v = 0; v < perm.size(); ++v) s.positions[perm[v]] = m.positions[v];
        for (const auto& t : faces) s.indices.insert(s.indices.end(), t.begin(), t.end());
        if (expect_derived(s, "round " + std::to_string(round)))
            ++derived;
        else
            ++refused;
        if (HasFailure()) return;
    }
    EXPECT_GE(derived, 35);  // 20 whole, and most of the damaged ones
    EXPECT_GT(refused, 0);   // pinched holes (non-manifold vertices) are refused
}

TEST(DerivedConnectivity, RefusesParentsThatAreNotClean) {
    // Non-manifold edge, opposite orientations, bowtie vertex, degenerate face.
    for (const auto& ix : std::vector<std::vector<std::uint32_t>>{{0, 1, 2, 1, 0, 3, 0, 1, 4},
                                                                  {0, 1, 2, 0, 1, 3},
                                                                  {0, 1, 2, 0, 3, 4},
                                                                  {0, 1, 2, 1, 1, 3}})
        EXPECT_FALSE(expect_derived(from(ix), "unclean"));
    // The two-face pillow is manifold, but its split is not: both faces give an
    // inner edge between the same two new vertices.
    const Mesh pillow = from({0, 1, 2, 0, 2, 1});
    EXPECT_EQ(build_connectivity(pillow).nonmanifold_edges, 0u);
    EXPECT_GT(build_connectivity(split(pillow)).nonmanifold_edges, 0u);
    EXPECT_FALSE(expect_derived(pillow, "pillow"));
    // Crease edges (cut on purpose) are refused too.
    const Mesh cube = test::cube();
    const detail::Connectivity creased =
        build_connectivity(cube, [](std::uint32_t, std::uint32_t) { return true; });
    EXPECT_FALSE(detail::PackedParent::pack(cube.indices, creased));
}

TEST(DerivedConnectivity, EqualsBuiltOnSharedModels) {
    if (for_each_shared_model(
            [](const Mesh& m, const char* rel) { EXPECT_TRUE(expect_derived(m, rel, 1)); }) == 0)
        GTEST_SKIP() << "../shared/models is absent: no real meshes to compare";
}

}  // namespace
}  // namespace meshpost

namespace meshpost {
namespace {

// Cutting creases into a connectivity built without them gives what the general
// path builds with them, field by field (refine's feature rules use the cut).
TEST(Connectivity, CutCreasesEqualsBuildingWithThem) {
    const std::vector<std::pair<const char*, Mesh>> shapes = {
        {"cube", test::cube()},
        {"folded grid", test::folded_grid(8)},
        {"bumpy sphere", test::bumpy_sphere(2, 3)},
        {"torus", test::torus(12, 8)},
        {"open cylinder", test::open_cylinder(12, 4)},
        {"bipyramid", test::bipyramid(9)},
    };
    for (const auto& [name, m] : shapes)
        for (const double angle : {0.2, 0.6, 1.2}) {
            SCOPED_TRACE(std::string(name) + " " + std::to_string(angle));
            std::vector<std::array<double, 3>> fn(m.face_count());
            for (std::size_t f = 0; f < m.face_count(); ++f) fn[f] = test::unit_face_normal(m, f);
            const detail::CreaseTest crease = [&](std::uint32_t h, std::uint32_t t) {
                const auto &p = fn[h / 3], &q = fn[t / 3];
                return p[0] * q[0] + p[1] * q[1] + p[2] * q[2] < std::cos(angle);
            };
            detail::Connectivity cut = build_connectivity(m);
            detail::cut_creases(m, cut, crease);
            expect_equal(cut, build_connectivity(m, crease));
            expect_equal(cut, build_connectivity_general(m, crease));
        }
}

}  // namespace
}  // namespace meshpost
