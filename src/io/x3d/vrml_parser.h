// SPDX-License-Identifier: Apache-2.0
// VRML97 ("#VRML V2.0 utf8") and X3D classic ("#X3D V3.x utf8") parser.
//
// Interprets the grouping nodes, Shape, Appearance, Material, ImageTexture,
// TextureTransform, IndexedFaceSet and the X3D triangle sets; everything else
// (Viewpoint, lights, Background, Script, sensors, interpolators, ROUTE,
// PROTO/EXTERNPROTO and their instances, Inline, Box, Text, ...) is kept as its
// source text in a Node (Verbatim syntax Vrml or X3dv) and reported.
//
// Scene conventions: every Shape becomes a Node of kind "Shape" with one shape;
// a USE of a Shape is a new Node naming the same shape; a USE of a grouping node
// puts the same node index under a second parent (sharing is kept, never flattened).
// Switch/LOD/Anchor/Billboard/Collision keep their other fields as classic source
// text in Node::extra_fields.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "io/bytes/byte_source.h"
#include "io/formats.h"
#include "io/x3d/vrml_tokenizer.h"

namespace meshpost::detail {

/// Parses a whole classic-encoded file in memory. `format` is Format::Vrml or
/// Format::X3dv (the header decides between them when they disagree).
Result<Scene> parse_vrml(std::string_view text, Format format, const ReadContext& ctx);

/// What a streaming parse used (for tests and measurements).
struct VrmlStreamStats {
    std::uint64_t bytes_read = 0;        ///< bytes taken from the source
    std::size_t max_window_bytes = 0;    ///< largest window buffer (0: source was in memory)
    std::size_t max_captured_bytes = 0;  ///< most passthrough text held while reading
};

/// Parses from a byte source through a window of `window_bytes` (it grows only
/// for a token longer than half of it), so memory is bounded by the window plus
/// what the scene holds. Each Shape is handed to ReadOptions::on_shape (from
/// `ctx.options`) as soon as its closing brace is read. Error locations inside
/// index fields are found by reading the source again (ByteSource::reopen);
/// sources that cannot be reopened (stdin) give the field's start instead.
Result<Scene> parse_vrml_stream(ByteSource& source, Format format, const ReadContext& ctx,
                                std::size_t window_bytes = kDefaultWindowBytes,
                                VrmlStreamStats* stats = nullptr);

}  // namespace meshpost::detail
