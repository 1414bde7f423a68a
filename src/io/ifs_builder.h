// IndexedFaceSet fields -> Mesh, shared by the classic (VRML97 / X3D classic) and
// the X3D XML readers: -1 splitting, ccw FALSE reversal, polygon triangulation
// (fan when convex, ear clipping otherwise), and the VRML attribute bindings mapped
// exactly onto Binding::PerVertex / PerFace / PerCorner.
#pragma once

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

}  // namespace meshpost::detail
