// SPDX-License-Identifier: Apache-2.0
// Internal: a mesh made ready for a GPU before the glTF writer encodes it (issue #21):
// normals where it has none, and triangles and vertices in the order meshoptimizer's
// vertex cache and vertex fetch optimizers give (as gltfpack does).
#pragma once

#include <cstddef>

#include "meshpost/mesh.h"

namespace meshpost::detail {

struct GpuMeshOptions {
    /// Add a NORMAL channel to a triangle mesh that has none: per corner, smooth
    /// across edges whose faces meet below `normal_crease_angle`, split above it.
    bool add_normals = true;
    /// The refiner's default feature angle (RefineOptions::feature_angle, 50 degrees):
    /// the edges it treats as creases are the edges the normals are split at.
    float normal_crease_angle = 0.87266463f;
    /// Reorder triangles for the post-transform vertex cache and vertices for fetch.
    bool optimize_order = true;
};

struct GpuMeshStats {
    bool normals_added = false;
    bool reordered = false;
};

/// Whether prepare_for_gpu would change `mesh` under `options`.
bool needs_gpu_preparation(const Mesh& mesh, const GpuMeshOptions& options);

/// A copy of `mesh` with normals added and its order optimized, per `options`. Faces,
/// positions and every attribute value are kept; only their order changes (each face's
/// corners stay in order, so winding is unchanged), and per-face/per-corner channel
/// indices follow their faces. Meshes with unreferenced vertices keep them at the end.
/// \pre validate(mesh) holds.
Mesh prepare_for_gpu(const Mesh& mesh, const GpuMeshOptions& options, GpuMeshStats& stats);

}  // namespace meshpost::detail
