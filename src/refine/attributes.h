// SPDX-License-Identifier: Apache-2.0
// Internal: attribute channels through one level and after the levels (SPEC §5).
#pragma once

#include "meshpost/mesh.h"
#include "meshpost/refine.h"
#include "refine/level.h"

namespace meshpost::detail {

/// Appends to out.attributes every channel of `in` carried through the level's
/// splits: per-vertex values for the new vertices (midpoint average, or with
/// AttributeInterpolation::Butterfly the weights of the position's stencil where
/// the stencil lies in one chart), per-face values repeated for each child,
/// per-corner values on the channel's own connectivity (seams kept), JOINTS/WEIGHTS
/// pairs blended by joint. A per-vertex normal that refine() recomputes is left
/// empty. \pre ws holds the level's connectivity, marks, stencils, edge vertices
/// and face patterns (face_patterns()); out.positions are the level's.
void refine_channels(const Mesh& in, const LevelWorkspace& ws, const SplitSize& size,
                     const RefineOptions& options, Mesh& out);

/// A per-corner normal channel of `m` whose values are recomputed per smoothing
/// group: value k = the normalised sum of the area normals of the faces whose corners
/// use k (a value no face uses keeps its direction). The feature rules' normals.
AttributeChannel grouped_normals(const Mesh& m, const AttributeChannel& a);

}  // namespace meshpost::detail
