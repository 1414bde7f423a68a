// SPDX-License-Identifier: Apache-2.0
// Internal: neighbour dilation of the rough-edge marks (SPEC §3, paper §4.1).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "meshpost/mesh.h"
#include "refine/connectivity.h"

namespace meshpost::detail {

/// Marks every edge of the (up to two) faces adjacent to a marked edge: one pass,
/// not iterated (SPEC §3), reading `marked` as it was on entry, so the result does
/// not depend on the order of the faces.
/// \return the number of edges it marked.
/// Complexity: O(F) time, one extra byte per edge while it runs.
std::size_t dilate_marks(const Mesh& in, const Connectivity& c, std::vector<std::uint8_t>& marked);

}  // namespace meshpost::detail
