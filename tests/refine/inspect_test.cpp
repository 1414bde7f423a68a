// SPDX-License-Identifier: Apache-2.0
// summarize() (meshpost/inspect.h, refine/inspect.cpp): exact counts on small meshes
// worked out by hand, and its flatness count against what refine() marks.
#include "meshpost/inspect.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <map>

#include "helpers.h"
#include "meshpost/refine.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

using Histogram = std::map<std::uint32_t, std::size_t>;

RefineOptions paper_level(double threshold) {
    RefineOptions o;
    o.levels = 1;
    o.thresholds = {threshold};
    o.dilate = false;
    o.rules = RefineRules::Paper;
    return o;
}

// The cube without its top (the two faces of quad {4 5 6 7}): 10 faces, open.
Mesh open_box() {
    Mesh m = cube();
    m.indices.erase(m.indices.begin() + 6, m.indices.begin() + 12);
    return m;
}

// Three triangles on the edge (0, 1): one non-manifold edge, six boundary edges.
Mesh three_fins() {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
    m.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    return m;
}

TEST(Summarize, Cube) {
    // 8 vertices, 12 faces, 18 edges (12 cube edges, 6 face diagonals 0-2, 4-6, 0-5,
    // 2-7, 1-6, 0-7): valence 3 plus the diagonals at the vertex, 6 at vertex 0,
    // 3 at vertex 3. Closed and manifold.
    const MeshSummary s = summarize(cube(), 0.75, paper_level(0.75));
    ASSERT_TRUE(s.has_connectivity);
    EXPECT_EQ(s.vertices, 8u);
    EXPECT_EQ(s.faces, 12u);
    EXPECT_EQ(s.edges, 18u);
    EXPECT_EQ(s.boundary_edges, 0u);
    EXPECT_EQ(s.nonmanifold_edges, 0u);
    EXPECT_EQ(s.nonmanifold_vertices, 0u);
    EXPECT_EQ(s.isolated_vertices, 0u);
    EXPECT_EQ(s.valence_histogram, (Histogram{{3, 1}, {4, 3}, {5, 3}, {6, 1}}));
    // The 12 cube edges are 90° folds (n1·n2 = 0, bin [0, 0.2)), the diagonals flat
    // (n1·n2 = 1, the last bin).
    EXPECT_EQ(s.flatness.edges, 18u);
    EXPECT_EQ(s.flatness.interior_edges, 18u);
    EXPECT_EQ(s.flatness.rough_edges, 12u);
    EXPECT_EQ(s.flatness.histogram, (std::vector<std::size_t>{0, 0, 0, 0, 0, 12, 0, 0, 0, 6}));
}

TEST(Summarize, OpenBox) {
    // Without the top's two faces (and its diagonal 4-6): 17 edges, the 4 rim edges
    // boundary. Valences: 0:6 1:4 2:5 3:3 4:3 5:4 6:4 7:5 (a rim vertex: faces + 1).
    const MeshSummary s = summarize(open_box(), 0.75, paper_level(0.75));
    ASSERT_TRUE(s.has_connectivity);
    EXPECT_EQ(s.vertices, 8u);
    EXPECT_EQ(s.faces, 10u);
    EXPECT_EQ(s.edges, 17u);
    EXPECT_EQ(s.boundary_edges, 4u);
    EXPECT_EQ(s.nonmanifold_edges, 0u);
    EXPECT_EQ(s.nonmanifold_vertices, 0u);
    EXPECT_EQ(s.valence_histogram, (Histogram{{3, 2}, {4, 3}, {5, 2}, {6, 1}}));
    // Rough: the 8 interior cube edges and the 4 rim edges (each turns 90° at both
    // ends): the review's case, where info once said 8.
    EXPECT_EQ(s.flatness.interior_edges, 13u);
    EXPECT_EQ(s.flatness.rough_edges, 12u);
}

TEST(Summarize, TetrahedronAndAnIsolatedVertex) {
    Mesh m = tetrahedron();
    m.positions.push_back({5, 5, 5});  // in no face
    const MeshSummary s = summarize(m, 0.75, paper_level(0.75));
    ASSERT_TRUE(s.has_connectivity);
    EXPECT_EQ(s.vertices, 5u);
    EXPECT_EQ(s.faces, 4u);
    EXPECT_EQ(s.edges, 6u);
    EXPECT_EQ(s.boundary_edges, 0u);
    EXPECT_EQ(s.isolated_vertices, 1u);
    EXPECT_EQ(s.valence_histogram, (Histogram{{3, 4}}));
    // n1·n2 = -1/3 on every edge (bin [-0.4, -0.2)): rough at 0.75, flat at -0.5.
    EXPECT_EQ(s.flatness.rough_edges, 6u);
    EXPECT_EQ(s.flatness.histogram, (std::vector<std::size_t>{0, 0, 0, 6, 0, 0, 0, 0, 0, 0}));
    EXPECT_EQ(summarize(m, -0.5, paper_level(-0.5)).flatness.rough_edges, 0u);
}

TEST(Summarize, NonManifoldEdge) {
    // Three fins on one edge: 5 vertices, 3 faces, 7 edges: the shared edge
    // non-manifold, the fins' 6 outer edges boundary; both ends of the shared edge
    // have three fans (non-manifold vertices), each fin tip one face (valence 2).
    const MeshSummary s = summarize(three_fins(), 0.75, paper_level(0.75));
    ASSERT_TRUE(s.has_connectivity);
    EXPECT_EQ(s.vertices, 5u);
    EXPECT_EQ(s.faces, 3u);
    EXPECT_EQ(s.edges, 7u);
    EXPECT_EQ(s.nonmanifold_edges, 1u);
    EXPECT_EQ(s.boundary_edges, 6u);
    EXPECT_EQ(s.nonmanifold_vertices, 2u);
    EXPECT_EQ(s.valence_histogram.at(2), 3u);
    EXPECT_EQ(s.flatness.interior_edges, 0u);
}

TEST(Summarize, InvalidOrEmptyMeshesGetCountsOnly) {
    Mesh bad = tetrahedron();
    bad.indices[4] = 99;  // out of range: validate() fails
    const MeshSummary s = summarize(bad, 0.75);
    EXPECT_FALSE(s.has_connectivity);
    EXPECT_EQ(s.vertices, 4u);
    EXPECT_EQ(s.faces, 4u);
    EXPECT_EQ(s.edges, 0u);
    EXPECT_TRUE(s.valence_histogram.empty());
    const MeshSummary e = summarize(Mesh{}, 0.75);
    EXPECT_FALSE(e.has_connectivity);
    EXPECT_EQ(e.faces, 0u);
}

TEST(Summarize, CountsWhatRefineSeesAtLevelOne) {
    // The connectivity counts are refine's own (its level stats), and the rough
    // edges are level 1's marks with dilation off, under both rule sets.
    for (const Mesh& m : {cube(), open_box(), tetrahedron(), folded_grid(5), bumpy_sphere(2, 7),
                          open_cylinder(9, 2), three_fins()})
        for (const double t : {0.2, 0.75, 0.95})
            for (const RefineRules rules : {RefineRules::Features, RefineRules::Paper}) {
                RefineOptions o = paper_level(t);
                o.rules = rules;
                const MeshSummary s = summarize(m, t, o);
                const FlatnessSummary f = summarize_flatness(m, t, o);
                EXPECT_EQ(s.flatness.rough_edges, f.rough_edges);
                EXPECT_EQ(s.flatness.edges, f.edges);
                EXPECT_EQ(s.flatness.histogram, f.histogram);
                const auto r = refine(m, o);
                ASSERT_TRUE(r);
                ASSERT_EQ(r->stats.levels.size(), 1u);
                EXPECT_EQ(s.flatness.rough_edges, r->stats.levels[0].edges_marked) << t;
                std::size_t with_valence = 0, valence_sum = 0;
                for (const auto& [k, n] : s.valence_histogram) {
                    with_valence += n;
                    valence_sum += std::size_t{k} * n;
                }
                EXPECT_EQ(with_valence + s.isolated_vertices, s.vertices);
                if (s.nonmanifold_vertices == 0) {
                    EXPECT_EQ(valence_sum, 2 * s.edges);  // each edge at both ends
                }
            }
}

}  // namespace
