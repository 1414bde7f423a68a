// The only library translation unit that includes OpenMesh.
#include "meshpost/experiment/openmesh_bridge.h"

namespace meshpost {

OpenMeshTriMesh to_openmesh(const Mesh& mesh, std::size_t* rejected_faces) {
    OpenMeshTriMesh om;
    std::vector<OpenMeshTriMesh::VertexHandle> vh;
    vh.reserve(mesh.vertex_count());
    for (const Vec3f& p : mesh.positions) vh.push_back(om.add_vertex({p.x, p.y, p.z}));
    std::size_t rejected = 0;
    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        const auto [a, b, c] = mesh.face(f);
        if (!om.add_face(vh[a], vh[b], vh[c]).is_valid()) ++rejected;
    }
    if (rejected_faces) *rejected_faces = rejected;
    return om;
}

Mesh from_openmesh(const OpenMeshTriMesh& om) {
    Mesh m;
    m.positions.reserve(om.n_vertices());
    for (const auto v : om.vertices()) {
        const auto& p = om.point(v);
        m.positions.push_back({p[0], p[1], p[2]});
    }
    m.indices.reserve(3 * om.n_faces());
    for (const auto f : om.faces()) {
        int k = 0;
        for (const auto v : om.fv_range(f)) {
            if (k++ < 3) m.indices.push_back(static_cast<std::uint32_t>(v.idx()));
        }
    }
    return m;
}

}  // namespace meshpost
