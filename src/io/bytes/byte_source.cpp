// SPDX-License-Identifier: Apache-2.0
// Chunked byte sources: fd/file, memory, streaming gzip (ROBUSTNESS.md Z1-Z8:
// the inflate cap is checked as bytes are produced; truncation, corrupt data and
// trailing garbage are errors with the byte offset in the compressed input).
#include "io/bytes/byte_source.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "core/atomic_file.h"

namespace meshpost::detail {
namespace {

Error io_error(const std::string& name, const char* what) {
    return make_error(ErrorCode::Io, std::string(what) + ": " + std::strerror(errno),
                      SourceLocation{name});
}

Error input_limit(const std::string& name, std::uint64_t max) {
    return make_error(ErrorCode::LimitExceeded,
                      "input is over the limit of " + std::to_string(max) +
                          " bytes (raise it with --max-input-bytes)",
                      SourceLocation{name});
}

class MemorySource final : public ByteSource {
public:
    explicit MemorySource(std::string_view bytes) : bytes_(bytes) {}
    Result<std::size_t> read(std::span<char> dst) override {
        const std::size_t n = std::min(dst.size(), bytes_.size() - pos_);
        std::memcpy(dst.data(), bytes_.data() + pos_, n);
        pos_ += n;
        return n;
    }
    std::unique_ptr<ByteSource> reopen() const override {
        return std::make_unique<MemorySource>(bytes_);
    }
    std::optional<std::string_view> whole() const override { return bytes_; }

private:
    std::string_view bytes_;
    std::size_t pos_ = 0;
};

class FdSource final : public ByteSource {
public:
    FdSource(int fd, bool owned, std::uint64_t max, std::string name,
             std::optional<std::filesystem::path> path)
        : fd_(fd), owned_(owned), max_(max), name_(std::move(name)), path_(std::move(path)) {}
    FdSource(const FdSource&) = delete;
    FdSource& operator=(const FdSource&) = delete;
    ~FdSource() override {
        if (owned_) ::close(fd_);
    }
    Result<std::size_t> read(std::span<char> dst) override {
        for (;;) {
            const ssize_t n = ::read(fd_, dst.data(), dst.size());
            if (n < 0) {
                if (errno == EINTR) continue;
                return io_error(name_, "read failed");
            }
            total_ += static_cast<std::uint64_t>(n);
            if (total_ > max_) return input_limit(name_, max_);
            return static_cast<std::size_t>(n);
        }
    }
    std::unique_ptr<ByteSource> reopen() const override {
        if (!path_) return nullptr;
        auto r = file_source(*path_, max_);
        if (!r) return nullptr;
        return std::move(r).value();
    }

private:
    int fd_;
    bool owned_;
    std::uint64_t max_, total_ = 0;
    std::string name_;
    std::optional<std::filesystem::path> path_;
};

class GzipSource final : public ByteSource {
public:
    GzipSource(std::unique_ptr<ByteSource> raw, std::uint64_t max_output, std::string name)
        : raw_(std::move(raw)), max_(max_output), name_(std::move(name)), in_(1 << 16) {}
    GzipSource(const GzipSource&) = delete;
    GzipSource& operator=(const GzipSource&) = delete;
    ~GzipSource() override {
        if (in_member_) inflateEnd(&zs_);
    }

    Result<std::size_t> read(std::span<char> dst) override {
        if (dst.empty()) return std::size_t{0};
        while (!done_) {
            if (!in_member_) {
                MESHPOST_ASSIGN_OR_RETURN(const bool more, start_member());
                if (!more) {
                    done_ = true;
                    break;
                }
            }
            if (zs_.avail_in == 0) {
                MESHPOST_ASSIGN_OR_RETURN(const std::size_t n, fill());
                if (n == 0)
                    return make_error(ErrorCode::Parse, "gzip: truncated stream",
                                      at_byte(consumed_));
            }
            zs_.next_out = reinterpret_cast<Bytef*>(dst.data());
            zs_.avail_out = static_cast<uInt>(std::min<std::size_t>(dst.size(), 1u << 30));
            const uInt in_before = zs_.avail_in;
            const int rc = inflate(&zs_, Z_NO_FLUSH);
            consumed_ += in_before - zs_.avail_in;
            const std::size_t produced = dst.size() - zs_.avail_out;
            if (rc != Z_OK && rc != Z_STREAM_END) {
                std::string why = zs_.msg ? zs_.msg : "corrupt data";
                if (rc == Z_BUF_ERROR) why = "truncated gzip stream";
                return make_error(ErrorCode::Parse, "gzip: " + why, at_byte(consumed_));
            }
            total_out_ += produced;
            if (total_out_ > max_)
                return make_error(ErrorCode::LimitExceeded,
                                  "gzip inflates to more than " + std::to_string(max_) +
                                      " bytes (raise it with --max-inflated-bytes)",
                                  SourceLocation{name_});
            if (rc == Z_STREAM_END) {
                inflateEnd(&zs_);
                in_member_ = false;
            }
            if (produced > 0) return produced;
        }
        return std::size_t{0};
    }

    std::unique_ptr<ByteSource> reopen() const override {
        auto raw = raw_->reopen();
        if (!raw) return nullptr;
        return std::make_unique<GzipSource>(std::move(raw), max_, name_);
    }

private:
    SourceLocation at_byte(std::uint64_t offset) const {
        return SourceLocation{name_, 0, 0, offset, true};
    }

    Result<std::size_t> fill() {
        MESHPOST_ASSIGN_OR_RETURN(const std::size_t n, raw_->read(in_));
        zs_.next_in = reinterpret_cast<Bytef*>(in_.data());
        zs_.avail_in = static_cast<uInt>(n);
        return n;
    }

    // At a member boundary: false at the clean end of the input.
    Result<bool> start_member() {
        // A member needs its two magic bytes; they may straddle two reads.
        while (zs_.avail_in < 2) {
            const std::size_t have = zs_.avail_in;
            const char keep = have ? static_cast<char>(*zs_.next_in) : 0;
            MESHPOST_ASSIGN_OR_RETURN(const std::size_t n,
                                      raw_->read(std::span<char>(in_).subspan(have)));
            if (have) in_[0] = keep;
            zs_.next_in = reinterpret_cast<Bytef*>(in_.data());
            zs_.avail_in = static_cast<uInt>(have + n);
            if (n == 0) break;
        }
        if (zs_.avail_in == 0) {
            if (members_ == 0) return make_error(ErrorCode::Parse, "gzip: empty input", at_byte(0));
            return false;
        }
        if (zs_.avail_in < 2 || zs_.next_in[0] != 0x1f || zs_.next_in[1] != 0x8b)
            return make_error(ErrorCode::Parse,
                              "trailing data after gzip member " + std::to_string(members_),
                              at_byte(consumed_));
        if (++members_ > kMaxMembers)
            return make_error(ErrorCode::LimitExceeded,
                              "more than " + std::to_string(kMaxMembers) + " gzip members",
                              at_byte(consumed_));
        Bytef* next = zs_.next_in;
        const uInt avail = zs_.avail_in;
        zs_ = z_stream{};
        if (inflateInit2(&zs_, 16 + MAX_WBITS) != Z_OK)
            return make_error(ErrorCode::Internal, "zlib inflateInit2 failed",
                              SourceLocation{name_});
        zs_.next_in = next;
        zs_.avail_in = avail;
        in_member_ = true;
        return true;
    }

    static constexpr int kMaxMembers = 64;
    std::unique_ptr<ByteSource> raw_;
    std::uint64_t max_;
    std::string name_;
    std::vector<char> in_;
    z_stream zs_{};
    bool in_member_ = false, done_ = false;
    int members_ = 0;
    std::uint64_t consumed_ = 0, total_out_ = 0;
};

class PrefixedSource final : public ByteSource {
public:
    PrefixedSource(std::string head, std::unique_ptr<ByteSource> owned, ByteSource& rest)
        : head_(std::move(head)), owned_(std::move(owned)), rest_(&rest) {}
    Result<std::size_t> read(std::span<char> dst) override {
        if (pos_ < head_.size()) {
            const std::size_t n = std::min(dst.size(), head_.size() - pos_);
            std::memcpy(dst.data(), head_.data() + pos_, n);
            pos_ += n;
            return n;
        }
        return rest_->read(dst);
    }
    // The head was read from the start of `rest`, so a reopened `rest` has it.
    std::unique_ptr<ByteSource> reopen() const override { return rest_->reopen(); }

private:
    std::string head_;
    std::size_t pos_ = 0;
    std::unique_ptr<ByteSource> owned_;
    ByteSource* rest_;
};

}  // namespace

std::unique_ptr<ByteSource> memory_source(std::string_view bytes) {
    return std::make_unique<MemorySource>(bytes);
}

Result<std::unique_ptr<ByteSource>> file_source(const std::filesystem::path& path,
                                                std::uint64_t max_input_bytes) {
    const std::string name = path.string();
    MESHPOST_ASSIGN_OR_RETURN(const InputFile in, open_input_file(path, max_input_bytes));
    return std::unique_ptr<ByteSource>(std::make_unique<FdSource>(
        in.fd, true, max_input_bytes, name, in.regular ? std::optional(path) : std::nullopt));
}

std::unique_ptr<ByteSource> fd_source(int fd, std::uint64_t max_input_bytes, std::string name) {
    return std::make_unique<FdSource>(fd, false, max_input_bytes, std::move(name), std::nullopt);
}

std::unique_ptr<ByteSource> gzip_source(std::unique_ptr<ByteSource> raw, std::uint64_t max_output,
                                        std::string name) {
    return std::make_unique<GzipSource>(std::move(raw), max_output, std::move(name));
}

std::unique_ptr<ByteSource> prefixed_source(std::string head, std::unique_ptr<ByteSource> rest) {
    ByteSource& r = *rest;
    return std::make_unique<PrefixedSource>(std::move(head), std::move(rest), r);
}

std::unique_ptr<ByteSource> prefixed_source(std::string head, ByteSource& rest) {
    return std::make_unique<PrefixedSource>(std::move(head), nullptr, rest);
}

Result<std::string> read_up_to(ByteSource& source, std::size_t n) {
    std::string out(n, '\0');
    std::size_t have = 0;
    while (have < n) {
        MESHPOST_ASSIGN_OR_RETURN(const std::size_t got,
                                  source.read(std::span<char>(out).subspan(have)));
        if (got == 0) break;
        have += got;
    }
    out.resize(have);
    return out;
}

Result<std::string> read_all(ByteSource& source, std::uint64_t max_bytes, const std::string& name) {
    std::string out;
    std::size_t have = 0;
    for (;;) {
        if (out.size() - have < (1u << 16))
            out.resize(std::max<std::size_t>(out.size() * 2, 1u << 16));
        MESHPOST_ASSIGN_OR_RETURN(const std::size_t got,
                                  source.read(std::span<char>(out).subspan(have)));
        if (got == 0) break;
        have += got;
        if (have > max_bytes) return input_limit(name, max_bytes);
    }
    out.resize(have);
    return out;
}

}  // namespace meshpost::detail
