// SPDX-License-Identifier: Apache-2.0
// meshpost — the file formats meshpost reads and writes (io.h detects and names them;
// scene.h records which one a scene and its verbatim source text came from).
#pragma once

#include <cstdint>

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

}  // namespace meshpost
