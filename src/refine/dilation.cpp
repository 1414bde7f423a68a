// SPDX-License-Identifier: Apache-2.0
// Neighbour dilation (SPEC §3, Cheang et al. 2000 §4.1): a face with one rough edge
// has its two other edges marked as well, one ring, read from the marks as given.
#include "refine/dilation.h"

namespace meshpost::detail {

std::size_t dilate_marks(const Mesh& in, const Connectivity& c, std::vector<std::uint8_t>& marked) {
    std::vector<std::uint8_t> grown = marked;
    const std::uint32_t nh = static_cast<std::uint32_t>(in.indices.size());
    for (std::uint32_t h = 0; h < nh; ++h) {
        if (!marked[c.edge_of[h]]) continue;
        grown[c.edge_of[next_corner(h)]] = 1;
        grown[c.edge_of[prev_corner(h)]] = 1;
    }
    std::size_t added = 0;
    for (std::uint32_t e = 0; e < c.edge_count; ++e) added += grown[e] && !marked[e];
    marked.swap(grown);
    return added;
}

}  // namespace meshpost::detail
