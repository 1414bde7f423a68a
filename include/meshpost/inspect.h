// SPDX-License-Identifier: Apache-2.0
// meshpost — what is in a mesh, counted as the refiner sees it (`meshpost info`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>

#include "meshpost/mesh.h"
#include "meshpost/refine.h"

namespace meshpost {

/// A triangle mesh's counts on the refiner's own connectivity (SPEC §1) and its
/// flatness as level 1 of refine() marks it (SPEC §3).
struct MeshSummary {
    std::size_t vertices = 0;
    std::size_t faces = 0;
    /// false when the mesh has no faces or fails validate(): only vertices and faces
    /// are counted then.
    bool has_connectivity = false;
    std::size_t edges = 0;
    std::size_t boundary_edges = 0;        ///< edges with one face
    std::size_t nonmanifold_edges = 0;     ///< 3+ faces, or two of opposite orientation
    std::size_t nonmanifold_vertices = 0;  ///< vertices whose faces are not one fan
    std::size_t isolated_vertices = 0;     ///< vertices in no face
    /// Valence -> number of vertices, isolated vertices left out. The valence is the
    /// number of neighbours of an interior vertex, faces + 1 at a boundary vertex.
    std::map<std::uint32_t, std::size_t> valence_histogram;
    /// summarize_flatness(mesh, threshold, options): flatness.rough_edges equals
    /// LevelStats::edges_marked of refine() at level 1 with dilate = false and
    /// thresholds = {threshold}.
    FlatnessSummary flatness;
};

/// Counts `mesh` as the refiner would see it; `options` as refine() would get them
/// (their rules and crease angles decide the crease test of the flatness count).
/// Never fails: a mesh that fails validate() gets vertices and faces only.
/// Complexity: linear in the mesh size (one connectivity build, two with creases).
MeshSummary summarize(const Mesh& mesh, double threshold, const RefineOptions& options = {});

}  // namespace meshpost
