// SPDX-License-Identifier: Apache-2.0
// Internal: the child faces of one level (paper Fig. 2), written last.
#pragma once

#include <vector>

#include "meshpost/mesh.h"
#include "refine/level.h"

namespace meshpost::detail {

/// Writes out_indices with the children of every face of `in`, in face order and,
/// within a face, in children_of order (split.h). When every face splits 1→4 the
/// patterns are not read (the children are (c0 m0 m2) (m0 c1 m1) (m2 m1 c2)
/// (m0 m1 m2), m_k = nv + edge_of[3f + k]) and the faces are cut into contiguous
/// ranges on up to `threads` threads, the same for any count.
/// \pre ws.release_for_faces() may have run, and in.positions may be given back:
///      reads in.indices, conn.edge_of, edge_vertex and, unless size.all_marked, pattern.
void write_faces(const Mesh& in, const LevelWorkspace& ws, const SplitSize& size, unsigned threads,
                 std::vector<std::uint32_t>& out_indices);

}  // namespace meshpost::detail
