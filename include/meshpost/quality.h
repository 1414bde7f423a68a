// meshpost — surface distance between two meshes (Hausdorff, mean, RMS, normal
// deviation), the measure of what refinement and compression cost.
//
// Method (as Metro / MeshLab's "Hausdorff Distance" filter, Cignoni et al. 1998):
// one surface is sampled densely and uniformly by area, and every sample's exact
// closest point on the other surface (closest point on a triangle, Ericson 2005
// §5.1.5) is found through an AABB tree. Both directions are measured; the
// symmetric Hausdorff distance is the larger of the two maxima.
#pragma once

#include <cstddef>
#include <cstdint>

#include "meshpost/mesh.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"

namespace meshpost {

struct QualityOptions {
    /// Area-uniform samples on the sampled surface, per direction. 0 = automatic:
    /// clamp(10 x faces of the sampled mesh, 200'000, 1'000'000).
    std::size_t samples = 0;
    /// Also use every referenced vertex of the sampled mesh as a sample (as
    /// MeshLab's SampleVert). Vertex samples count for the maximum only; mean, RMS
    /// and normal deviation stay area-weighted.
    bool sample_vertices = true;
    /// Also place samples/4 points evenly along the face edges, by length (as
    /// MeshLab's SampleEdge; shared edges are walked once per face). For the
    /// maximum only, like vertex samples.
    bool sample_edges = true;
    /// Seed of the sampling; the same seed gives the same numbers, whatever the
    /// thread count.
    std::uint64_t seed = 1;
    /// Query threads; 0 = hardware concurrency.
    unsigned threads = 0;
};

/// Distances from the samples of one surface to the other surface.
struct DirectedDistance {
    double max = 0;   ///< one-sided Hausdorff distance (model units)
    double mean = 0;  ///< area-weighted mean distance
    double rms = 0;   ///< area-weighted root mean square distance
    /// Angle (degrees) between the sample's face normal and the normal of the
    /// face its closest point lies on (oriented: a flipped face gives 180).
    /// Samples whose closest face is degenerate are left out.
    double normal_mean_deg = 0;
    double normal_max_deg = 0;
    std::size_t area_samples = 0;    ///< area-uniform samples used
    std::size_t vertex_samples = 0;  ///< vertex samples used (max only)
    std::size_t edge_samples = 0;    ///< edge samples used (max only)
    /// How much the local search around the farthest samples added to `max`
    /// (hill climbing on the surface from the 32 farthest area/edge samples).
    double max_refinement = 0;
};

/// The comparison of A (the reference) with B.
struct QualityReport {
    std::size_t vertices_a = 0, faces_a = 0;
    std::size_t vertices_b = 0, faces_b = 0;
    /// Bounding-box diagonal of A: the unit of every `*_rel` value.
    double diagonal = 0;
    DirectedDistance a_to_b;     ///< samples on A, closest points on B
    DirectedDistance b_to_a;     ///< samples on B, closest points on A
    double hausdorff = 0;        ///< max(a_to_b.max, b_to_a.max)
    double mean = 0;             ///< average of the two directed means
    double rms = 0;              ///< sqrt of the average of the two directed mean squares
    double normal_mean_deg = 0;  ///< average of the two directions
    double normal_max_deg = 0;   ///< max of the two directions
    double seconds = 0;          ///< wall time of compare()

    /// A value divided by the diagonal of A (0 if A is a point).
    double rel(double value) const noexcept { return diagonal > 0 ? value / diagonal : 0; }
};

/// Compares two triangle meshes.
/// \pre both meshes pass validate() and have at least one face of non-zero area.
/// \return InvalidMesh (naming "A" or "B") if a precondition fails.
/// Complexity: O((F_a + F_b) log F + S log F) for S samples per direction.
Result<QualityReport> compare(const Mesh& a, const Mesh& b, const QualityOptions& options = {});

/// Compares the union of all triangle shapes of two scenes, each instance placed
/// by its node's world transform: flatten(scene, {.keep_attributes = false}) (scene.h).
Result<QualityReport> compare(const Scene& a, const Scene& b, const QualityOptions& options = {});

}  // namespace meshpost

namespace meshpost {

/// Options of check_hard_surface().
struct HardSurfaceOptions {
    /// An edge is hard (a crease) where the shading normals of its two faces differ
    /// by more than seam_angle_deg at one of its ends (a normal seam), or, in a part
    /// without normals, where the dihedral angle exceeds crease_angle_deg.
    double seam_angle_deg = 1;
    double crease_angle_deg = 30;
    /// An input hard edge point counts as kept when an output hard edge passes
    /// within this distance (relative to the input's diagonal).
    double crease_tolerance = 1e-3;
    /// Area samples on the refined surface for the texture check.
    std::size_t uv_samples = 200'000;
    QualityOptions distance;  ///< for the compare() of the whole scenes
};

/// How refinement changed a scene it was given as is (issue 19, criteria 4 and 5).
/// Parts are the shape instances (a shape placed by a node), in scene order; the
/// refined scene must have the same parts.
struct HardSurfaceReport {
    QualityReport distance;  ///< compare(input, refined) over the flattened scenes
    std::size_t parts = 0;
    /// Largest bounding-box growth of a part: per axis, how far the refined part's
    /// box reaches past the input part's on both sides together, over the input
    /// part's box diagonal; the maximum over the axes and parts.
    double max_part_growth = 0;
    std::string worst_part;  ///< "shape name #instance" of that part
    /// Hard edges (see HardSurfaceOptions): their total length in the input, and
    /// the length of it along which the refined part still has a hard edge.
    double input_hard_length = 0, kept_hard_length = 0;
    std::size_t input_hard_edges = 0, output_hard_edges = 0;
    /// Texture sliding: at area samples of the refined surface, the distance in UV
    /// units between the refined texture coordinate and the input's at the closest
    /// input point (same part, first TexCoord channel). Parts without texture
    /// coordinates on both sides are left out (uv_samples_used = 0: none had them).
    std::size_t uv_samples_used = 0;
    double uv_mean = 0, uv_p95 = 0, uv_max = 0;
    /// Flat faces (criterion 5): input faces joined across coplanar edges into
    /// regions of 2 or more faces; every refined vertex that is not an input vertex,
    /// whose closest input point is on such a region and not on an edge where the
    /// region meets a curved neighbour smoothly, is measured by its distance from
    /// the region's plane (relative to the input's diagonal).
    std::size_t flat_vertices = 0;
    double flat_max_rel = 0;
    std::size_t flat_above_1e6 = 0;  ///< of those, farther than 1e-6 of the diagonal
};

/// Measures `refined` against `input` (see HardSurfaceReport).
/// \return InvalidMesh when the scenes do not have the same parts or a part is
///         invalid.
Result<HardSurfaceReport> check_hard_surface(const Scene& input, const Scene& refined,
                                             const HardSurfaceOptions& options = {});

}  // namespace meshpost
