// SPDX-License-Identifier: Apache-2.0
// GLB container framing (glTF 2.0 spec, section "Binary glTF Layout").
#include "io/gltf/glb.h"

#include <algorithm>
#include <cstring>

namespace meshpost::detail {
namespace {

std::uint32_t u32_at(std::span<const std::uint8_t> b, std::size_t pos) {
    std::uint32_t v = 0;
    std::memcpy(&v, b.data() + pos, 4);
    return v;  // little-endian host (x86-64, aarch64)
}

constexpr std::uint32_t kJson = 0x4E4F534Au;  // "JSON"
constexpr std::uint32_t kBin = 0x004E4942u;   // "BIN\0"

}  // namespace

Result<GlbParts> parse_glb(std::span<const std::uint8_t> b, const ReadContext& ctx) {
    auto err = [&](const std::string& code, const std::string& msg, std::uint64_t at) {
        return make_error(ErrorCode::Parse, code + ": " + msg, ctx.at_byte(at));
    };
    if (b.size() < 12)
        return err("GLB_UNEXPECTED_END_OF_HEADER",
                   "file is " + std::to_string(b.size()) + " bytes, the GLB header needs 12",
                   b.size());
    if (std::memcmp(b.data(), "glTF", 4) != 0)
        return err("GLB_INVALID_MAGIC", "no \"glTF\" magic", 0);
    const std::uint32_t version = u32_at(b, 4);
    if (version != 2)
        return make_error(ErrorCode::Unsupported,
                          "GLB_INVALID_VERSION: GLB version " + std::to_string(version) +
                              " (only 2 is supported)",
                          ctx.at_byte(4));
    const std::uint64_t length = u32_at(b, 8);
    if (length != b.size())
        return err("GLB_LENGTH_MISMATCH",
                   "header declares " + std::to_string(length) + " bytes but the file has " +
                       std::to_string(b.size()),
                   8);
    GlbParts parts;
    std::uint64_t pos = 12;
    int chunk = 0;
    while (pos < length) {
        if (length - pos < 8) return err("GLB_CHUNK_TOO_SHORT", "chunk header cut off", pos);
        const std::uint64_t clen = u32_at(b, static_cast<std::size_t>(pos));
        const std::uint32_t ctype = u32_at(b, static_cast<std::size_t>(pos + 4));
        if (clen > length - pos - 8)
            return err("GLB_CHUNK_LENGTH_MISMATCH",
                       "chunk " + std::to_string(chunk) + " declares " + std::to_string(clen) +
                           " bytes but only " + std::to_string(length - pos - 8) + " follow",
                       pos);
        const std::uint64_t data = pos + 8;
        if (chunk == 0) {
            if (ctype != kJson)
                return err("GLB_UNEXPECTED_FIRST_CHUNK", "the first chunk is not JSON", pos + 4);
            parts.json = std::string_view(reinterpret_cast<const char*>(b.data() + data),
                                          static_cast<std::size_t>(clen));
            parts.json_offset = data;
        } else if (ctype == kBin) {
            if (parts.has_bin) return err("GLB_DUPLICATE_CHUNK", "a second BIN chunk", pos + 4);
            if (chunk != 1)
                return err("GLB_UNEXPECTED_BIN_CHUNK", "BIN is not the second chunk", pos + 4);
            parts.bin = b.subspan(static_cast<std::size_t>(data), static_cast<std::size_t>(clen));
            parts.has_bin = true;
        } else if (ctype == kJson) {
            return err("GLB_DUPLICATE_CHUNK", "a second JSON chunk", pos + 4);
        }  // other chunk types are ignored, as the spec says
        pos = data + clen;
        ++chunk;
    }
    if (chunk == 0) return err("GLB_UNEXPECTED_END_OF_CHUNK_HEADER", "no JSON chunk", 12);
    return parts;
}

std::vector<std::uint8_t> glb_frame(std::string_view json, std::uint64_t bin_size, bool force_bin,
                                    std::size_t* bin_offset) {
    const std::size_t jlen = (json.size() + 3) & ~std::size_t{3};
    const bool with_bin = force_bin || bin_size > 0;
    const std::size_t blen = (static_cast<std::size_t>(bin_size) + 3) & ~std::size_t{3};
    const std::size_t total = 12 + 8 + jlen + (with_bin ? 8 + blen : 0);
    // Appended piece by piece, the BIN zeroed only once.
    std::vector<std::uint8_t> out;
    out.reserve(total);
    auto put = [&](std::uint32_t v) {
        for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    };
    put(0x46546C67u);  // "glTF"
    put(2);
    put(static_cast<std::uint32_t>(total));
    put(static_cast<std::uint32_t>(jlen));
    put(kJson);
    out.insert(out.end(), json.begin(), json.end());
    out.insert(out.end(), jlen - json.size(), static_cast<std::uint8_t>(' '));
    if (with_bin) {
        put(static_cast<std::uint32_t>(blen));
        put(kBin);
    }
    if (bin_offset != nullptr) *bin_offset = out.size();
    out.resize(total);
    return out;
}

std::vector<std::uint8_t> build_glb(std::string_view json, std::span<const std::uint8_t> bin,
                                    bool force_bin) {
    std::size_t at = 0;
    std::vector<std::uint8_t> out = glb_frame(json, bin.size(), force_bin, &at);
    if (!bin.empty()) std::memcpy(out.data() + at, bin.data(), bin.size());
    return out;
}

}  // namespace meshpost::detail
