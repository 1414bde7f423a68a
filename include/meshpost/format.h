// SPDX-License-Identifier: Apache-2.0
// meshpost — the file formats meshpost reads and writes (io.h detects and names them;
// scene.h records which one a scene and its verbatim source text came from).
#pragma once

#include <cstdint>
#include <span>

namespace meshpost {

enum class Format : std::uint8_t {
    Auto,
    Obj,
    Ply,
    Off,
    Stl,  ///< simple mesh formats (via Draco / OpenMesh)
    Drc,  ///< raw Draco
    Gltf,
    Glb,   ///< glTF 2.0, JSON + .bin or binary
    Vrml,  ///< VRML97 .wrl
    X3d,   ///< X3D XML .x3d
    X3dv,  ///< X3D classic .x3dv
};

/// Short lower-case name ("obj", "glb", "vrml", ...).
const char* to_string(Format format) noexcept;
/// The name messages use ("OBJ", "glTF", "VRML97", "X3D classic", ...).
const char* display_name(Format format) noexcept;

/// One name of a format: a file extension and a name --to takes.
struct FormatName {
    const char* name;  ///< "glb", "wrz", "wrl.gz", "vrml97", ... (lower case)
    Format format;
    bool gzip;         ///< the name means a gzip stream (wrz, x3dz, x3dvz, *.gz)
    const char* what;  ///< one line for `meshpost formats`; nullptr for an alias
};

/// Every name meshpost knows a format by, canonical ones first (one per written
/// extension, in the order `meshpost formats` lists them), then the aliases.
std::span<const FormatName> format_names() noexcept;

}  // namespace meshpost
