// SPDX-License-Identifier: Apache-2.0
// Internal: a little-endian byte format for passing results between the processes
// of one meshpost build (the decoder child of io/decode_guard, the CLI's batch
// worker processes). Both ends are the same binary, so plain structs of numbers
// may be copied as raw bytes; readers still check every length against what is
// left, so a truncated or garbled message is a false return, never an overrun.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "meshpost/result.h"

namespace meshpost::detail {

class ByteWriter {
public:
    void u8(std::uint8_t v) { bytes_.push_back(v); }
    void u32(std::uint32_t v);
    void u64(std::uint64_t v);
    void f64(double v);
    void str(const std::string& s);
    void raw(const void* data, std::size_t size);
    template <class T>
    void vec(const std::vector<T>& v) {
        u64(v.size());
        raw(v.data(), v.size() * sizeof(T));
    }
    std::vector<std::uint8_t>& bytes() noexcept { return bytes_; }

private:
    std::vector<std::uint8_t> bytes_;
};

class ByteReader {
public:
    explicit ByteReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
    bool u8(std::uint8_t& v);
    bool u32(std::uint32_t& v);
    bool u64(std::uint64_t& v);
    bool f64(double& v);
    bool str(std::string& s);
    bool raw(void* data, std::size_t size);
    template <class T>
    bool vec(std::vector<T>& v) {
        std::uint64_t n = 0;
        if (!u64(n) || n > (bytes_.size() - pos_) / sizeof(T)) return false;
        v.resize(static_cast<std::size_t>(n));
        return raw(v.data(), v.size() * sizeof(T));
    }
    bool at_end() const noexcept { return pos_ == bytes_.size(); }

private:
    std::span<const std::uint8_t> bytes_;
    std::size_t pos_ = 0;
};

/// Writes all of `bytes` to fd (retrying on EINTR and short writes).
bool write_all(int fd, const std::vector<std::uint8_t>& bytes);
/// Reads the whole of a regular file or memfd (fstat, then pread from offset 0).
bool read_whole(int fd, std::vector<std::uint8_t>& out);

void write_location(ByteWriter& w, const SourceLocation& l);
bool read_location(ByteReader& r, SourceLocation& l);
void write_error(ByteWriter& w, const Error& e);
bool read_error(ByteReader& r, Error& e);
void write_diagnostics(ByteWriter& w, const Diagnostics& diagnostics);
/// Appends what it reads to `out`.
bool read_diagnostics(ByteReader& r, Diagnostics& out);

}  // namespace meshpost::detail
