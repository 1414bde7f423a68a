// SPDX-License-Identifier: Apache-2.0
// weld_vertices (ROBUSTNESS.md T8: no silent weld, an optional --weld EPS).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "helpers.h"
#include "meshpost/meshpost.h"

namespace meshpost {
namespace {

Mesh two_sheets() {  // fixtures/bad/t8_duplicate_vertices.off
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    m.indices = {0, 1, 2, 3, 5, 4};
    return m;
}

TEST(Weld, EqualPositionsJoinAndTheSheetsShareTheirEdge) {
    Mesh m = two_sheets();
    auto w = weld_vertices(m, 0);
    ASSERT_TRUE(w) << w.error().to_string();
    EXPECT_EQ(w->vertices_before, 6u);
    EXPECT_EQ(w->vertices_after, 4u);
    EXPECT_EQ(w->faces_dropped, 0u);
    ASSERT_TRUE(validate(m));
    EXPECT_EQ(m.indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    auto r = refine(m, o);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->stats.levels.at(0).edges, 5u);
    EXPECT_EQ(r->stats.levels.at(0).boundary_edges, 4u);
}

TEST(Weld, WithinEpsJoinsAndBeyondDoesNot) {
    const Mesh base = test::icosphere(2);
    Mesh m = base;
    // Every face gets its own copy of its corners: the n-th copy of a vertex moved
    // by 2e-6 * n along x, so copies are 2e-6 to 1.2e-5 apart (far above float
    // resolution near 1, 1.2e-7).
    m.positions.clear();
    m.indices.clear();
    std::vector<int> copies(base.vertex_count(), 0);
    for (std::size_t f = 0; f < base.face_count(); ++f)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = base.indices[3 * f + k];
            Vec3f p = base.positions[v];
            p.x += 2e-6f * float(++copies[v]);
            m.indices.push_back(static_cast<std::uint32_t>(m.positions.size()));
            m.positions.push_back(p);
        }
    Mesh tight = m;
    auto none = weld_vertices(tight, 1e-6);
    ASSERT_TRUE(none);
    EXPECT_EQ(none->vertices_after, m.vertex_count()) << "welded beyond eps";
    auto w = weld_vertices(m, 1e-4);
    ASSERT_TRUE(w);
    EXPECT_EQ(w->vertices_after, base.vertex_count());
    EXPECT_EQ(w->faces_dropped, 0u);
    ASSERT_TRUE(validate(m));
    // The welded soup is the closed sphere again: no boundary edges.
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    auto r = refine(m, o);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->stats.levels.at(0).boundary_edges, 0u);
}

TEST(Weld, DifferentPerVertexAttributesKeepASeamOpen) {
    Mesh m = two_sheets();
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerVertex, 2, {}, {}};
    // Vertex 1 and 3 share a UV; 2 and 4 do not (a seam).
    uv.values = {0, 0, 1, 0, 0, 1, 1, 0, 0.5f, 1, 1, 1};
    m.attributes.push_back(uv);
    auto w = weld_vertices(m, 0);
    ASSERT_TRUE(w);
    EXPECT_EQ(w->vertices_after, 5u);
    ASSERT_TRUE(validate(m));
    ASSERT_EQ(m.attributes[0].values.size(), 10u);
    EXPECT_EQ(m.attributes[0].values[6], 0.5f);  // vertex 4 is now 3; its UV moved too
}

TEST(Weld, CollapsedFacesAreDroppedAndCounted) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1e-7f, 0}};
    m.indices = {0, 1, 2, 1, 3, 2};
    auto w = weld_vertices(m, 1e-6);
    ASSERT_TRUE(w);
    EXPECT_EQ(w->vertices_after, 3u);
    EXPECT_EQ(w->faces_dropped, 1u);
    EXPECT_EQ(m.face_count(), 1u);
    ASSERT_TRUE(validate(m));
}

TEST(Weld, GreedyInVertexOrderIsNotTransitive) {
    // a, b, c on a line 0.6 eps apart: b joins a; c is 1.2 eps from a and b is gone.
    Mesh m;
    m.positions = {{0, 0, 0}, {0.6f, 0, 0}, {1.2f, 0, 0}, {0, 5, 0}};
    m.indices = {0, 3, 1, 1, 3, 2};
    auto w = weld_vertices(m, 1.0);
    ASSERT_TRUE(w);
    EXPECT_EQ(w->vertices_after, 3u);
    EXPECT_EQ(m.positions[1].x, 1.2f);
}

// 60k vertices in one grid cell, each with its own colour (none may merge; the
// colour is part of the cell key, so this takes a fraction of a second, not the
// 1.8e9 pair tests of a walk over the whole cell), and then with one colour (all
// merge into the first).
TEST(Weld, CrowdedCellKeepsDistinctColoursAndMergesEqualOnes) {
    Mesh m;
    constexpr std::uint32_t kCount = 60000;
    AttributeChannel color{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 1, {}, {}};
    for (std::uint32_t i = 0; i < kCount; ++i) {
        const std::uint32_t row = i / 300;  // 300 points to a row
        m.positions.push_back({float(i % 300) * 1e-3f, float(row) * 1e-3f, 0});
        color.values.push_back(float(i));
    }
    for (std::uint32_t i = 0; i + 2 < kCount; i += 3)
        m.indices.insert(m.indices.end(), {i, i + 1, i + 2});
    m.attributes.push_back(color);
    Mesh same = m;
    std::fill(same.attributes[0].values.begin(), same.attributes[0].values.end(), 0.5f);
    auto apart = weld_vertices(m, 1e6);
    ASSERT_TRUE(apart);
    EXPECT_EQ(apart->vertices_after, kCount);
    auto together = weld_vertices(same, 1e6);
    ASSERT_TRUE(together);
    EXPECT_EQ(together->vertices_after, 1u);
    EXPECT_EQ(same.face_count(), 0u);
    EXPECT_EQ(together->faces_dropped, std::size_t{kCount / 3});
}

TEST(Weld, BadDistancesAreUsageErrors) {
    for (const double eps : {-1.0, std::nan(""), HUGE_VAL}) {
        Mesh m = two_sheets();
        auto w = weld_vertices(m, eps);
        ASSERT_FALSE(w) << eps;
        EXPECT_EQ(w.error().code, ErrorCode::Usage);
    }
    Mesh huge = two_sheets();
    huge.positions[5] = {3e38f, 0, 0};
    auto w = weld_vertices(huge, 1e-30);  // cells past 62 bits: refused before the cast
    ASSERT_FALSE(w);
    EXPECT_EQ(w.error().code, ErrorCode::Usage);
    EXPECT_EQ(huge.vertex_count(), 6u) << "the mesh changed on an error";
}

}  // namespace
}  // namespace meshpost
