// SPDX-License-Identifier: Apache-2.0
// summarize() (meshpost/inspect.h): the counts `meshpost info` prints, from the
// refiner's own connectivity (SPEC §1) and flatness test (SPEC §3), so that info
// predicts what refine marks.
#include "meshpost/inspect.h"

#include "refine/connectivity.h"
#include "refine/flatness.h"

namespace meshpost {

MeshSummary summarize(const Mesh& mesh, double threshold, const RefineOptions& options) {
    MeshSummary s;
    s.vertices = mesh.vertex_count();
    s.faces = mesh.face_count();
    s.flatness.threshold = threshold;
    if (s.faces == 0 || !validate(mesh)) return s;
    s.has_connectivity = true;
    const detail::Connectivity c = detail::build_connectivity(mesh);
    s.edges = c.edge_count;
    s.boundary_edges = c.boundary_edges;
    s.nonmanifold_edges = c.nonmanifold_edges;
    s.nonmanifold_vertices = c.nonmanifold_vertices;
    for (std::uint32_t v = 0; v < c.vertex_count; ++v) {
        if (c.vertex_kind[v] == detail::VertexKind::Isolated)
            ++s.isolated_vertices;
        else
            ++s.valence_histogram[c.valence[v]];
    }
    s.flatness = detail::summarize_flatness(mesh, threshold, options, c);
    return s;
}

}  // namespace meshpost
