// SPDX-License-Identifier: Apache-2.0
// Internal: what the stages of one refinement level share, and when each of its large
// tables is given back. refine.cpp's refine_level runs the stages in this order:
//   flatness.cpp    face normals, crease test, connectivity with crease cuts, marks (SPEC §3)
//   dilation.cpp    the marks grown to the neighbouring edges (paper §4.1)
//   split.cpp       the predicted size, checked before the level is allocated
//   edge_points.cpp the new point of every marked edge (SPEC §2, §4; stencil.cpp)
//   split.cpp       the face patterns (paper Fig. 2)
//   attributes.cpp  the channels, each on its own connectivity (SPEC §5)
//   faces.cpp       the child faces, after release_for_faces()
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "meshpost/mesh.h"
#include "refine/connectivity.h"
#include "refine/stencil.h"

namespace meshpost::detail {

/// The new vertex of each split edge e: nv + e when every edge splits (no table
/// then: on a 1M-face level it would be 6.7 MB of fresh pages), else a table.
struct EdgeVertices {
    bool every_edge = true;
    std::uint32_t nv = 0;
    std::vector<std::uint32_t> table;  ///< when not every edge splits: vertex, or kInvalid
    std::uint32_t operator[](std::uint32_t e) const { return every_edge ? nv + e : table[e]; }
};

/// A level's size, predicted from the marks before anything of its size is allocated.
struct SplitSize {
    std::uint64_t out_faces = 0;
    std::uint64_t new_vertices = 0;
    /// Every edge splits: the new vertex of edge e is nv + e and every face splits
    /// 1→4, so neither needs a table (only the channels read the face patterns then).
    bool all_marked = false;
};

/// The level's large tables, in the order the stages make them. Each stage takes
/// `const&` to what it reads. `eval` refers to `conn` and `face_normals`: a workspace
/// is neither copied nor moved once it is made.
struct LevelWorkspace {
    /// Unit face normals of the level's input: the flatness test, the tension factor
    /// and the crease test (none for a uniform level without tension or creases).
    std::vector<D3> face_normals;
    Connectivity conn;
    std::vector<std::uint8_t> marked;  ///< per edge: 1 = split
    std::optional<StencilEvaluator> eval;
    EdgeVertices edge_vertex;
    /// Per face: mask of split half-edges | 8 for the 1→3 split's second diagonal
    /// (split.h children_of). Empty when every face splits and there are no channels.
    std::vector<std::uint8_t> pattern;

    LevelWorkspace() = default;
    LevelWorkspace(const LevelWorkspace&) = delete;
    LevelWorkspace& operator=(const LevelWorkspace&) = delete;

    /// The faces, the level's largest allocation (1.1M -> 4.4M faces: 53 MB of
    /// indices), need conn.edge_of, edge_vertex and, unless every face splits 1→4,
    /// the patterns: everything else goes back first (48 of the connectivity's 62 MB
    /// on that level, the stencils, the marks and the face normals).
    void release_for_faces(bool all_marked) {
        for (auto* v : {&conn.twin, &conn.across, &conn.edge_half, &conn.vertex_out, &conn.valence,
                        &conn.boundary_next})
            Table<std::uint32_t>().swap(*v);
        Table<std::uint8_t>().swap(conn.edge_flags);
        Table<std::uint8_t>().swap(conn.boundary_degree);
        Table<VertexKind>().swap(conn.vertex_kind);
        std::vector<std::uint8_t>().swap(marked);
        if (all_marked) std::vector<std::uint8_t>().swap(pattern);
        eval.reset();
        std::vector<D3>().swap(face_normals);
    }
};

}  // namespace meshpost::detail
