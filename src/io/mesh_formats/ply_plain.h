// SPDX-License-Identifier: Apache-2.0
// Internal: the plain binary PLY fast path of read_simple_mesh (mesh_formats.cpp),
// declared for its test against Draco's path.
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "io/formats.h"
#include "meshpost/mesh.h"

namespace meshpost::detail {

/// A little-endian binary PLY whose vertices are exactly float x, y, z and whose
/// faces are one vertex_indices list of 3, with no two positions bit-identical,
/// read without Draco: the mesh Draco's path gives. nullopt for any other file
/// (the caller then uses Draco's decoder).
std::optional<Mesh> read_plain_binary_ply(std::span<const std::uint8_t> bytes,
                                          const ReadContext& ctx);

}  // namespace meshpost::detail
