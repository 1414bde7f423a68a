// SPDX-License-Identifier: Apache-2.0
// Internal: the flatness test of selective subdivision (SPEC §3) and the crease test
// of the sharp-feature rules (SPEC §4), shared by refine_level and summarize_flatness
// (summarize(), meshpost info), so that info reports what refine marks.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "meshpost/mesh.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"
#include "refine/stencil.h"

namespace meshpost::detail {

/// Unit normal of every face; {0, 0, 0} for a face of zero or non-finite area.
std::vector<D3> unit_face_normals(const Mesh& m);

/// Crease edges (keep_creases, or the feature rules): dihedral angle above the crease
/// angle, or a seam of a per-corner Normal channel. Empty when neither is on.
/// `normals` are the unit face normals of `in`; the test keeps a reference to them.
CreaseTest crease_test(const Mesh& in, const RefineOptions& options,
                       const std::vector<D3>& normals);

/// The connectivity with the crease cuts: built on the fast path without them, then
/// cut (the general path the crease test needs costs twice as much on a 1.1M-face
/// level).
Connectivity build_with_creases(const Mesh& in, const CreaseTest& crease, unsigned threads = 1);

/// Flatness of every edge (SPEC §3): interior: n1·n2; boundary/cut: the smaller
/// cosine of the turning angle to its neighbouring boundary edges. marked[e] = 1
/// where it is at most `threshold` (rough). With `curve_creases` (feature rules), a
/// crease is judged like a boundary, by the turning of its curve; else (keep_creases)
/// it is always refined. `marked` has one entry per edge.
void mark_rough_edges(const Mesh& m, const Connectivity& c, std::span<const D3> fn,
                      double threshold, bool curve_creases, std::vector<std::uint8_t>& marked);

/// summarize_flatness() on `plain`, build_connectivity(m) without crease cuts (the
/// histogram's, and level 1's when `options` give no crease test), built once by the
/// caller; summarize() shares it with its counts.
FlatnessSummary summarize_flatness(const Mesh& m, double threshold, const RefineOptions& options,
                                   const Connectivity& plain);

}  // namespace meshpost::detail
