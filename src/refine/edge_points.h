// SPDX-License-Identifier: Apache-2.0
// Internal: the new point of every marked edge (SPEC §2 rules, SPEC §4 tension and,
// with the feature rules, the offset bound), by the stencils of stencil.h.
#pragma once

#include <vector>

#include "meshpost/refine.h"
#include "meshpost/result.h"
#include "refine/level.h"

namespace meshpost::detail {

/// Fills `positions` with the input's positions and then the new point of every
/// marked edge, and ws.edge_vertex with each split edge's new vertex (nv + e when
/// every edge splits: then the faces are walked, on up to `threads` threads with
/// the same result for any count; else the marked edges in edge order).
/// \pre ws.conn, ws.marked and ws.eval are the level's; `size` is plan_split's.
/// \return InvalidMesh (NUMERIC_OVERFLOW, naming the first such edge) when a point
///         is not finite. Counts the tension, fallback and bounded edges in `st`;
///         a note in `diagnostics` for edges at vertices over max_stencil_valence.
Status compute_edge_points(const Mesh& in, const SplitSize& size, const RefineOptions& options,
                           int level, unsigned threads, LevelWorkspace& ws,
                           std::vector<Vec3f>& positions, LevelStats& st, Diagnostics& diagnostics);

}  // namespace meshpost::detail
