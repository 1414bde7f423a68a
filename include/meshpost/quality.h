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
