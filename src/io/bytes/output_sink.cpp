// SPDX-License-Identifier: Apache-2.0
#include "io/bytes/output_sink.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>

namespace meshpost::detail {

OutputSink::OutputSink(std::size_t buffer_bytes)
    : buf_(new char[std::max<std::size_t>(buffer_bytes, 64)]),
      cap_(std::max<std::size_t>(buffer_bytes, 64)) {}

OutputSink::~OutputSink() = default;

bool OutputSink::flush() {
    if (used_ == 0) return ok_;
    if (ok_) ok_ = write_out(buf_.get(), used_);
    written_ += used_;
    used_ = 0;
    return ok_;
}

void OutputSink::spill(const char* data, std::size_t n) {
    // A piece larger than what is left: fill the buffer, send it, and send a piece
    // at least as large as the buffer straight on.
    const std::size_t head = cap_ - used_;
    std::memcpy(buf_.get() + used_, data, head);
    used_ = cap_;
    flush();
    data += head;
    n -= head;
    if (n >= cap_) {
        if (ok_) ok_ = write_out(data, n);
        written_ += n;
        return;
    }
    std::memcpy(buf_.get(), data, n);
    used_ = n;
}

VectorSink::~VectorSink() = default;

bool VectorSink::write_out(const char* data, std::size_t n) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(data);
    out_.insert(out_.end(), p, p + n);
    return true;
}

FdSink::FdSink(int fd) : fd_(fd), fail_after_(-1) {
    if (const char* v = std::getenv("MESHPOST_FAIL_WRITE_AFTER")) fail_after_ = std::atoll(v);
}

FdSink::~FdSink() = default;

bool FdSink::write_out(const char* data, std::size_t n) {
    while (n > 0) {
        std::size_t chunk = n;
        if (fail_after_ >= 0) {
            const auto limit = static_cast<std::uint64_t>(fail_after_);
            if (done_ >= limit) {
                errno = EIO;
                return false;
            }
            chunk = static_cast<std::size_t>(std::min<std::uint64_t>(chunk, limit - done_));
        }
        const ssize_t k = ::write(fd_, data, chunk);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) {
            if (k == 0) errno = EIO;
            return false;
        }
        data += k;
        n -= static_cast<std::size_t>(k);
        done_ += static_cast<std::uint64_t>(k);
    }
    return true;
}

}  // namespace meshpost::detail
