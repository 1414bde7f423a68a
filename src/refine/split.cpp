// SPDX-License-Identifier: Apache-2.0
// The splits of selective subdivision (SPEC §3 "Splits", paper Fig. 2): size
// prediction and limits, then per face 1→2 (new vertex joined to the opposite
// corner), 1→3 (the two new vertices joined, the quad cut along its shorter
// diagonal) or 1→4. Marks are per edge, so neighbours agree: no T-junctions.
#include "refine/split.h"

namespace meshpost::detail {
Result<SplitSize> plan_split(const Mesh& in, const Connectivity& c,
                             const std::vector<std::uint8_t>& marked, const RefineOptions& options,
                             int level) {
    const std::size_t nf = in.face_count();
    SplitSize s;
    if (options.uniform) {
        s.out_faces = 4 * std::uint64_t(nf);
        s.new_vertices = c.edge_count;
    } else {
        for (std::size_t f = 0; f < nf; ++f) {
            const int k = marked[c.edge_of[3 * f]] + marked[c.edge_of[3 * f + 1]] +
                          marked[c.edge_of[3 * f + 2]];
            s.out_faces += std::uint64_t(k) + 1;
        }
        for (const std::uint8_t m : marked) s.new_vertices += m;
    }
    s.all_marked = s.new_vertices == c.edge_count;
    if (s.out_faces > options.max_output_faces)
        return make_error(ErrorCode::LimitExceeded,
                          "level " + std::to_string(level) + " would make " +
                              std::to_string(s.out_faces) + " faces, over the limit of " +
                              std::to_string(options.max_output_faces) +
                              " (raise it with --max-output-faces)");
    if (in.vertex_count() + s.new_vertices >= kInvalidIndex || 3 * s.out_faces >= kInvalidIndex)
        return make_error(ErrorCode::LimitExceeded,
                          "level " + std::to_string(level) + " would pass 32-bit indices");
    return s;
}

void face_patterns(const Mesh& in, const SplitSize& size, const std::vector<Vec3f>& new_positions,
                   LevelWorkspace& ws, LevelStats& st) {
    const std::size_t nf = in.face_count();
    std::vector<std::uint8_t>& pattern = ws.pattern;
    if (size.all_marked) {
        st.faces_1to4 = nf;
        if (!in.attributes.empty()) pattern.assign(nf, 7);
        return;
    }
    const Connectivity& c = ws.conn;
    const std::vector<std::uint8_t>& marked = ws.marked;
    const EdgeVertices& edge_vertex = ws.edge_vertex;
    pattern.resize(nf);
    for (std::size_t f = 0; f < nf; ++f) {
        const std::uint32_t* corner = in.indices.data() + 3 * f;
        const std::uint32_t* edges = c.edge_of.data() + 3 * f;
        std::uint8_t p = 0;
        for (int k = 0; k < 3; ++k) p |= std::uint8_t(marked[edges[k]] << k);
        const int count = (p & 1) + ((p >> 1) & 1) + ((p >> 2) & 1);
        if (count == 2) {
            const int i = p == 6 ? 0 : p == 5 ? 1 : 2;
            const int a = (i + 1) % 3, b = (i + 2) % 3;
            const Vec3f& pa = in.positions[corner[a]];
            const Vec3f& pc = in.positions[corner[i]];
            const Vec3f& m0 = new_positions[edge_vertex[edges[a]]];
            const Vec3f& m1 = new_positions[edge_vertex[edges[b]]];
            const D3 d1 = sub(pa, m1), d2 = sub(m0, pc);
            if (dot(d2, d2) < dot(d1, d1)) p |= 8;  // shorter diagonal; ties keep a–m1
        }
        pattern[f] = p;
        switch (count) {
            case 0:
                ++st.faces_kept;
                break;
            case 1:
                ++st.faces_1to2;
                break;
            case 2:
                ++st.faces_1to3;
                break;
            default:
                ++st.faces_1to4;
                break;
        }
    }
}

}  // namespace meshpost::detail
