// meshpost — mesh simplification to a target face count (the "encoder side" of
// the round-trip experiment: a low-resolution mesh that the refiner enlarges).
#pragma once

#include <cstddef>

#include "meshpost/mesh.h"
#include "meshpost/result.h"

namespace meshpost {

struct SimplifyOptions {
    /// Faces to keep (the decimater stops at or just below it, or earlier when no
    /// legal collapse is left).
    std::size_t target_faces = 1000;
    /// Merge vertices with bit-identical positions first, so that seams of a
    /// file's attributes do not become holes the decimater must keep.
    bool weld = true;
    /// Refuse a collapse that turns a face's normal by more than this (degrees);
    /// 0 = no limit (faces may flip). OpenMesh ModNormalFlippingT.
    double max_normal_deviation_deg = 60;
    /// Refuse a collapse that leaves a triangle with an aspect ratio (longest
    /// edge over height, roughly) above this; 0 = no limit. OpenMesh
    /// ModAspectRatioT. Slivers make butterfly subdivision ripple.
    double min_aspect_ratio = 0;
};

struct Simplified {
    Mesh mesh;  ///< positions and triangles only (attributes and unreferenced vertices dropped)
    std::size_t refused_faces = 0;  ///< non-manifold faces OpenMesh could not hold (dropped)
    std::size_t welded_vertices = 0;
    double seconds = 0;
};

/// Quadric-error edge collapse (Garland and Heckbert 1997) through OpenMesh's
/// DecimaterT with ModQuadricT.
/// \pre validate(mesh) succeeds.
/// \return InvalidMesh if it fails or if OpenMesh refuses every face.
Result<Simplified> simplify(const Mesh& mesh, const SimplifyOptions& options = {});

}  // namespace meshpost
