// The gzip layer (.wrz, .wrl.gz, .x3dz, .x3dv.gz): zlib inflate of every member,
// capped while streaming (ISIZE is never trusted), truncation and trailing garbage
// are errors (ROBUSTNESS.md Z1-Z8).
#include "io/bytes/gzip.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <new>
#include <stdexcept>
#include <string>

#include "io/formats.h"

namespace meshpost::detail {

std::vector<std::uint8_t> gzip_bytes(std::span<const std::uint8_t> bytes) {
    z_stream z{};
    // 15 + 16: a gzip wrapper with a minimal header (no name, mtime 0).
    if (deflateInit2(&z, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        throw std::bad_alloc();
    std::vector<std::uint8_t> out(deflateBound(&z, static_cast<uLong>(bytes.size())) + 32);
    z.next_in = const_cast<Bytef*>(bytes.data());
    z.next_out = out.data();
    std::size_t in_left = bytes.size();
    int rc = Z_OK;
    while (rc != Z_STREAM_END) {
        const uInt chunk = static_cast<uInt>(std::min<std::size_t>(in_left, 1u << 30));
        z.avail_in = chunk;
        if (z.total_out + (1u << 20) > out.size()) out.resize(out.size() * 2 + (1u << 20));
        z.next_out = out.data() + z.total_out;
        z.avail_out = static_cast<uInt>(std::min<std::size_t>(out.size() - z.total_out, 1u << 30));
        const uLong before = z.total_in;
        rc = deflate(&z, in_left == chunk ? Z_FINISH : Z_NO_FLUSH);
        in_left -= z.total_in - before;
        z.next_in = const_cast<Bytef*>(bytes.data()) + z.total_in;
        if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
            deflateEnd(&z);
            throw std::runtime_error("zlib deflate failed");
        }
    }
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}

bool gzip_file_name(std::string_view name) noexcept {
    auto ends = [&](std::string_view suffix) {
        if (name.size() < suffix.size()) return false;
        for (std::size_t i = 0; i < suffix.size(); ++i)
            if (std::tolower(static_cast<unsigned char>(name[name.size() - suffix.size() + i])) !=
                suffix[i])
                return false;
        return true;
    };
    return ends(".gz") || ends(".wrz") || ends(".x3dz") || ends(".x3dvz");
}

bool is_gzip(std::span<const std::uint8_t> bytes) noexcept {
    return bytes.size() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b;
}

Result<std::vector<std::uint8_t>> gunzip(std::span<const std::uint8_t> bytes,
                                         std::uint64_t max_output, const ReadContext& ctx) {
    std::vector<std::uint8_t> out;
    std::size_t pos = 0;
    int members = 0;
    constexpr int kMaxMembers = 64;
    while (pos < bytes.size()) {
        if (!is_gzip(bytes.subspan(pos))) {
            return make_error(ErrorCode::Parse,
                              "trailing data after gzip member " + std::to_string(members),
                              ctx.at_byte(pos));
        }
        if (++members > kMaxMembers)
            return make_error(ErrorCode::LimitExceeded,
                              "more than " + std::to_string(kMaxMembers) + " gzip members",
                              ctx.at_byte(pos));
        z_stream zs{};
        if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK)
            return make_error(ErrorCode::Internal, "zlib inflateInit2 failed", ctx.at());
        zs.next_in = const_cast<Bytef*>(bytes.data() + pos);
        zs.avail_in = static_cast<uInt>(std::min<std::size_t>(bytes.size() - pos, 1u << 30));
        std::uint8_t buf[1 << 16];
        int rc = Z_OK;
        while (rc != Z_STREAM_END) {
            zs.next_out = buf;
            zs.avail_out = sizeof buf;
            rc = inflate(&zs, Z_NO_FLUSH);
            if (rc != Z_OK && rc != Z_STREAM_END) {
                const std::uint64_t at = pos + zs.total_in;
                std::string why = zs.msg ? zs.msg : "corrupt data";
                if (rc == Z_BUF_ERROR) why = "truncated gzip stream";
                inflateEnd(&zs);
                return make_error(ErrorCode::Parse, "gzip: " + why, ctx.at_byte(at));
            }
            const std::size_t produced = sizeof buf - zs.avail_out;
            if (out.size() + produced > max_output) {
                inflateEnd(&zs);
                return make_error(ErrorCode::LimitExceeded,
                                  "gzip inflates to more than " + std::to_string(max_output) +
                                      " bytes (raise it with --max-inflated-bytes)",
                                  ctx.at());
            }
            out.insert(out.end(), buf, buf + produced);
            if (rc == Z_OK && zs.avail_in == 0 && produced == 0) {
                inflateEnd(&zs);
                return make_error(ErrorCode::Parse, "gzip: truncated stream",
                                  ctx.at_byte(bytes.size()));
            }
        }
        pos += zs.total_in;
        inflateEnd(&zs);
    }
    return out;
}

}  // namespace meshpost::detail
