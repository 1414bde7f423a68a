// SPDX-License-Identifier: Apache-2.0
// Test oracle: the former OFF and ASCII STL paths through OpenMesh's readers and
// writer (they were src/io/mesh_formats/off_openmesh.cpp).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

/// Reads OFF (ASCII or binary, with optional vertex normals/colours) into a
/// polygon mesh and fan-triangulates it (v0, vi, vi+1), keeping the winding.
/// Vertex normals/colours become per-vertex NORMAL / COLOR_0 channels.
Result<Mesh> read_off_openmesh(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// Reads ASCII STL with OpenMesh (which merges identical positions; reported as a
/// Repair like Draco's binary STL path).
Result<Mesh> read_ascii_stl_openmesh(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// Writes ASCII OFF with 9 significant digits (float32 round trip). Faces OpenMesh
/// refuses (non-manifold) are written with their own copies of the vertices, and
/// reported.
Result<std::vector<std::uint8_t>> write_off_openmesh(const Mesh& mesh, Diagnostics& diagnostics);

}  // namespace meshpost::detail
