// VRML97 ("#VRML V2.0 utf8") and X3D classic ("#X3D V3.x utf8") parser.
//
// Interprets the grouping nodes, Shape, Appearance, Material, ImageTexture,
// TextureTransform, IndexedFaceSet and the X3D triangle sets; everything else
// (Viewpoint, lights, Background, Script, sensors, interpolators, ROUTE,
// PROTO/EXTERNPROTO and their instances, Inline, Box, Text, ...) is kept as its
// source text in a Node (verbatim_format "vrml" or "x3dv") and reported.
//
// Scene conventions: every Shape becomes a Node of kind "Shape" with one shape;
// a USE of a Shape is a new Node naming the same shape; a USE of a grouping node
// puts the same node index under a second parent (sharing is kept, never flattened).
// Switch/LOD/Anchor/Billboard/Collision keep their other fields as classic source
// text in Node::extra_fields.
#pragma once

#include <span>
#include <string_view>

#include "io/formats.h"

namespace meshpost::detail {

/// Parses a whole classic-encoded file. `format` is Format::Vrml or Format::X3dv
/// (the header decides between them when they disagree).
Result<Scene> parse_vrml(std::string_view text, Format format, const ReadContext& ctx);

}  // namespace meshpost::detail
