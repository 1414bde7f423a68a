// SPDX-License-Identifier: Apache-2.0
// meshpost — adaptive modified-butterfly refinement (Cheang, Dong, Li, Kuo 2000).
//
// Positions follow SPEC.md §2 (modified butterfly, Zorin-Schröder-Sweldens 1996),
// §3 (selective subdivision of rough edges, neighbour dilation, 1→2/1→3/1→4 splits)
// and §4 (tension factor). Old vertices are never moved. Attribute channels are
// interpolated on their own connectivity (SPEC §5): never across a seam.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "meshpost/mesh.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"

namespace meshpost {

/// Tension factor parameters (SPEC §4): t_E = 1 if b_E <= a, else C * alpha^(-b_E).
struct Tension {
    bool enabled = true;
    double a = 0.2;
    double c = 0.8;
    double alpha = 5.0;

    /// The "sharp" preset: keeps sharp features sharper (smaller a, larger alpha).
    static Tension sharp() noexcept { return Tension{true, 0.05, 0.8, 20.0}; }
    static Tension off() noexcept { return Tension{false, 0.2, 0.8, 5.0}; }
};

/// How texture coordinates and colours get their values at new vertices (SPEC §5).
enum class AttributeInterpolation : std::uint8_t {
    /// The mean of the edge's two endpoint values, on the channel's own side of a seam.
    Linear,
    /// The position's butterfly stencil weights (same rule, same tension), where every
    /// vertex of the faces around both endpoints has one value in the channel (the
    /// stencil lies inside one chart); elsewhere, and at a seam, Linear. Colours are
    /// clamped to [0, 1]. A per-corner side whose two endpoints share one value keeps it.
    Butterfly,
};

/// Which rules adaptive refinement follows (docs/algorithm.md).
enum class RefineRules : std::uint8_t {
    /// The paper's rules exactly as SPEC.md §2-§4 gives them (reproduces its Table 1).
    Paper,
    /// The default: SPEC.md's rules plus feature rules (docs/algorithm.md): edges with a
    /// dihedral angle above feature_angle, normal seams and cut edges are creases
    /// refined with the 4-point rule along the crease; crease and boundary vertices
    /// where the curve turns by more than feature_angle are corners, never smoothed
    /// across; every new point lies within offset_slack times the sagitta of the
    /// circular arc over its edge from the edge midpoint; per-corner normals keep the
    /// input's smoothing groups. Ignored when `uniform` (plain modified butterfly).
    Features,
};

struct RefineOptions {
    /// Number of subdivision levels.
    int levels = 2;
    /// Per-level flatness thresholds: an edge with n1·n2 > t is flat and not split.
    /// A level past the end reuses the last value. Ignored when `uniform`. The default
    /// is the feature rules' schedule (docs/algorithm.md: 0.75 at every level, chosen by
    /// measurement); the paper's is 0.75, 0.85, 0.90 (paper()).
    std::vector<double> thresholds{0.75};
    /// Split every edge (plain modified butterfly, 1→4 per level; tension as set, no
    /// feature rules).
    bool uniform = false;
    /// Adaptive refinement's rules: the paper's, or those plus feature rules.
    RefineRules rules = RefineRules::Features;
    /// Features: the dihedral angle (radians) above which an interior edge is a crease,
    /// and the turning angle above which a crease or boundary vertex is a corner. A
    /// shape's own creaseAngle (VRML/X3D) replaces it unless feature_angle_from_shape
    /// is false.
    float feature_angle = 0.87266463f;  // 50 degrees
    /// Take a shape's creaseAngle as feature_angle (true), or keep the value set here
    /// (false: the CLI clears it when --feature-angle is given). options_for_shape().
    bool feature_angle_from_shape = true;
    /// Features: a new point lies within offset_slack * (L/2) * tan(phi/4) of its edge's
    /// midpoint (L the edge length, phi the angle between the endpoints' normals, or the
    /// curve's turning angle on a crease or boundary): the sagitta of the circular arc
    /// with those end tangents, times the slack.
    double offset_slack = 1.0;
    /// Features: how far (absolute, in the mesh's units) the decoded positions may be
    /// from the original's; 0 = take the mesh's own quantization step (Mesh::quantization,
    /// e.g. a Draco file's) where it has one; negative = unknown. When known, a new
    /// point also lies within error_slack * position_error of its edge's midpoint: an
    /// offset larger than the decoded mesh's own error is harm wherever the original is
    /// the decoded mesh's connectivity (docs/algorithm.md §3).
    double position_error = 0;
    /// Features: see position_error; < 0 = no such bound. 0.1 by measurement on the
    /// quality suite (docs/algorithm.md §3): 0.25 left the knight at 1.06x RMS.
    double error_slack = 0.1;
    /// Features: how far (mesh units, RMS) the input lies from the surface it was made
    /// from, when known: 0 = the mesh's own Mesh::source_error (`meshpost roundtrip`
    /// records its simplification's error in the Draco file); negative = ignore it.
    /// A source error of at least source_min_steps quantization steps (without a known
    /// step, those of a 14-bit grid over the bounding box) means the input was
    /// simplified, and the decimated schedule applies (docs/algorithm.md §3c): level 1
    /// splits every edge (unless thresholds_from_source is false), no tension (unless
    /// tension_from_source is false), the feature angle becomes decimated_feature_angle
    /// if feature_angle_from_shape is still true (the CLI clears it for --feature-angle,
    /// options_for_shape() after a shape's creaseAngle), and a new point lies within
    /// max(error_slack * position_error, source_slack * source_error) of its edge's
    /// midpoint. Values by measurement on the quality suite (docs/quality.md).
    double source_error = 0;
    double source_min_steps = 0.25;
    double source_slack = 3.0;
    float decimated_feature_angle = 1.22173048f;  // 70 degrees
    /// Set by the decimated schedule to the feature angle it replaces: an interior
    /// edge whose dihedral angle is above it keeps its offset within error_slack *
    /// position_error (§3a) where the step is known. 0 = no such edges.
    float soft_feature_angle = 0;
    /// The decimated schedule may replace the thresholds (level 1: every edge) and
    /// turn tension off; the CLI clears these when --thresholds, or --tension, --sharp
    /// or --no-tension, are given.
    bool thresholds_from_source = true;
    bool tension_from_source = true;
    /// Mark every edge of the faces next to a marked edge (paper §4.1). One pass.
    bool dilate = true;
    /// The 10-point stencil parameter w (0 = classic 8-point butterfly).
    double w = 0.0;
    Tension tension;
    /// Stencils at vertices of higher valence use the averaged fallback (valence
    /// rule at the other endpoint or the edge midpoint) and are reported.
    std::uint32_t max_stencil_valence = 4096;
    /// Checked before each level is allocated (uniform growth is 4^L).
    std::uint64_t max_output_faces = 20'000'000;
    /// Recompute normal channels from the refined geometry (else interpolate and
    /// renormalise the input's normals).
    bool recompute_normals = true;
    /// Crease angle (radians) used when normals are recomputed per corner, and by
    /// keep_creases. A shape's own creaseAngle (VRML/X3D) replaces it unless
    /// crease_angle_from_shape is false.
    float crease_angle = 3.14159265f;
    /// Take a shape's creaseAngle as crease_angle (true), or keep the value set here
    /// (false: the CLI clears it when --crease-angle is given). options_for_shape().
    bool crease_angle_from_shape = true;
    /// Refine crease edges like boundaries, with the 4-point rule on each side, so
    /// that a crease stays a crease. Crease edges: dihedral angle above crease_angle,
    /// or a seam of a per-corner Normal channel. They are always split.
    bool keep_creases = false;
    /// Texture coordinate and colour interpolation at new vertices.
    AttributeInterpolation attribute_interpolation = AttributeInterpolation::Butterfly;
    /// Regenerate Tangent channels (glTF TANGENT, xyzw) from the refined positions,
    /// normals and first texture coordinates (per-vertex sums of triangle tangents,
    /// Gram-Schmidt against the normal, w = handedness ±1). Else, and when the mesh has
    /// no normal or texture coordinates to derive them from, tangents are interpolated
    /// and renormalised.
    bool regenerate_tangents = true;
    /// Threads inside one level (0 = hardware concurrency): a uniform level's edge
    /// points and faces are split in contiguous face ranges (docs/benchmarks.md).
    /// The result is the same for any count; levels under 65,536 faces use one.
    unsigned threads = 1;
    /// Called after each level with its number (for progress display); may be
    /// called from several threads when shapes are refined in parallel.
    std::function<void(int level)> on_level;

    /// The paper's adaptive refinement exactly as SPEC.md gives it: RefineRules::Paper,
    /// thresholds 0.75, 0.85, 0.90, tension on, linear texture coordinates.
    static RefineOptions paper() {
        RefineOptions o;
        o.rules = RefineRules::Paper;
        o.thresholds = {0.75, 0.85, 0.90};
        o.attribute_interpolation = AttributeInterpolation::Linear;
        return o;
    }
};

/// What one level did.
struct LevelStats {
    int level = 0;
    double threshold = 0;           ///< >1 for uniform
    std::size_t edges = 0;          ///< edges of the level's input
    std::size_t edges_marked = 0;   ///< rough edges (tau <= threshold)
    std::size_t edges_dilated = 0;  ///< added by neighbour dilation
    std::size_t faces_kept = 0;     ///< faces with no split edge
    std::size_t faces_1to2 = 0, faces_1to3 = 0, faces_1to4 = 0;
    std::size_t vertices_in = 0, vertices_out = 0;
    std::size_t faces_in = 0, faces_out = 0;
    std::size_t boundary_edges = 0;     ///< incl. non-manifold and orientation cuts
    std::size_t nonmanifold_edges = 0;  ///< edges with 3+ faces or opposing faces
    std::size_t tension_edges = 0;      ///< edges where the tension factor acted
    std::size_t fallback_edges = 0;     ///< edges computed with a documented fallback
    std::size_t crease_edges = 0;       ///< manifold edges cut as creases (features, keep_creases)
    std::size_t bounded_edges = 0;      ///< new points the feature rules' offset bound moved
    /// The level's connectivity was derived from the level before's (which split
    /// every edge of a clean mesh of 87,382 faces or more), not built.
    bool connectivity_derived = false;
    double seconds = 0;
};

struct RefineStats {
    std::vector<LevelStats> levels;
    Diagnostics diagnostics;  ///< repairs and notes (non-manifold cuts, fallbacks)
};

struct Refined {
    Mesh mesh;
    RefineStats stats;
};

/// Refines a triangle mesh.
/// \pre validate(mesh) succeeds (indices in range, finite coordinates).
/// \return InvalidMesh if the precondition fails, LimitExceeded if a level would
///         exceed options.max_output_faces, Usage for bad options.
/// Complexity: O(F) time and memory per level.
Result<Refined> refine(const Mesh& mesh, const RefineOptions& options = {});

/// The flatness test of a level (SPEC §3) on a mesh, as refine() applies it at level 1.
struct FlatnessSummary {
    double threshold = 0;
    std::size_t edges = 0;           ///< all edges
    std::size_t interior_edges = 0;  ///< manifold edges with two faces (creases included)
    std::size_t rough_edges = 0;     ///< edges refine marks before dilation (all kinds)
    /// Interior edges' n1·n2 in 10 bins over [-1, 1].
    std::vector<std::size_t> histogram = std::vector<std::size_t>(10, 0);
};

/// What refine() with `options` would mark at level 1 before neighbour dilation, with
/// `threshold` as the level's threshold. rough_edges equals LevelStats::edges_marked of
/// refine(mesh, options) with dilate = false and thresholds = {threshold}.
/// \pre validate(mesh) succeeds.
FlatnessSummary summarize_flatness(const Mesh& mesh, double threshold,
                                   const RefineOptions& options = {});

/// Per-shape outcome of refining a scene.
struct ShapeRefineReport {
    std::size_t shape = 0;
    bool refined = false;  ///< false for non-triangle shapes (passed through)
    std::size_t faces_in = 0, faces_out = 0, vertices_in = 0, vertices_out = 0;
    RefineStats stats;
};

struct SceneRefined {
    Scene scene;
    std::vector<ShapeRefineReport> shapes;
};

/// `options` as refine(scene) applies them to shape `s`: the shape's creaseAngle
/// (VRML/X3D) as feature_angle and crease_angle, each unless its *_from_shape flag is
/// false. `meshpost info` uses it too, so that it predicts what refine marks.
RefineOptions options_for_shape(const RefineOptions& options, const Shape& s);

/// Refines every triangle shape of a scene (each once, however often it is
/// referenced); other shapes pass through unchanged with a note. Shapes run on up
/// to `threads` threads (0 = hardware concurrency); the result does not depend on
/// the thread count. A shape's creaseAngle, when present, is used for its normals.
///
/// \return the first shape's error (by shape order) if any shape fails.
Result<SceneRefined> refine(const Scene& scene, const RefineOptions& options, unsigned threads = 1);

}  // namespace meshpost
