// Writing the gzip layer (.wrz, .wrl.gz, .x3dz, .x3dvz, .x3dv.gz): reading it is in
// byte_source.h (gzip_source) and io/formats.h (gunzip).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace meshpost::detail {

/// One gzip member (RFC 1952) holding `bytes`, deflated at zlib's default level;
/// no name and mtime 0 in the header, so the same bytes give the same file.
std::vector<std::uint8_t> gzip_bytes(std::span<const std::uint8_t> bytes);

/// Whether a file name asks for gzip: .gz, .wrz, .x3dz, .x3dvz (any case).
bool gzip_file_name(std::string_view name) noexcept;

}  // namespace meshpost::detail
