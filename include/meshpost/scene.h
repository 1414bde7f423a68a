// SPDX-License-Identifier: Apache-2.0
// meshpost — a scene: shapes (meshes with a material), nodes with transforms,
// materials and textures. Readers fill it, the refiner replaces the meshes,
// writers emit it. What a format needs beyond this is kept in `extras` or in a
// node's verbatim source so that nothing is lost on a same-format round trip.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "meshpost/format.h"
#include "meshpost/mesh.h"

namespace meshpost {

/// How a shape's elements are drawn. Only Triangles are refined.
enum class PrimitiveMode : std::uint8_t { Triangles, Points, Lines };

/// A texture image: the file it came from, and/or its bytes.
struct Texture {
    std::string name;
    std::string uri;                 ///< relative URI as found in the input ("" if embedded)
    std::string mime_type;           ///< "image/png", "image/jpeg", ...
    std::vector<std::uint8_t> data;  ///< embedded bytes (GLB, data: URI), may be empty
    bool repeat_s = true, repeat_t = true;
};

/// A material, the common ground of VRML Material and glTF PBR metallic-roughness.
struct Material {
    std::string name;
    std::array<float, 4> base_color{0.8f, 0.8f, 0.8f,
                                    1.0f};  ///< VRML diffuseColor + 1-transparency
    std::array<float, 3> emissive{0, 0, 0};
    std::array<float, 3> specular{0, 0, 0};                 ///< VRML specularColor
    float ambient_intensity = 0.2f;                         ///< VRML
    float shininess = 0.2f;                                 ///< VRML
    float metallic = 0.0f;                                  ///< glTF
    float roughness = 1.0f;                                 ///< glTF
    std::int32_t base_color_texture = -1;                   ///< index into Scene::textures
    std::uint32_t base_color_texcoord = 0;                  ///< TEXCOORD_n set used by that texture
    std::optional<std::array<float, 9>> texture_transform;  ///< 3x3 column-major UV transform
    bool double_sided = false;
    std::string alpha_mode = "OPAQUE";
    float alpha_cutoff = 0.5f;
    std::string extras_json;  ///< glTF material JSON to carry verbatim (extensions, extras)
};

/// A mesh with its appearance: a VRML Shape, or a glTF primitive.
struct Shape {
    std::string name;  ///< DEF name / glTF mesh name
    Mesh mesh;
    PrimitiveMode mode = PrimitiveMode::Triangles;
    std::int32_t material = -1;         ///< index into Scene::materials, -1: default
    bool solid = true;                  ///< VRML solid (back-face culling); glTF !doubleSided
    std::optional<float> crease_angle;  ///< VRML/X3D creaseAngle in radians, if given
    std::string source_node;            ///< "IndexedFaceSet", "TriangleSet", "glTF primitive", ...
    std::string extras_json;            ///< format-specific data carried verbatim
    /// DEF name of the VRML/X3D Coordinate node the mesh came from (""), re-emitted
    /// by the VRML/X3D writers so that passthrough nodes which USE it stay valid.
    std::string coord_name;
};

/// A transform. VRML: T * C * R * SR * S * -SR * -C. glTF: matrix, or T * R * S.
struct Transform {
    std::array<double, 3> translation{0, 0, 0};
    std::array<double, 4> rotation{0, 0, 0, 1};  ///< unit quaternion x, y, z, w
    std::array<double, 3> scale{1, 1, 1};
    std::array<double, 4> scale_orientation{0, 0, 0, 1};
    std::array<double, 3> center{0, 0, 0};
    std::optional<std::array<double, 16>> matrix;  ///< column-major; overrides the above

    bool is_identity() const noexcept;
    /// The 4x4 column-major matrix this transform stands for.
    std::array<double, 16> to_matrix() const noexcept;
};

/// What a Node is. The grouping kinds are the VRML/X3D nodes of those names (a
/// glTF node is a Transform); Shape is a VRML/X3D Shape node holding one shape.
/// Statement is a ROUTE, PROTO, EXTERNPROTO, IMPORT, EXPORT or X3D header statement
/// (PROFILE, COMPONENT, META, UNIT), Passthrough any other node meshpost does not
/// interpret (Viewpoint, lights, Script, ...); for those two, Node::type names it.
enum class NodeKind : std::uint8_t {
    Transform,
    Group,
    Switch,
    LOD,
    Anchor,
    Billboard,
    Collision,
    StaticGroup,
    Shape,
    Statement,
    Passthrough,
};

/// Source text kept verbatim, in the syntax it was read in (Vrml, X3dv or X3d):
/// writers of that syntax re-emit it, the others convert it or report it as lost.
struct Verbatim {
    Format syntax = Format::Vrml;
    std::string text;
    /// Where the text starts in the input (1-based; 0 when unknown): warnings of
    /// writers that cannot carry it name the place.
    std::uint32_t line = 0, column = 0;
};

/// A node of the scene graph. A node may reference several shapes (a glTF mesh
/// with several primitives, a VRML Group of Shapes); the same shape may be
/// referenced by several nodes (DEF/USE, glTF mesh instancing), and stays shared.
struct Node {
    std::string name;  ///< DEF name / glTF node name
    NodeKind kind = NodeKind::Transform;
    std::string type;  ///< the type of a Statement or Passthrough ("ROUTE", "Viewpoint"), else ""
    Transform transform;
    std::vector<std::uint32_t> children;  ///< indices into Scene::nodes
    std::vector<std::uint32_t> shapes;    ///< indices into Scene::shapes
    /// A node meshpost does not interpret (a Statement or Passthrough, or a Shape
    /// it cannot read), as its source text.
    std::optional<Verbatim> verbatim;
    std::string extras_json;  ///< glTF node extras/extensions, verbatim
    /// Fields of an interpreted grouping node that meshpost does not use itself
    /// (Switch whichChoice, LOD range, Anchor url, Billboard axisOfRotation,
    /// Collision collide/proxy), as source text; writers of that syntax re-emit
    /// them, others convert them or report them as lost. `verbatim` stays empty.
    std::optional<Verbatim> extra_fields;
};

/// The VRML/X3D type name of a node: its kind's name ("Transform", "LOD", "Shape",
/// ...), or Node::type for a Statement or Passthrough.
std::string_view type_name(const Node& node) noexcept;

/// Sets node.kind (and node.type for a Statement or Passthrough) from a VRML/X3D
/// type name, so that type_name(node) gives `type` back.
void set_type(Node& node, std::string_view type);

/// A whole decoded file.
///
/// The node graph: `roots` and every `Node::children` / `Node::shapes` index are in
/// range and no node is its own ancestor (read_scene guarantees it; write_scene,
/// compare and flatten reject a scene that breaks it with InvalidMesh). Nodes may be
/// shared (a DAG, VRML DEF/USE); glTF output copies them per parent.
/// **Shapes no node reaches** (no node reachable from `roots` references them, e.g. a
/// scene of bare shapes) are placed once, at the identity, beside the roots: by every
/// writer and by flatten(), with a Note when the scene has nodes.
struct Scene {
    std::string name;
    std::vector<Node> nodes;
    std::vector<std::uint32_t> roots;  ///< top-level nodes, in order
    std::vector<Shape> shapes;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    Format source_format = Format::Auto;  ///< the format the scene was read from
    std::string header_comment;           ///< e.g. WorldInfo title, glTF asset.copyright
    std::string extras_json;              ///< format-level data carried verbatim

    /// Total triangle count over shapes (each shape once, however often referenced).
    std::size_t face_count() const noexcept;
    std::size_t vertex_count() const noexcept;

    /// A scene with one root node holding one shape.
    static Scene from_mesh(Mesh mesh, std::string name = {});
};

/// What flatten() keeps besides positions and faces.
struct FlattenOptions {
    /// Keep the attribute channels that every merged shape has with the same name,
    /// components and kind (as per-corner channels); a channel some shape lacks is
    /// dropped with a Loss. false: positions and faces only.
    bool keep_attributes = true;
};

/// The scene as one triangle mesh: every triangle shape instance (a shape once per
/// node path that reaches it, and unplaced shapes once at the identity) with its
/// world transform applied: positions by the affine part, normal channels by the
/// inverse transpose (renormalised), and under a mirroring transform (det < 0) the
/// winding reversed so that faces stay outward. A scene of one untransformed shape
/// gives that shape's mesh. Used by the single-mesh writers (OBJ, PLY, OFF, STL,
/// .drc) and by compare(Scene, Scene).
/// \param losses if given, receives a Loss for each thing not carried (point/line
///   shapes, materials and textures, channels, the scene structure) and a Note for
///   unplaced shapes.
/// \return InvalidMesh if the node graph is broken (see Scene) or a shape fails
///   validate(); LimitExceeded when the instances would pass 1 000 000 nodes or
///   20 M faces (a DEF/USE doubling chain, ROBUSTNESS V10).
/// Complexity: linear in the output size.
Result<Mesh> flatten(const Scene& scene, const FlattenOptions& options = {},
                     Diagnostics* losses = nullptr);

}  // namespace meshpost
