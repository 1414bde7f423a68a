// SPDX-License-Identifier: Apache-2.0
// Internal: the GLB container (12-byte header, JSON chunk, optional BIN chunk),
// read with overflow-safe checks (ROBUSTNESS G1/G2) and written with 4-byte
// chunk padding (JSON padded with spaces, BIN with zeros).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "io/formats.h"

namespace meshpost::detail {

struct GlbParts {
    std::string_view json;              ///< the JSON chunk's bytes
    std::span<const std::uint8_t> bin;  ///< the BIN chunk, empty if none
    bool has_bin = false;
    std::uint64_t json_offset = 20;  ///< byte offset of the JSON text in the file
};

/// Splits a GLB. Errors name the GLB_* condition (as glTF-Validator calls it) and
/// the byte offset: bad magic or version, declared length != file size, a chunk
/// running past the end, JSON not first, a second BIN chunk.
Result<GlbParts> parse_glb(std::span<const std::uint8_t> bytes, const ReadContext& ctx);

/// A GLB of `json` and a zeroed BIN chunk of `bin_size` bytes (if non-zero or
/// `force_bin`), both padded to 4 bytes; the BIN's data starts at *bin_offset,
/// for the caller to fill in place.
std::vector<std::uint8_t> glb_frame(std::string_view json, std::uint64_t bin_size, bool force_bin,
                                    std::size_t* bin_offset);

/// A GLB of `json` and (if non-empty or `force_bin`) `bin`, both padded to 4 bytes.
std::vector<std::uint8_t> build_glb(std::string_view json, std::span<const std::uint8_t> bin,
                                    bool force_bin = false);

}  // namespace meshpost::detail
