// SPDX-License-Identifier: Apache-2.0
// Internal: draco::Mesh <-> meshpost::Mesh, shared by the .drc, glTF and simple
// mesh (OBJ/PLY/STL) adapters.
//
// Draco stores a mesh as points (one per unique combination of attribute values)
// and per-attribute value tables with a point -> value mapping. meshpost welds by
// position: a meshpost vertex is a position *value*, so points that Draco split at
// a UV or normal seam become one vertex, and the other attributes become per-corner
// channels where their mapping disagrees with the positions'.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace draco {
class Mesh;
}

namespace meshpost::detail {

/// The Draco geometry metadata entry (a double) that holds Mesh::source_error.
inline constexpr std::string_view kSourceErrorKey = "meshpost_source_error";

struct FromDracoOptions {
    /// Merge position values that are bit-identical (Draco seam points in a .drc,
    /// STL triangle soup) so that connectivity sees one vertex; reported as a Repair.
    bool weld_duplicate_positions = false;
    /// Report a weld as a Repair diagnostic (off when the caller reports it itself).
    bool report_weld = true;
    /// Words used in messages, e.g. "Draco", "STL".
    std::string what = "Draco";
};

/// Converts a decoded Draco mesh. Positions and other attributes are read through
/// Draco's ConvertValue (dequantized/normalized to float). Attributes with more than
/// 4 components are reported as a Loss. Counts are checked against ctx's limits.
/// \return Parse error if there is no POSITION attribute or an index is out of range.
Result<Mesh> mesh_from_draco(const draco::Mesh& in, const ReadContext& ctx,
                             const FromDracoOptions& options = {});

struct ToDracoOptions {
    /// Emit a point for every vertex no face uses (OBJ/PLY keep them; Draco's mesh
    /// coder drops them anyway).
    bool keep_unreferenced_vertices = true;
    /// Give TANGENT, JOINTS and WEIGHTS attributes "name" metadata: the Draco
    /// bitstream stores those types as GENERIC, and the .drc reader restores the
    /// kind from the name (raw .drc output).
    bool name_extended_types = false;
    /// Key a corner's point by the *values* of its per-face/per-corner channels
    /// rather than their indices, so that corners whose values are bit-identical
    /// share one point (glTF output, issue #21: refinement gives each new corner its
    /// own value index, and the output was a triangle soup).
    bool weld_equal_values = false;
};

/// Converts a meshpost mesh for Draco's encoders. Each corner becomes the point of
/// its unique (position, attribute indices...) combination, numbered by vertex (a
/// mesh without seams gets point i = vertex i); per-vertex channels
/// share the positions' mapping. Channels map to NORMAL, TEX_COORD, COLOR, TANGENT,
/// JOINTS, WEIGHTS or GENERIC (with a "name" metadata entry), all float32.
/// \return InvalidMesh if validate(mesh) fails.
Result<std::unique_ptr<draco::Mesh>> mesh_to_draco(const Mesh& mesh,
                                                   const ToDracoOptions& options = {});

/// The points Draco's encoders see for `mesh` (mesh_to_draco's split, also used by
/// the PLY writer): each corner's point is its unique (vertex, value index of each
/// of `channels`) tuple, numbered vertex by vertex (the points of vertex 0 first,
/// in corner order); with `keep_unreferenced_vertices`, a vertex no face uses gets
/// one point (value index v for a per-vertex channel, else 0). `canon[i]`, when
/// given and not empty, renumbers channel i's value indices first.
struct PointSplit {
    std::vector<std::uint32_t> point_vertex;  ///< point -> vertex
    std::vector<std::uint32_t> point_idx;     ///< channels.size() value indices per point
    std::vector<std::uint32_t> corner_point;  ///< corner -> point
};
PointSplit split_points(const Mesh& mesh, std::span<const AttributeChannel* const> channels,
                        bool keep_unreferenced_vertices,
                        std::span<const std::vector<std::uint32_t>> canon = {});

/// For a mesh decoded with Decoder::SetSkipAttributeTransform(POSITION): replaces a
/// quantized POSITION attribute by its float values, computed by Draco's own inverse
/// transform (so bit-identical to a plain decode), and returns the quantization grid
/// (bits, min_values as origin, range). A POSITION without a quantization transform
/// is left as it is and gives Quantization{} (not set).
/// \return Parse error if the transform data is malformed.
Result<Quantization> dequantize_positions(draco::Mesh& mesh, const ReadContext& ctx);

/// The number of vertices no face references.
std::size_t count_unreferenced_vertices(const Mesh& mesh);

}  // namespace meshpost::detail
