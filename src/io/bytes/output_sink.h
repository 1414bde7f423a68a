// SPDX-License-Identifier: Apache-2.0
// Internal: a writer's output through one fixed buffer (1 MiB by default). Text
// writers append pieces and numbers (std::to_chars straight into the buffer);
// whenever the buffer fills, it goes out in one large write to the destination:
// a growing byte vector (VectorSink, for in-memory encodes) or a file descriptor
// (FdSink, e.g. the temporary of an atomic output file). A text output therefore
// never exists whole in memory when it goes to a file.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace meshpost::detail {

class OutputSink {
public:
    static constexpr std::size_t kDefaultBuffer = std::size_t{1} << 20;
    explicit OutputSink(std::size_t buffer_bytes = kDefaultBuffer);
    OutputSink(const OutputSink&) = delete;
    OutputSink& operator=(const OutputSink&) = delete;
    virtual ~OutputSink();

    void append(std::string_view s) { append(s.data(), s.size()); }
    void append(const char* data, std::size_t n) {
        if (n > cap_ - used_) {
            spill(data, n);
            return;
        }
        std::memcpy(buf_.get() + used_, data, n);
        used_ += n;
    }
    void append(std::size_t n, char c) {
        while (n > 0) {
            if (used_ == cap_) flush();
            const std::size_t k = std::min(n, cap_ - used_);
            std::memset(buf_.get() + used_, c, k);
            used_ += k;
            n -= k;
        }
    }
    void push_back(char c) {
        if (used_ == cap_) flush();
        buf_[used_++] = c;
    }
    /// std::to_chars shortest round trip (floats, doubles) or decimal (integers),
    /// written in place.
    template <class T>
    void number(T v) {
        if (cap_ - used_ < 40) flush();
        const auto r = std::to_chars(buf_.get() + used_, buf_.get() + cap_, v);
        used_ = static_cast<std::size_t>(r.ptr - buf_.get());
    }

    /// printf("%.*f", precision, v), written in place (std::to_chars fixed gives
    /// the same digits as printf in the C locale).
    void fixed(double v, int precision) {
        if (cap_ - used_ < 400) flush();
        const auto r = std::to_chars(buf_.get() + used_, buf_.get() + cap_, v,
                                     std::chars_format::fixed, precision);
        if (r.ec != std::errc()) {  // (only for a buffer smaller than the number)
            char tmp[512];
            const auto t =
                std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::fixed, precision);
            append(tmp, static_cast<std::size_t>(t.ptr - tmp));
            return;
        }
        used_ = static_cast<std::size_t>(r.ptr - buf_.get());
    }

    /// Sends what is buffered on; false once any write has failed.
    bool flush();
    /// Bytes accepted so far (buffered or written).
    std::uint64_t size() const noexcept { return written_ + used_; }
    /// False once a write failed (errno then says why); later output is dropped.
    bool ok() const noexcept { return ok_; }

protected:
    /// Writes n bytes to the destination; false on failure.
    virtual bool write_out(const char* data, std::size_t n) = 0;

private:
    void spill(const char* data, std::size_t n);

    std::unique_ptr<char[]> buf_;
    std::size_t cap_, used_ = 0;
    std::uint64_t written_ = 0;
    bool ok_ = true;
};

/// Collects the output in memory.
class VectorSink final : public OutputSink {
public:
    explicit VectorSink(std::vector<std::uint8_t>& out, std::size_t buffer_bytes = 1 << 16)
        : OutputSink(buffer_bytes), out_(out) {}
    ~VectorSink() override;

protected:
    bool write_out(const char* data, std::size_t n) override;

private:
    std::vector<std::uint8_t>& out_;
};

/// Writes to a file descriptor it does not own (large write() calls, EINTR and
/// short writes retried). MESHPOST_FAIL_WRITE_AFTER=N (test hook) makes the write
/// fail with EIO after N bytes.
class FdSink final : public OutputSink {
public:
    explicit FdSink(int fd);
    ~FdSink() override;

protected:
    bool write_out(const char* data, std::size_t n) override;

private:
    int fd_;
    long long fail_after_;
    std::uint64_t done_ = 0;
};

}  // namespace meshpost::detail
