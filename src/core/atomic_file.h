// SPDX-License-Identifier: Apache-2.0
// Atomic output: write to a temporary file in the target's directory, fsync,
// rename over the target. On any failure the temporary is removed and an
// existing target is left untouched.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "meshpost/result.h"

namespace meshpost::detail {

struct PendingFile {
    std::filesystem::path target;
    std::span<const std::uint8_t> bytes;
};

/// Writes all files: every temporary first, then renames them in order (side
/// files before the main file, which the caller puts last).
Status write_files_atomically(std::span<const PendingFile> files);

/// Reads a whole file, refusing more than max_bytes.
Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path,
                                            std::uint64_t max_bytes);

}  // namespace meshpost::detail
