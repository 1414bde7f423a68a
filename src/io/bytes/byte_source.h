// SPDX-License-Identifier: Apache-2.0
// Byte sources for the streaming readers: a file descriptor (file, pipe, stdin),
// memory, and zlib's streaming inflate over another source. A source hands out
// bytes in chunks into the caller's buffer, so a reader's memory is bounded by
// its window, not by the file size. Limits (max_input_bytes on the raw bytes,
// max_inflated_bytes on the inflated ones) are enforced as bytes are produced.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "meshpost/result.h"

namespace meshpost::detail {

class ByteSource {
public:
    virtual ~ByteSource() = default;

    /// Reads up to `dst.size()` bytes; 0 means the end of the input.
    virtual Result<std::size_t> read(std::span<char> dst) = 0;

    /// A new source over the same bytes from the beginning, or nullptr when the
    /// bytes cannot be read again (stdin, pipes). Used only to locate errors.
    virtual std::unique_ptr<ByteSource> reopen() const { return nullptr; }

    /// The whole input when it is already in memory (readers then need no window).
    virtual std::optional<std::string_view> whole() const { return std::nullopt; }
};

/// Bytes already in memory; not copied, must outlive the source.
std::unique_ptr<ByteSource> memory_source(std::string_view bytes);

/// A file by path (opened now); "-" is not special here. Regular files larger
/// than `max_input_bytes` are refused up front, anything else as bytes arrive.
/// `name` is used in messages.
Result<std::unique_ptr<ByteSource>> file_source(const std::filesystem::path& path,
                                                std::uint64_t max_input_bytes);

/// A file descriptor that is not owned (stdin: 0); cannot be reopened.
std::unique_ptr<ByteSource> fd_source(int fd, std::uint64_t max_input_bytes, std::string name);

/// Inflates every gzip member of `raw` (RFC 1952) as bytes are asked for.
/// Errors: truncated or corrupt data (with the byte offset in the compressed
/// input), trailing garbage, more than 64 members, more than `max_output` bytes.
std::unique_ptr<ByteSource> gzip_source(std::unique_ptr<ByteSource> raw, std::uint64_t max_output,
                                        std::string name);

/// Replays `head` (bytes already read from `rest`), then continues with `rest`.
std::unique_ptr<ByteSource> prefixed_source(std::string head, std::unique_ptr<ByteSource> rest);
/// The same, not owning `rest` (which must outlive the result).
std::unique_ptr<ByteSource> prefixed_source(std::string head, ByteSource& rest);

/// Reads up to `n` bytes (fewer only at the end of the input).
Result<std::string> read_up_to(ByteSource& source, std::size_t n);

/// Reads everything that is left, up to `max_bytes` (error past that).
Result<std::string> read_all(ByteSource& source, std::uint64_t max_bytes, const std::string& name);

}  // namespace meshpost::detail
