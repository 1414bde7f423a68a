// SPDX-License-Identifier: Apache-2.0
// Internal: WriteOptions' Draco settings, shared by the .drc and glTF writers.
#pragma once

#include <cstdint>
#include <vector>

#include "meshpost/io.h"

namespace draco {
class Mesh;
}

namespace meshpost::detail {

/// Quantization bits must be 0..30 (0 = no quantization), the level 0..10.
/// \return Usage error naming the bad setting.
Status check_draco_options(const WriteOptions& options);

/// Quantization bits WriteOptions gives a channel of this kind (0 = none).
int draco_bits_for(const WriteOptions& options, AttributeKind kind);

/// Encodes `dm` (converted from `mesh`) as a .drc bitstream: level 0 sequential,
/// otherwise edgebreaker; encoding and decoding speed 10 - level.
Result<std::vector<std::uint8_t>> encode_draco_mesh(const draco::Mesh& dm, const Mesh& mesh,
                                                    const WriteOptions& options);

}  // namespace meshpost::detail
