// SPDX-License-Identifier: Apache-2.0
// The split stages of a level (paper Fig. 2; refine/split.cpp, edge_points.cpp,
// faces.cpp) run one by one on a LevelWorkspace, with exact counts: one marked edge
// of a face -> 1→2, two -> 1→3 cut along the shorter diagonal, three -> 1→4.
#include "refine/split.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "helpers.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"
#include "refine/edge_points.h"
#include "refine/faces.h"
#include "refine/flatness.h"
#include "refine/level.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

// Twice the signed area of child k of `pattern` in barycentric coordinates of its
// parent (corners (1,0,0), (0,1,0), (0,0,1); code 3 + k is the midpoint of half-edge
// k -> k+1), in the parent's plane, as (u, v) = weights of corners 1 and 2.
std::array<double, 2> code_uv(std::uint8_t code) {
    static const std::array<double, 2> uv[6] = {{0, 0},   {1, 0},     {0, 1},
                                                {0.5, 0}, {0.5, 0.5}, {0, 0.5}};
    return uv[code];
}
double twice_area(const detail::Child& c) {
    const auto a = code_uv(c.c[0]), b = code_uv(c.c[1]), d = code_uv(c.c[2]);
    return (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0]);
}

TEST(Split, ChildrenTileTheParentCounterClockwise) {
    for (int pattern = 0; pattern < 16; ++pattern) {
        detail::Child ch[4];
        const int n = detail::children_of(static_cast<std::uint8_t>(pattern), ch);
        const int split = (pattern & 1) + ((pattern >> 1) & 1) + ((pattern >> 2) & 1);
        EXPECT_EQ(n, split + 1) << pattern;
        double sum = 0;
        for (int k = 0; k < n; ++k) {
            EXPECT_GT(twice_area(ch[k]), 0) << "pattern " << pattern << " child " << k;
            sum += twice_area(ch[k]);
            for (const std::uint8_t code : ch[k].c)  // only the split edges' midpoints
                if (code >= 3) {
                    EXPECT_TRUE(pattern & (1 << (code - 3))) << pattern;
                }
        }
        EXPECT_DOUBLE_EQ(sum, 1.0) << pattern;
    }
}

// Runs the stages of one level on `m` with the given marks (no flatness test) and
// returns the faces; `st` gets the level's counts.
std::vector<std::uint32_t> split_with_marks(const Mesh& m, std::vector<std::uint8_t> marks,
                                            LevelStats& st, Mesh& out,
                                            std::vector<std::uint8_t>* patterns = nullptr) {
    RefineOptions o;
    o.rules = RefineRules::Paper;
    o.tension.enabled = false;
    detail::LevelWorkspace ws;
    ws.face_normals = detail::unit_face_normals(m);
    ws.conn = detail::build_connectivity(m);
    ws.marked = std::move(marks);
    const auto size = detail::plan_split(m, ws.conn, ws.marked, o, 1);
    EXPECT_TRUE(size);
    ws.eval.emplace(m, ws.conn, o, ws.face_normals, false);
    Diagnostics diags;
    EXPECT_TRUE(detail::compute_edge_points(m, *size, o, 1, 1, ws, out.positions, st, diags));
    detail::face_patterns(m, *size, out.positions, ws, st);
    if (patterns) *patterns = ws.pattern;
    ws.release_for_faces(size->all_marked);
    detail::write_faces(m, ws, *size, 1, out.indices);
    EXPECT_EQ(out.indices.size(), 3 * size->out_faces);
    return out.indices;
}

// Two triangles sharing the diagonal (0, 2) of the unit square.
Mesh square() {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

std::uint32_t edge_between(const Mesh& m, const detail::Connectivity& c, std::uint32_t a,
                           std::uint32_t b) {
    for (std::uint32_t h = 0; h < m.indices.size(); ++h)
        if ((m.indices[h] == a && m.indices[detail::next_corner(h)] == b) ||
            (m.indices[h] == b && m.indices[detail::next_corner(h)] == a))
            return c.edge_of[h];
    return kInvalidIndex;
}

TEST(Split, OneSharedMarkedEdgeSplitsBothFacesInTwo) {
    const Mesh m = square();
    const detail::Connectivity c = detail::build_connectivity(m);
    std::vector<std::uint8_t> marks(c.edge_count, 0);
    marks[edge_between(m, c, 0, 2)] = 1;
    LevelStats st;
    Mesh out;
    const auto faces = split_with_marks(m, marks, st, out);
    EXPECT_EQ(faces.size(), 3u * 4);
    EXPECT_EQ(st.faces_1to2, 2u);
    EXPECT_EQ(st.faces_kept + st.faces_1to3 + st.faces_1to4, 0u);
    ASSERT_EQ(out.positions.size(), 5u);  // one new vertex, on the shared edge
    EXPECT_TRUE(validate(out));
}

TEST(Split, TwoMarkedEdgesCutTheQuadAlongItsShorterDiagonal) {
    // Face (0 1 2) of a flat, long triangle: marking (0,1) and (1,2) leaves the quad
    // (0, m01, m12, 2); with positions at the midpoints (flat mesh, boundary rule),
    // the diagonal 0–m12 is shorter than m01–2 when |01| is short and |12| long.
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 8, 0}};
    m.indices = {0, 1, 2};
    const detail::Connectivity c = detail::build_connectivity(m);
    std::vector<std::uint8_t> marks(c.edge_count, 0);
    marks[edge_between(m, c, 0, 1)] = 1;
    marks[edge_between(m, c, 1, 2)] = 1;
    LevelStats st;
    Mesh out;
    std::vector<std::uint8_t> patterns;
    split_with_marks(m, marks, st, out, &patterns);
    EXPECT_EQ(st.faces_1to3, 1u);
    EXPECT_EQ(out.face_count(), 3u);
    ASSERT_EQ(out.positions.size(), 5u);
    // The new vertices: the one on (0,1) lies near y = 0, the one on (1,2) near y = 4.
    const std::uint32_t v01 = out.positions[3].y < out.positions[4].y ? 3u : 4u, v12 = 7u - v01;
    // The quad's two diagonals, from the computed positions.
    const Vec3f p0 = out.positions[0], p2 = out.positions[2];
    const Vec3f m01 = out.positions[v01], m12 = out.positions[v12];
    auto len2 = [](Vec3f a, Vec3f b) {
        const double x = a.x - b.x, y = a.y - b.y, z = a.z - b.z;
        return x * x + y * y + z * z;
    };
    const bool to_m12 = len2(p0, m12) <= len2(m01, p2);
    // Every child has an edge on the diagonal chosen, none on the other.
    auto has_edge = [&](std::uint32_t a, std::uint32_t b) {
        for (std::size_t f = 0; f < out.face_count(); ++f)
            for (int k = 0; k < 3; ++k)
                if ((out.indices[3 * f + k] == a && out.indices[3 * f + (k + 1) % 3] == b) ||
                    (out.indices[3 * f + k] == b && out.indices[3 * f + (k + 1) % 3] == a))
                    return true;
        return false;
    };
    EXPECT_EQ(has_edge(0, v12), to_m12);
    EXPECT_EQ(has_edge(v01, 2), !to_m12);
    ASSERT_EQ(patterns.size(), 1u);
    EXPECT_EQ(patterns[0] & 7, 3);
}

TEST(Split, EveryEdgeMarkedIsTheUniformSplit) {
    // All marked: 1→4 everywhere, the new vertex of edge e is nv + e, and the faces
    // equal refine()'s uniform level.
    const Mesh m = icosphere(1);
    const detail::Connectivity c = detail::build_connectivity(m);
    LevelStats st;
    Mesh out;
    split_with_marks(m, std::vector<std::uint8_t>(c.edge_count, 1), st, out);
    EXPECT_EQ(st.faces_1to4, m.face_count());
    EXPECT_EQ(out.face_count(), 4 * m.face_count());
    EXPECT_EQ(out.vertex_count(), m.vertex_count() + c.edge_count);
    RefineOptions o;
    o.levels = 1;
    o.uniform = true;
    o.tension.enabled = false;
    o.recompute_normals = false;
    const auto r = refine(m, o);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->mesh.indices, out.indices);
}

TEST(Split, PlanRefusesALevelOverTheFaceLimit) {
    const Mesh m = icosphere(1);
    const detail::Connectivity c = detail::build_connectivity(m);
    RefineOptions o;
    o.max_output_faces = 4 * m.face_count() - 1;
    const auto size = detail::plan_split(m, c, std::vector<std::uint8_t>(c.edge_count, 1), o, 3);
    ASSERT_FALSE(size);
    EXPECT_EQ(size.error().code, ErrorCode::LimitExceeded);
    EXPECT_NE(size.error().message.find("level 3"), std::string::npos);
    o.max_output_faces = 4 * m.face_count();
    EXPECT_TRUE(detail::plan_split(m, c, std::vector<std::uint8_t>(c.edge_count, 1), o, 3));
}

}  // namespace
