// SPDX-License-Identifier: Apache-2.0
// Internal: the 1→2 / 1→3 / 1→4 splits of selective subdivision (SPEC §3 "Splits",
// paper Fig. 2): the level's size predicted from the marks, each face's pattern
// (with the 1→3 quad's shorter diagonal), and the children a pattern makes.
#pragma once

#include <cstdint>
#include <string>

#include "meshpost/refine.h"
#include "meshpost/result.h"
#include "refine/level.h"

namespace meshpost::detail {

/// Child faces of a parent are described by codes: 0..2 = parent corner k,
/// 3..5 = the new vertex on the parent's half-edge k-3 (from corner k-3 to k-2).
struct Child {
    std::uint8_t c[3];
};

/// pattern = mask of split half-edges (bits 0..2) | 8 if the 1→3 quad is cut
/// along its second diagonal. Writes up to 4 children; returns their count.
inline int children_of(std::uint8_t pattern, Child* out) {
    const int mask = pattern & 7;
    switch (mask) {
        case 0:
            out[0] = {{0, 1, 2}};
            return 1;
        case 7:
            out[0] = {{0, 3, 5}};
            out[1] = {{3, 1, 4}};
            out[2] = {{5, 4, 2}};
            out[3] = {{3, 4, 5}};
            return 4;
        case 1:
        case 2:
        case 4: {
            const std::uint8_t i = mask == 1 ? 0 : mask == 2 ? 1 : 2;
            const std::uint8_t a = i, b = (i + 1) % 3, cc = (i + 2) % 3, m = 3 + i;
            out[0] = {{a, m, cc}};
            out[1] = {{m, b, cc}};
            return 2;
        }
        default: {
            // Two split edges; i = the unsplit half-edge, from corner i to i+1.
            const std::uint8_t i = mask == 6 ? 0 : mask == 5 ? 1 : 2;
            // Rotate so that the unsplit edge is (c -> a): a = i+1, b = i+2, c = i.
            const std::uint8_t a = (i + 1) % 3, b = (i + 2) % 3, cc = i;
            const std::uint8_t m0 = 3 + a, m1 = 3 + b;  // on a->b and b->c
            out[0] = {{m0, b, m1}};
            if (pattern & 8) {
                out[1] = {{a, m0, cc}};
                out[2] = {{m0, m1, cc}};
            } else {
                out[1] = {{a, m0, m1}};
                out[2] = {{a, m1, cc}};
            }
            return 3;
        }
    }
}

/// The size of the level that splits the marked edges of `in`, checked against
/// options.max_output_faces and 32-bit indices before anything of that size is
/// allocated. \return LimitExceeded naming the level and the option to raise.
Result<SplitSize> plan_split(const Mesh& in, const Connectivity& c,
                             const std::vector<std::uint8_t>& marked, const RefineOptions& options,
                             int level);

/// Every face's pattern (children_of), in ws.pattern; counts the faces kept and
/// split 1→2, 1→3, 1→4 in `st`. The 1→3 quad is cut along its shorter diagonal,
/// which is why this runs after the edge points (`new_positions`: the level's
/// positions, the new vertices included). When every edge splits, the patterns are
/// all 7 and are stored only if the mesh has channels (they follow them).
void face_patterns(const Mesh& in, const SplitSize& size, const std::vector<Vec3f>& new_positions,
                   LevelWorkspace& ws, LevelStats& st);

}  // namespace meshpost::detail
