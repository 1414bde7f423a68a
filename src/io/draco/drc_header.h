// SPDX-License-Identifier: Apache-2.0
// Internal: the fixed Draco bitstream header and, where the layout is simple, the
// declared element counts -- read before decoding so that a file declaring
// billions of faces fails on the limits instead of in an allocation
// (ROBUSTNESS.md D2, D3; draco #1169).
#pragma once

#include <cstdint>
#include <optional>
#include <span>

#include "io/formats.h"

namespace meshpost::detail {

struct DracoHeader {
    std::uint8_t major = 0, minor = 0;
    std::uint8_t geometry = 0;  ///< 0 point cloud, 1 triangular mesh
    std::uint8_t method = 0;    ///< mesh: 0 sequential, 1 edgebreaker
    std::uint16_t flags = 0;
    bool has_metadata = false;
    /// Declared counts, when they could be read (no metadata block before them).
    std::optional<std::uint64_t> declared_faces;
    std::optional<std::uint64_t> declared_points;  ///< sequential: points; edgebreaker: vertices
};

/// Parses the 11-byte header ("DRACO", version, geometry type, method, flags) and
/// the connectivity counts that follow it for bitstreams 1.x-2.2 without metadata.
/// \return Parse error for short input, bad magic, unknown geometry type or method;
///         Unsupported for a bitstream version Draco 1.5 cannot read.
Result<DracoHeader> parse_draco_header(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// parse_draco_header, then the declared counts against ctx's limits
/// (LimitExceeded naming the count, the limit and its option).
Result<DracoHeader> check_draco_header(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

}  // namespace meshpost::detail
