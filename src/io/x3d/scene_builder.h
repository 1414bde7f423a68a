// SPDX-License-Identifier: Apache-2.0
// What the classic parser (vrml_parser.cpp) and the XML reader (x3d_xml_reader.cpp) build
// alike from the nodes they interpret: the Scene, the tables of Appearance, Material,
// TextureTransform, Coordinate/Normal/Color/TextureCoordinate and geometry nodes (indexed
// by DEF/USE), and the Shapes made of them. Each reader derives from SceneBuilder and only
// turns its own syntax into these calls.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "io/formats.h"
#include "io/x3d/ifs_builder.h"
#include "meshpost/scene.h"

namespace meshpost::detail {

/// What a parsed node is, and where its index points.
enum class DefKind : std::uint8_t {
    Null,
    SceneNode,   // a grouping node: index into Scene::nodes
    ShapeNode,   // index into Scene::shapes
    Verbatim,    // passthrough node (its type in Parsed::type)
    Appearance,  // index into appearances_ (a Scene::materials index or -1)
    Material,    // index into material_nodes_
    Texture,     // index into Scene::textures
    TextureTransform,
    Coordinate,
    Normal,
    Color,
    TexCoord,
    Geometry,
};

/// A node either reader parsed (DEF names map to these).
struct Parsed {
    DefKind kind = DefKind::Null;
    std::uint32_t index = 0;
    std::string type;
    std::string name;
};

/// A Coordinate, Normal, Color(RGBA) or TextureCoordinate node's values.
struct Vectors {
    std::string type, name;
    std::uint8_t components = 3;
    std::vector<float> values;

    /// An empty node of that type and DEF name, with its components (4 for ColorRGBA,
    /// 2 for TextureCoordinate, else 3) and the name of its value field.
    Vectors(std::string node_type, std::string def);
    const char* field() const;
};

/// A geometry node: its mesh, or why it has none (`ok` false).
struct Geometry {
    bool ok = false;
    std::string type;
    std::string why;  ///< when !ok
    Mesh mesh;
    bool solid = true;
    std::optional<float> crease_angle;
    std::string coord_name;
    std::string channel_defs;  ///< channel_defs_json
};

class SceneBuilder {
protected:
    /// The scene material of an Appearance with these parts (-1 each: none): a Material
    /// alone is shared by every Appearance that USEs it; with a texture or transform the
    /// Appearance gets its own. Appends it to appearances_ and returns that index.
    std::uint32_t add_appearance(std::int32_t material_node, std::int32_t texture,
                                 const std::optional<std::array<float, 9>>& transform);
    /// A TextureTransform (VRML97 6.53, X3D 18.4.10) as its 3x3 column-major matrix
    /// -C * S * R * C * T; returns its index in texture_transforms_.
    std::uint32_t add_texture_transform(const std::array<double, 2>& center, double rotation,
                                        const std::array<double, 2>& scale,
                                        const std::array<double, 2>& translation);
    /// Builds the mesh of a face set into `g` (or says why not: no coord) and appends it;
    /// the mesh's error, located at the node when it names no place, otherwise.
    Result<std::uint32_t> add_geometry(Geometry g, const IfsInput& in, const ReadContext& ctx);
    /// Adds the Shape of geometry node `geometry` (its mesh copied when the geometry is
    /// DEF'd or this is a USE of it, with a note at `at`; `xml` spells it USE='name');
    /// returns its index in scene_.shapes.
    std::uint32_t add_shape(const Parsed& geometry, bool is_use, const std::string& name,
                            std::int32_t material, const ReadContext& ctx, const SourceLocation& at,
                            bool xml);
    std::uint32_t add_node(Node node);
    /// Appends a parsed child node to `into` (a Shape gets a Node of its own); false if
    /// `p` is no child node (the caller reports it, where it is).
    bool add_child(const Parsed& p, std::vector<std::uint32_t>& into);
    /// The node a USE names: an error at `at` for a name not defined yet, or one whose
    /// DEF is still open (a cycle). `xml` spells the messages USE='name'.
    Result<Parsed> resolve_use(const std::string& name, const SourceLocation& at, bool xml) const;
    /// Adds a Vectors node; its Parsed (Coordinate, Normal, Color or TexCoord).
    Parsed add_vectors(Vectors v);
    /// Sets a face set's normal, color or texCoord channel from the Vectors node `p`.
    void attach_channel(IfsInput& in, const Parsed& p) const;
    /// An ImageTexture's url list: the first is its uri, the others are a loss at `at`.
    static void texture_url(Texture& t, const std::vector<std::string>& urls,
                            const ReadContext& ctx, const SourceLocation& at);
    /// The notes per node type and the unrefined-geometry warnings, in type order.
    struct NodeNote {
        Diagnostic::Kind kind = Diagnostic::Kind::Note;
        std::string what;
        SourceLocation where;
        std::size_t count = 0;
    };
    void report_notes(const ReadContext& ctx) const;

    Scene scene_;
    std::unordered_map<std::string, Parsed> defs_;  // lookup only, never iterated
    std::unordered_set<std::string> open_defs_;     // DEFs whose node is being read
    std::vector<std::int32_t> appearances_;
    std::vector<Material> material_nodes_;
    std::vector<std::int32_t> material_scene_index_;
    std::vector<std::array<float, 9>> texture_transforms_;
    std::vector<Vectors> vectors_;
    std::vector<Geometry> geometries_;
    std::map<std::string, NodeNote> notes_;               // ordered: deterministic reports
    std::map<std::string, UnrefinedGeometry> unrefined_;  // geometry in kept text, per type
};

}  // namespace meshpost::detail
