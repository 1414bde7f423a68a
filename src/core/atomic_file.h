// SPDX-License-Identifier: Apache-2.0
// Atomic output: write to a temporary file in the target's directory, fsync,
// rename over the target. On any failure the temporary is removed and an
// existing target is left untouched. A target that is a symbolic link is followed
// (the file it names is replaced, the link stays); a FIFO or character device
// (/dev/null, a terminal, /dev/stdout on a pipe) is written in place, as a shell
// redirection would; a block device, socket or directory is refused.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "meshpost/result.h"

namespace meshpost::detail {

struct PendingFile {
    std::filesystem::path target;
    std::span<const std::uint8_t> bytes;
};

/// The file a write to `target` replaces: through its symbolic links to the file
/// they name (or would make), else `target` itself. A .gltf's side files belong
/// beside that file, named after it.
std::filesystem::path followed_links(const std::filesystem::path& target);

/// Writes all files: every temporary first, then renames them in order (side
/// files before the main file, which the caller puts last). A replaced file keeps
/// its permission bits; a new one gets 0666 less the umask, as `>` would.
Status write_files_atomically(std::span<const PendingFile> files);

/// A temporary beside its target (internal to AtomicOutput and write_files_atomically).
struct TempFile {
    std::string path;
    int fd = -1;
    bool unnamed = false;
    bool in_place = false;  ///< fd is the target itself (a FIFO or character device)
};

/// One file written as a stream, atomically: the bytes go to a temporary in the
/// target's directory (write them to fd()), commit() flushes it and renames it
/// over the target; without a commit the temporary is removed and an existing
/// target is left untouched.
class AtomicOutput {
public:
    static Result<AtomicOutput> open(const std::filesystem::path& target);
    AtomicOutput(AtomicOutput&& o) noexcept;
    AtomicOutput(const AtomicOutput&) = delete;
    AtomicOutput& operator=(const AtomicOutput&) = delete;
    AtomicOutput& operator=(AtomicOutput&&) = delete;
    ~AtomicOutput();
    int fd() const noexcept { return temp_.fd; }
    Status commit();

private:
    AtomicOutput() = default;
    std::filesystem::path target_;
    TempFile temp_;
};

/// An input file opened for reading.
struct InputFile {
    int fd = -1;           ///< the caller closes it
    bool regular = false;  ///< a regular file: seekable, `size` known
    std::uint64_t size = 0;
};

/// Opens `path` for reading (O_CLOEXEC) with the checks every input gets: it opens
/// and stats (Io), it is not a directory (Io), and a regular file has at most
/// `max_bytes` bytes (LimitExceeded, naming --max-input-bytes). On error no fd is open.
Result<InputFile> open_input_file(const std::filesystem::path& path, std::uint64_t max_bytes);

/// Reads a whole file, refusing more than max_bytes.
Result<std::vector<std::uint8_t>> read_file(const std::filesystem::path& path,
                                            std::uint64_t max_bytes);

}  // namespace meshpost::detail
