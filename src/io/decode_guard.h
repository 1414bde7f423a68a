// Internal: runs a decoder we cannot trust with our limits (Debian's Draco 1.5.5,
// draco #1169: a 62-byte .drc makes its sequential decoder allocate 4.5 GB) in a
// forked child process with a memory and CPU budget (ROBUSTNESS.md D3). The child
// passes its result back as bytes through a memfd; a child that runs out of budget
// or crashes becomes a clean error in the parent.
//
// Memory is capped with RLIMIT_AS (current address space + budget); in sanitizer
// builds, which reserve terabytes of shadow memory, with an allocator hook instead.
// CPU time is capped with RLIMIT_CPU.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "io/formats.h"

namespace meshpost::detail {

/// Little-endian byte writer/reader for passing results between processes.
class ByteWriter {
public:
    void u8(std::uint8_t v) { bytes_.push_back(v); }
    void u32(std::uint32_t v);
    void u64(std::uint64_t v);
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

void write_mesh(ByteWriter& w, const Mesh& mesh);
bool read_mesh(ByteReader& r, Mesh& mesh);

struct GuardBudget {
    std::uint64_t memory_bytes = 2ull << 30;
    std::uint32_t cpu_seconds = 60;
};

/// The budget for ctx's limits (Limits::max_decode_memory, max_decode_seconds).
GuardBudget guard_budget(const ReadContext& ctx);

/// Runs `work` in a forked child under `budget` and returns the bytes it produced.
/// Diagnostics the child reports through its ReadContext are passed back into
/// ctx's. `what` names the decoder in messages ("Draco"). When isolation is off
/// (Limits::isolate_decoders false) `work` runs in this process.
Result<std::vector<std::uint8_t>> run_guarded(
    const std::function<Result<std::vector<std::uint8_t>>(const ReadContext&)>& work,
    const ReadContext& ctx, const std::string& what);

/// run_guarded for a decoder that produces one Mesh: the child encodes it with
/// write_mesh, this process reads it back.
Result<Mesh> run_guarded_mesh(const std::function<Result<Mesh>(const ReadContext&)>& decode,
                              const ReadContext& ctx, const std::string& what);

}  // namespace meshpost::detail
