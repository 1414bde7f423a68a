// SPDX-License-Identifier: Apache-2.0
// The marking stages of a level: the flatness test (SPEC §3, refine/flatness.cpp) and
// neighbour dilation (refine/dilation.cpp), with exact counts on generated shapes, and
// summarize_flatness (what `meshpost info` prints) against what refine() marks.
#include "refine/flatness.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "helpers.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"
#include "refine/dilation.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

RefineOptions adaptive_level(double threshold, bool dilate) {
    RefineOptions o;
    o.levels = 1;
    o.thresholds = {threshold};
    o.dilate = dilate;
    return o;
}

std::size_t count(const std::vector<std::uint8_t>& marks) {
    std::size_t n = 0;
    for (const std::uint8_t x : marks) n += x;
    return n;
}

// The cube without its top (the two faces of quad {4 5 6 7}): 10 faces, open.
Mesh open_box() {
    Mesh m = cube();
    m.indices.erase(m.indices.begin() + 6, m.indices.begin() + 12);
    return m;
}

TEST(Flatness, FoldedGridMarksTheFoldAndTheBoundaryTurns) {
    // 4 x 4 grid folded 90° along x = 0.5: 25 vertices, 32 faces, 56 edges. Rough at
    // 0.75: the 4 fold edges (n1·n2 = 0) and the 12 boundary edges that meet a
    // 90° turn (the 4 corners and the fold's two ends); the rest are flat.
    const Mesh m = folded_grid(4);
    const detail::Connectivity c = detail::build_connectivity(m);
    ASSERT_EQ(c.edge_count, 56u);
    const std::vector<detail::D3> fn = detail::unit_face_normals(m);
    std::vector<std::uint8_t> marked(c.edge_count, 1);
    detail::mark_rough_edges(m, c, fn, 0.75, false, marked);
    std::size_t interior = 0, boundary = 0;
    for (std::uint32_t e = 0; e < c.edge_count; ++e)
        if (marked[e]) ++(c.edge_flags[e] ? boundary : interior);
    EXPECT_EQ(interior, 4u);
    EXPECT_EQ(boundary, 12u);
    // A threshold under the fold's cosine (0) keeps it: only n1·n2 <= t is rough.
    detail::mark_rough_edges(m, c, fn, -0.5, false, marked);
    EXPECT_EQ(count(marked), 0u);
}

TEST(Flatness, FlatGridIsRoughOnlyAtItsCorners) {
    // Flat 3 x 3 grid: every interior edge has tau = 1; the boundary turns only at
    // the 4 corners, each rough for its 2 boundary edges.
    const Mesh m = grid(3);
    const detail::Connectivity c = detail::build_connectivity(m);
    std::vector<std::uint8_t> marked(c.edge_count, 1);
    detail::mark_rough_edges(m, c, detail::unit_face_normals(m), 0.75, false, marked);
    EXPECT_EQ(count(marked), 8u);
}

TEST(Dilation, OneMarkedEdgeMarksTheOtherEdgesOfItsTwoFacesOnce) {
    const Mesh m = grid(3);
    const detail::Connectivity c = detail::build_connectivity(m);
    std::uint32_t interior = kInvalidIndex;
    for (std::uint32_t e = 0; e < c.edge_count && interior == kInvalidIndex; ++e)
        if (c.edge_flags[e] == 0) interior = e;
    ASSERT_NE(interior, kInvalidIndex);
    std::vector<std::uint8_t> marked(c.edge_count, 0);
    marked[interior] = 1;
    EXPECT_EQ(detail::dilate_marks(m, c, marked), 4u);  // two faces, two edges each
    EXPECT_EQ(count(marked), 5u);  // one pass: the new marks do not spread again
    // A boundary edge has one face: two more.
    std::uint32_t boundary = kInvalidIndex;
    for (std::uint32_t e = 0; e < c.edge_count && boundary == kInvalidIndex; ++e)
        if (c.edge_flags[e] & detail::kEdgeBoundary) boundary = e;
    std::vector<std::uint8_t> one(c.edge_count, 0);
    one[boundary] = 1;
    EXPECT_EQ(detail::dilate_marks(m, c, one), 2u);
}

TEST(Flatness, SummaryCountsWhatLevelOneMarksWithoutDilation) {
    // meshpost info prints summarize_flatness: its rough edges must be level 1's
    // marked edges with --no-dilate, boundaries and creases included.
    struct Case {
        const char* name;
        Mesh mesh;
    };
    const Case cases[] = {{"open box", open_box()},
                          {"folded grid", folded_grid(6)},
                          {"bumpy sphere", bumpy_sphere(2, 3)},
                          {"open cylinder", open_cylinder(10, 3)},
                          {"cube", cube()}};
    for (const Case& k : cases)
        for (const double t : {0.2, 0.75, 0.95})
            for (const RefineRules rules : {RefineRules::Features, RefineRules::Paper}) {
                RefineOptions o = adaptive_level(t, false);
                o.rules = rules;
                const FlatnessSummary s = summarize_flatness(k.mesh, t, o);
                const auto r = refine(k.mesh, o);
                ASSERT_TRUE(r) << k.name;
                ASSERT_EQ(r->stats.levels.size(), 1u);
                EXPECT_EQ(s.rough_edges, r->stats.levels[0].edges_marked) << k.name << " at " << t;
                EXPECT_EQ(s.edges, r->stats.levels[0].edges) << k.name;
            }
}

TEST(Flatness, OpenBoxRoughEdges) {
    // The review's case (issue 23): 17 edges, 4 on the open rim and 13 interior.
    // Rough at 0.75 with the paper's rules: the 8 interior cube edges (90° folds,
    // n1·n2 = 0; the 5 face diagonals are flat) and the 4 rim edges, which turn 90°
    // at both ends: 12, which `info` reported as 8 before its count came from here.
    RefineOptions o = adaptive_level(0.75, false);
    o.rules = RefineRules::Paper;
    const FlatnessSummary s = summarize_flatness(open_box(), 0.75, o);
    EXPECT_EQ(s.edges, 17u);
    EXPECT_EQ(s.rough_edges, 12u);
}

}  // namespace
