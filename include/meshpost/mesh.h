// SPDX-License-Identifier: Apache-2.0
// meshpost — the indexed triangle mesh.
//
// Flat arrays with 32-bit indices: positions, three vertex indices per triangle
// (counter-clockwise = front), and any number of attribute channels, each bound
// per vertex, per face or per corner (face-varying, with its own index per corner,
// as VRML's texCoordIndex and OpenSubdiv's face-varying channels).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshpost/result.h"

namespace meshpost {

struct Vec3f {
    float x = 0, y = 0, z = 0;
    friend bool operator==(const Vec3f&, const Vec3f&) = default;
};

inline constexpr std::uint32_t kInvalidIndex = ~std::uint32_t{0};

/// What an attribute channel means; decides how the refiner treats it.
enum class AttributeKind : std::uint8_t {
    Normal,    ///< unit vectors; recomputed (or renormalised) after refinement
    TexCoord,  ///< interpolated linearly along edges, never across a seam
    Color,     ///< interpolated linearly, stays within the input's range
    Tangent,   ///< xyzw; regenerated or interpolated+renormalised
    Joints,    ///< skin joint indices (carried from the nearer endpoint)
    Weights,   ///< skin weights, interpolated and renormalised to sum 1
    /// Integer identifiers (glTF _FEATURE_ID_n of EXT_mesh_features, integer custom
    /// attributes): never blended; a new vertex takes its edge's first endpoint's value.
    Id,
    /// A glTF morph target's per-vertex deltas, named "TARGET_<t>_POSITION",
    /// "TARGET_<t>_NORMAL" or "TARGET_<t>_TANGENT" (t: the target's index), per
    /// vertex: a new vertex gets the positions' butterfly stencil weights (same
    /// connectivity, weights summing to 1) under every rule set, so a constant delta
    /// stays itself and a linear one stays linear where the positions' stencil is.
    MorphDelta,
    Generic,  ///< anything else: interpolated linearly
};

/// How the values of a channel are attached to the mesh.
enum class Binding : std::uint8_t {
    PerVertex,  ///< values[v * components]; `indices` is empty
    PerFace,    ///< indices[f] selects a value for face f
    PerCorner,  ///< indices[3 * f + k] selects the value at corner k of face f
};

/// One attribute stream.
struct AttributeChannel {
    std::string name;  ///< e.g. "NORMAL", "TEXCOORD_0", "COLOR_0", "_CUSTOM"
    AttributeKind kind = AttributeKind::Generic;
    Binding binding = Binding::PerVertex;
    std::uint8_t components = 3;         ///< 1..4
    std::vector<float> values;           ///< value_count() * components floats
    std::vector<std::uint32_t> indices;  ///< see Binding

    std::size_t value_count() const noexcept {
        return components == 0 ? 0 : values.size() / components;
    }
    std::span<const float> value(std::size_t i) const noexcept {
        return {values.data() + i * components, components};
    }
};

/// How a mesh's positions were quantized, when the input says so (a Draco
/// attribute quantization transform) or the user does (--quantization, --cell).
/// A decoded coordinate c stands for every value within half a step of it: the
/// original lies in [c - step/2, c + step/2] on each axis (its quantization cell).
/// With a grid (`has_grid`), c = origin + q * step for an integer q, and the
/// original also lies in [origin, origin + range] (Draco quantizes the bounding box
/// of the values). Carried through the decoder sandbox; refinement does not keep it.
struct Quantization {
    double step = 0;               ///< grid step, the same on every axis; 0 = not quantized
    double origin[3] = {0, 0, 0};  ///< grid origin (Draco's min_values) if has_grid
    double range = 0;              ///< Draco's range: step * (2^bits - 1), if has_grid
    std::uint8_t bits = 0;         ///< quantization bits, 0 if the step was given directly
    bool has_grid = false;         ///< origin and range are known

    bool is_set() const noexcept { return step > 0; }
};

/// An indexed triangle mesh.
///
/// Invariants checked by validate(): indices.size() % 3 == 0, every index <
/// positions.size(), every attribute channel consistent with its binding.
struct Mesh {
    std::vector<Vec3f> positions;
    std::vector<std::uint32_t> indices;  ///< 3 per triangle, counter-clockwise
    std::vector<AttributeChannel> attributes;
    /// Position quantization, when known (see Quantization); used by restore().
    Quantization quantization;
    /// How far this surface lies from the surface it was made from, when its producer
    /// says so: the RMS distance (mesh units) between the original and the simplified
    /// mesh, recorded by `meshpost roundtrip` in the Draco file's metadata
    /// (`meshpost_source_error`); 0 = unknown. Refinement uses it (docs/algorithm.md §3c).
    double source_error = 0;

    std::size_t vertex_count() const noexcept { return positions.size(); }
    std::size_t face_count() const noexcept { return indices.size() / 3; }
    std::array<std::uint32_t, 3> face(std::size_t f) const noexcept {
        return {indices[3 * f], indices[3 * f + 1], indices[3 * f + 2]};
    }

    /// The first channel of a kind, or nullptr.
    const AttributeChannel* find(AttributeKind kind) const noexcept;
    AttributeChannel* find(AttributeKind kind) noexcept;
    /// The channel with this name, or nullptr.
    const AttributeChannel* find(std::string_view name) const noexcept;
};

/// Axis-aligned bounding box of a point set (empty mesh: min = max = 0).
struct Bounds {
    Vec3f min, max;
    double diagonal() const noexcept;
};
Bounds bounds(std::span<const Vec3f> points) noexcept;

/// Checks the invariants above and that every coordinate is finite.
/// \return an InvalidMesh error naming the first offending element.
Status validate(const Mesh& mesh);

/// Removes faces with a repeated vertex index (a a b); returns how many.
/// Attribute channels bound per face or corner are compacted with them.
std::size_t drop_index_degenerate_faces(Mesh& mesh);

/// What weld_vertices() did.
struct WeldReport {
    std::size_t vertices_before = 0, vertices_after = 0;
    std::size_t faces_dropped = 0;  ///< faces left with a repeated vertex
};

/// Merges vertices whose positions are within `eps` (Euclidean; 0 = equal
/// positions) and whose per-vertex attribute values are all equal, so that a
/// seam (two UVs at one point) stays open. Greedy in vertex order: a vertex joins
/// the lowest-numbered earlier kept vertex within reach, so the result does not
/// depend on anything but the mesh. Unreferenced vertices stay. Faces that end
/// with a repeated vertex are dropped (drop_index_degenerate_faces).
/// O(V + F) expected time.
/// \return Usage if eps is negative or not finite, or so small against the
///         coordinates that the grid cells would not fit in 62 bits.
Result<WeldReport> weld_vertices(Mesh& mesh, double eps);

/// Area-weighted per-vertex normals of the geometry (unit length; zero-area
/// neighbourhoods give (0,0,1)).
std::vector<Vec3f> vertex_normals(const Mesh& mesh);

/// Recomputes every Normal channel of the mesh from its geometry, in the
/// channel's own binding. Corners whose faces meet at more than
/// `crease_angle` radians around a vertex get separate normals when the channel
/// is per corner.
void recompute_normals(Mesh& mesh, float crease_angle = 3.14159265f);

}  // namespace meshpost
