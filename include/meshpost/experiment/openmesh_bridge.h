// meshpost <-> OpenMesh bridge for OpenMesh users. This is the one public header
// that includes a third-party library; include it only where OpenMesh is wanted.
// Implemented in one translation unit (src/experiment/openmesh_bridge.cpp), in the
// meshpost::experiment target.
#pragma once

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include "meshpost/mesh.h"
#include "meshpost/result.h"

namespace meshpost {

using OpenMeshTriMesh = OpenMesh::TriMesh_ArrayKernelT<>;

/// Copies positions and faces (and per-vertex normals/colours/UVs when present).
/// OpenMesh cannot hold non-manifold faces: those it refuses are counted in
/// `rejected_faces` (if given) and not copied.
OpenMeshTriMesh to_openmesh(const Mesh& mesh, std::size_t* rejected_faces = nullptr);

/// Copies positions and triangle faces (vertex indices keep OpenMesh's order).
Mesh from_openmesh(const OpenMeshTriMesh& mesh);

}  // namespace meshpost
