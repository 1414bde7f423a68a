// SPDX-License-Identifier: Apache-2.0
// meshpost — undoing position quantization (issue 24).
//
// A decoded quantized position is exact up to half a quantization step per axis:
// the original vertex lies in the axis-aligned box of half a step on each side of
// it (its cell). restore() moves every vertex toward a smooth surface through its
// neighbours without ever leaving that cell, so the staircase ripples of coarse
// quantization go while the worst case stays bounded by the quantization itself.
//
// This work is based on:
//   G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995
//   (lambda|mu smoothing), each step projected back into the cells.
#pragma once

#include <cstddef>
#include <cstdint>

#include "meshpost/mesh.h"
#include "meshpost/result.h"

namespace meshpost {

struct RestoreOptions {
    /// Faces meeting at a dihedral angle above this (radians), measured on the
    /// decoded mesh, make a crease edge; boundary and non-manifold edges are creases
    /// too. A vertex with two crease edges is smoothed along them only; a vertex with
    /// one, or three or more, is a corner and stays.
    double crease_angle = 0.7853981633974483;  // 45 degrees
    /// The crease test adds this times the tilt quantization can give each face's
    /// normal, atan(step / 2 / height), to the crease angle.
    double tilt_weight = 1.0;
    /// Taubin's shrinking and inflating step factors.
    double lambda = 0.5;
    double mu = -0.53;
    /// lambda|mu pairs at most.
    int max_iterations = 10;
    /// Stop when no coordinate moved more than this fraction of a step in a pair.
    double tolerance = 0.01;
    /// Scale each vertex's move by how much of its ring's roughness quantization
    /// explains (noise variance / observed variance of the umbrella vector's normal
    /// component, at most 1), so that fine quantization of real detail is left alone.
    bool adaptive = true;
    /// The gain is min(1, (gain_slack * noise / roughness)^gain_power).
    double gain_slack = 2.0;
    double gain_power = 2.0;
    /// Leave the mesh as it is when the step is below this fraction of the mean edge
    /// length (stats.too_fine): such quantization is invisible, and restoring it
    /// measured worse than not on the fandisk at Draco qp 11 and 14.
    double min_step_to_edge = 0.1;
    /// Recompute Normal channels of a mesh whose vertices moved (their input values,
    /// quantized too in Draco, describe the unrestored surface).
    bool recompute_normals = true;
};

/// What restore() did. Moves are measured per vertex as the largest per-axis
/// displacement divided by the step (0.5 = onto the wall of its cell).
struct RestoreStats {
    bool applied = false;      ///< false: the mesh has no quantization information
    std::size_t vertices = 0;  ///< vertices of the mesh
    std::size_t moved = 0;     ///< vertices whose position changed
    std::size_t crease_edges = 0;
    std::size_t feature_vertices = 0;  ///< on a crease or boundary, or corners
    double step_to_edge = 0;           ///< quantization step / mean edge length
    bool too_fine = false;             ///< step_to_edge < min_step_to_edge: nothing moved
    double mean_move = 0;              ///< mean over moved vertices, fraction of the step
    double max_move = 0;               ///< fraction of the step, <= 0.5
    int iterations = 0;                ///< outer iterations run
    double seconds = 0;
};

struct Restored {
    Mesh mesh;
    RestoreStats stats;
};

/// Moves the vertices of `mesh` toward a smooth, feature-preserving surface inside
/// their quantization cells (mesh.quantization). Every moved coordinate stays in its
/// cell exactly: with a grid, re-quantizing it (floor((x - origin) / step + 0.5)) gives
/// the decoded integer back; a coordinate that would not is left where it was. A mesh
/// without quantization information comes back unchanged (stats.applied = false).
/// Connectivity and attribute channels other than normals are untouched.
/// O(V + F) per step.
Restored restore(const Mesh& mesh, const RestoreOptions& options = {});

/// The integer grid coordinate of x on axis `axis` of q's grid (q.has_grid).
std::int64_t quantized_coordinate(const Quantization& q, int axis, double x) noexcept;

/// A Draco-style grid for positions quantized with `bits` bits over their bounding
/// box (origin = box minimum, range = its largest extent), as for --quantization.
Quantization grid_from_bounds(const Mesh& mesh, int bits) noexcept;

}  // namespace meshpost
