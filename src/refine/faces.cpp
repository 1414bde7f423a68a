// SPDX-License-Identifier: Apache-2.0
// The faces of one level (SPEC §3 "Splits", paper Fig. 2): each parent's children by
// its pattern, or, when every edge splits, the 1→4 split without patterns, in blocks
// or on threads. It runs after the level's tables are given back (level.h): the
// indices are the level's largest array.
#include "refine/faces.h"

#include <algorithm>

#include "core/huge_pages.h"
#include "refine/parallel.h"
#include "refine/split.h"

namespace meshpost::detail {

void write_faces(const Mesh& in, const LevelWorkspace& ws, const SplitSize& size, unsigned threads,
                 std::vector<std::uint32_t>& out_indices) {
    const Connectivity& c = ws.conn;
    const std::size_t nf = in.face_count();
    // Not in.vertex_count(): a level 2+ gives its input's positions back before this.
    const std::uint32_t nv = ws.edge_vertex.nv;
    const bool all_marked = size.all_marked;
    out_indices.reserve(3 * size.out_faces);
    advise_huge_pages(out_indices);
    const unsigned face_chunks = all_marked ? chunk_count(nf, threads, kFacesPerThread) : 1;
    if (face_chunks > 1) {
        // The same children as below, face f's at 12 f: contiguous face ranges on
        // their own threads (the buffer is zero-filled first, then overwritten).
        out_indices.resize(12 * nf);
        std::uint32_t* dst = out_indices.data();
        const std::uint32_t* idx = in.indices.data();
        const std::uint32_t* edge_of = c.edge_of.data();
        run_chunks(face_chunks, nf, [&](unsigned, std::size_t f0, std::size_t f1) {
            for (std::size_t f = f0; f < f1; ++f) {
                const std::uint32_t* corner = idx + 3 * f;
                const std::uint32_t* edges = edge_of + 3 * f;
                const std::uint32_t m0 = nv + edges[0], m1 = nv + edges[1], m2 = nv + edges[2];
                const std::uint32_t children[12] = {corner[0], m0, m2,        m0, corner[1], m1,
                                                    m2,        m1, corner[2], m0, m1,        m2};
                std::copy(children, children + 12, dst + 12 * f);
            }
        });
    } else if (all_marked) {
        // All 1→4, as children_of(7): (0 3 5) (3 1 4) (5 4 2) (3 4 5).
        // Appended in blocks (the buffer is reserved), not resized and overwritten:
        // no pass of zeros over the level's largest array.
        constexpr std::size_t kBlock = 256;
        std::uint32_t block[12 * kBlock];
        for (std::size_t f0 = 0; f0 < nf; f0 += kBlock) {
            const std::size_t n = std::min(kBlock, nf - f0);
            std::uint32_t* o = block;
            for (std::size_t f = f0; f < f0 + n; ++f, o += 12) {
                const std::uint32_t* corner = in.indices.data() + 3 * f;
                const std::uint32_t* edges = c.edge_of.data() + 3 * f;
                const std::uint32_t m0 = nv + edges[0], m1 = nv + edges[1], m2 = nv + edges[2];
                const std::uint32_t children[12] = {corner[0], m0, m2,        m0, corner[1], m1,
                                                    m2,        m1, corner[2], m0, m1,        m2};
                std::copy(children, children + 12, o);
            }
            out_indices.insert(out_indices.end(), block, block + 12 * n);
        }
    } else {
        const EdgeVertices& edge_vertex = ws.edge_vertex;
        const std::vector<std::uint8_t>& pattern = ws.pattern;
        Child ch[4];
        for (std::size_t f = 0; f < nf; ++f) {
            const std::uint32_t* corner = in.indices.data() + 3 * f;
            const std::uint32_t* edges = c.edge_of.data() + 3 * f;
            const int n = children_of(pattern[f], ch);
            for (int k = 0; k < n; ++k)
                for (int j = 0; j < 3; ++j) {
                    const std::uint8_t code = ch[k].c[j];
                    out_indices.push_back(code < 3 ? corner[code] : edge_vertex[edges[code - 3]]);
                }
        }
    }
}

}  // namespace meshpost::detail
