// SPDX-License-Identifier: Apache-2.0
// meshpost — reading and writing scenes.
//
// Format is detected from content first (gzip and Draco magic bytes, "#VRML",
// "#X3D", "<?xml"/"<X3D", glTF JSON or GLB header, PLY/OFF/STL/OBJ cues), then from
// the file extension. Every writer writes to a temporary file in the target's
// directory and renames it, so a failed write never leaves a partial file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "meshpost/format.h"
#include "meshpost/result.h"
#include "meshpost/scene.h"

namespace meshpost {

/// From an extension or name such as "glb", ".wrl", "x3dv" (case-insensitive);
/// Auto if unknown. Knows .wrz/.wrl.gz/.x3dz/.x3dv.gz as their text format.
Format format_from_extension(std::string_view path_or_extension) noexcept;
/// From the first bytes of a file (after gzip inflation); Auto if unknown.
Format sniff_format(std::span<const std::uint8_t> head) noexcept;

/// Resource limits, checked before allocation. Every limit error names the
/// limit, the value requested and the option that raises it.
struct Limits {
    std::uint64_t max_input_bytes = 256ull << 20;     ///< --max-input-bytes
    std::uint64_t max_inflated_bytes = 512ull << 20;  ///< --max-inflated-bytes
    std::uint64_t max_vertices = 10'000'000;          ///< --max-vertices (per mesh)
    std::uint64_t max_faces = 10'000'000;             ///< --max-faces (per mesh, input)
    std::uint32_t max_depth = 256;                    ///< --max-depth (nesting)
    std::uint32_t max_polygon_size = 8192;            ///< vertices of one polygon
    /// Draco payloads are decoded in a forked child process with this much memory
    /// and CPU time (ROBUSTNESS.md D3: Draco 1.5.5 trusts the counts in the file).
    std::uint64_t max_decode_memory = 2ull << 30;  ///< --max-decode-memory (bytes)
    std::uint32_t max_decode_seconds = 60;         ///< --max-decode-seconds (CPU)
    bool isolate_decoders = true;                  ///< false: decode in this process (no budget)
};

/// Receives each Shape of a scene being read: `scene.shapes[shape]` is complete
/// (mesh, material: `scene.materials[material]` and its textures are final).
/// The rest of `scene` is partial: nodes and roots read so far, and the node that
/// holds the shape may not be linked to its parent yet. Return an error to stop
/// the read; read_scene then returns that error.
using ShapeCallback = std::function<Status(const Scene& scene, std::uint32_t shape)>;

struct ReadOptions {
    Format format = Format::Auto;
    Limits limits;
    /// Called once per Shape, in file order. VRML97 and X3D classic are read as a
    /// stream (files, gzip, stdin), so each call comes as soon as the Shape's
    /// closing brace is read, before the rest of the file; for the other formats
    /// the calls come after the whole file is decoded. A Shape that is USEd later
    /// is delivered once, at its DEF; the USE refers to the same shape index.
    ShapeCallback on_shape;
    /// false: after on_shape returns, the shape's mesh is released (the Shape
    /// stays, with an empty mesh), so a pipeline that handles each shape in the
    /// callback holds one mesh at a time. Ignored without on_shape.
    bool keep_shape_meshes = true;
    /// true: a Draco point cloud (.drc without faces) is read as one Points shape
    /// (positions and per-point attributes) instead of an Unsupported error
    /// ("nothing to refine"); `meshpost info` describes point clouds this way.
    bool point_clouds = false;
};

struct WriteOptions {
    Format format = Format::Auto;  ///< Auto: from the output extension
    /// Draco compression for glTF/GLB output (KHR_draco_mesh_compression) and .drc.
    bool draco = false;
    int draco_position_bits = 14;
    int draco_normal_bits = 10;
    int draco_texcoord_bits = 12;
    int draco_color_bits = 8;
    int draco_generic_bits = 12;
    int draco_compression_level = 7;  ///< 0 (fast) .. 10 (small)
    std::string generator = "meshpost";
    /// glTF/GLB output: give triangle meshes without normals a NORMAL attribute
    /// (per corner, split at edges sharper than the refiner's 50-degree feature angle),
    /// so that loaders do not flat-shade a refined surface. CLI: --no-normals.
    bool add_normals = true;
};

/// A decoded file with what the reader repaired or could not carry.
struct Decoded {
    Scene scene;
    Diagnostics diagnostics;
};

/// Reads a file (gzip layer applied transparently); "-" is standard input.
/// VRML97 / X3D classic input is parsed while it is read, through a 64 KiB
/// window: memory grows with the scene, not with the file (comments and
/// white space cost nothing). Other formats are read whole first.
Result<Decoded> read_scene(const std::filesystem::path& file, const ReadOptions& options = {});
/// Reads from an open file descriptor (pipe, socket, stdin = 0), which is not
/// closed; as the path overload. `name` is used in messages. Errors inside long
/// index fields are located at the field's start (the bytes cannot be re-read).
Result<Decoded> read_scene_fd(int fd, const std::string& name, const ReadOptions& options = {});
/// Reads from memory; `name` is used in messages and to resolve relative URIs.
Result<Decoded> read_scene(std::span<const std::uint8_t> bytes, const std::string& name,
                           const ReadOptions& options = {});

/// Encodes a scene into bytes of one format (options.format must not be Auto).
/// Formats with side files (.gltf + .bin) return only the main file; use
/// write_scene for those.
Result<std::vector<std::uint8_t>> encode_scene(const Scene& scene, const WriteOptions& options,
                                               Diagnostics& diagnostics);

/// Writes a scene atomically. Returns the diagnostics (what could not be carried).
Result<Diagnostics> write_scene(const Scene& scene, const std::filesystem::path& file,
                                const WriteOptions& options = {});

}  // namespace meshpost
