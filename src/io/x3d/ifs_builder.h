// SPDX-License-Identifier: Apache-2.0
// IndexedFaceSet fields -> Mesh, shared by the classic (VRML97 / X3D classic) and
// the X3D XML readers: -1 splitting, ccw FALSE reversal, polygon triangulation
// (fan when convex, ear clipping otherwise), and the VRML attribute bindings mapped
// exactly onto Binding::PerVertex / PerFace / PerCorner.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

/// One of normal / color / texCoord with its index field and per-vertex flag.
struct IfsChannel {
    bool present = false;
    std::string node_type;  ///< "Normal", "Color", "ColorRGBA", "TextureCoordinate"
    std::string node_name;  ///< DEF name, for messages
    std::uint8_t components = 3;
    std::vector<float> values;
    std::vector<std::int32_t> index;  ///< normalIndex / colorIndex / texCoordIndex
    bool per_vertex = true;           ///< normalPerVertex / colorPerVertex (texCoord: always)
};

/// The fields of an IndexedFaceSet (other X3D triangle sets are converted to it).
struct IfsInput {
    std::string node_type = "IndexedFaceSet";
    bool has_coord = false;
    std::string coord_name;  ///< DEF name of the Coordinate, for messages
    std::vector<Vec3f> points;
    std::vector<std::int32_t> coord_index;
    bool ccw = true;
    bool convex = true;
    IfsChannel normal, color, texcoord;
    /// Where element `i` of index field `field` ("coordIndex", "colorIndex", ...)
    /// is in the source; may be empty (then `where` is used).
    std::function<SourceLocation(std::string_view field, std::size_t i)> locate;
    SourceLocation where;  ///< the node itself
};

/// Shape::extras_json from the X3D readers: the DEF names of the Normal, Color and
/// TextureCoordinate nodes of a face set (`{"x3d_def":{"normal":"N",...}}`, "" if none),
/// so that the writers DEF them again and ROUTEs to them (a NormalInterpolator's) keep
/// their targets.
std::string channel_defs_json(const IfsInput& in);
/// The DEF name kept for "normal", "color" or "texCoord" ("" if none).
std::string channel_def(const std::string& extras_json, std::string_view field);

/// Builds the triangle mesh. Errors (ErrorCode::Parse) name the field, the
/// position, the value and the count it exceeds, at the element's location.
/// Polygons with fewer than 3 vertices are dropped and reported as a Repair.
/// Attribute names: "NORMAL", "COLOR_0", "TEXCOORD_0".
Result<Mesh> build_ifs_mesh(const IfsInput& in, const ReadContext& ctx);

/// Triangulates one polygon given by `corners` (indices into `points`), appending
/// triangles of positions 0..corners.size()-1 to `out`. Fan if `convex`, else ear
/// clipping; returns false if ear clipping had to fall back to a fan.
bool triangulate_polygon(const std::vector<Vec3f>& points,
                         const std::vector<std::uint32_t>& corners, bool convex,
                         std::vector<std::uint32_t>& out);

/// X3D node kinds both readers dispatch on (X3D 10.4 grouping, 11.3 rendering).
bool is_grouping(std::string_view type);
bool is_mesh_geometry(std::string_view type);
/// HAnimHumanoid, HAnimJoint, HAnimSegment, HAnimSite: read as grouping nodes (their Shapes
/// are refined); their other fields are kept as text (a Humanoid's skin stays unrefined).
bool is_hanim_group(std::string_view type);
/// "skeleton" for HAnimHumanoid, "children" for the others.
std::string_view hanim_children_field(std::string_view type);

/// Geometry nodes seen inside text that is kept as written (a PROTO body, an H-Anim or
/// unknown node): both readers warn with unrefined_message, so none stays unrefined silently.
struct UnrefinedGeometry {
    std::size_t containers = 0, geometry = 0;
    SourceLocation where;
};
std::string unrefined_message(const std::string& container, const UnrefinedGeometry& u);

/// The X3D triangle sets other than IndexedFaceSet (IndexedTriangleSet, TriangleSet,
/// Indexed/TriangleFanSet, Indexed/TriangleStripSet) as an IFS coordIndex with -1
/// separators in `in.coord_index` (X3D 11.3.x); per-face colours and normals then
/// apply per triangle, as X3D defines for these nodes. `index_map` gets, for each
/// coordIndex entry, the position in the node's own `index` (or point) numbering,
/// for error locations. `counts` is fanCount / stripCount. Trailing values of an
/// IndexedTriangleSet are dropped and reported (Repair); a count below 3 or past
/// the points is a Parse error at `at`.
Status convert_triangle_set(const std::string& type, IfsInput& in,
                            const std::vector<std::int32_t>& index,
                            const std::vector<std::int32_t>& counts, const SourceLocation& at,
                            std::vector<std::size_t>& index_map, const ReadContext& ctx);

}  // namespace meshpost::detail
