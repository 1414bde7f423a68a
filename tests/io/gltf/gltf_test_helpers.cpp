// SPDX-License-Identifier: Apache-2.0
#include "io/gltf/gltf_test_helpers.h"

#include <cstring>

#include "io_helpers.h"

namespace meshpost::test::gltf {

using json = nlohmann::json;

namespace {

constexpr const char* kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

bool is_glb(std::span<const std::uint8_t> bytes) {
    return bytes.size() >= 20 && std::memcmp(bytes.data(), "glTF", 4) == 0;
}

// The value of one base64 character; -1 for '=' and anything outside the alphabet.
int sextet(char c) {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

std::uint32_t u32_at(std::span<const std::uint8_t> bytes, std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
}

}  // namespace

std::string base64(std::span<const std::uint8_t> in) {
    std::string out;
    for (std::size_t i = 0; i < in.size(); i += 3) {
        const std::uint32_t n = (std::uint32_t{in[i]} << 16) |
                                (i + 1 < in.size() ? std::uint32_t{in[i + 1]} << 8 : 0) |
                                (i + 2 < in.size() ? std::uint32_t{in[i + 2]} : 0);
        out += kB64[(n >> 18) & 63];
        out += kB64[(n >> 12) & 63];
        out += i + 1 < in.size() ? kB64[(n >> 6) & 63] : '=';
        out += i + 2 < in.size() ? kB64[n & 63] : '=';
    }
    return out;
}

std::vector<std::uint8_t> unbase64(std::string_view s) {
    // Four characters at a time, the inverse of base64() above (not a bit accumulator
    // like the reader's, so the two do not share a mistake).
    std::vector<std::uint8_t> out;
    for (std::size_t i = 0; i < s.size(); i += 4) {
        std::array<int, 4> v{-1, -1, -1, -1};
        for (std::size_t k = 0; k < 4 && i + k < s.size(); ++k) v[k] = sextet(s[i + k]);
        if (v[0] < 0 || v[1] < 0) break;
        out.push_back(static_cast<std::uint8_t>((v[0] << 2) | (v[1] >> 4)));
        if (v[2] < 0) break;
        out.push_back(static_cast<std::uint8_t>(((v[1] & 15) << 4) | (v[2] >> 2)));
        if (v[3] < 0) break;
        out.push_back(static_cast<std::uint8_t>(((v[2] & 3) << 6) | v[3]));
    }
    return out;
}

void put_floats(std::vector<std::uint8_t>& b, std::initializer_list<float> values) {
    for (const float f : values) {
        std::uint8_t x[4];
        std::memcpy(x, &f, 4);
        b.insert(b.end(), x, x + 4);
    }
}

void put_padded(std::vector<std::uint8_t>& b, const void* data, std::size_t size) {
    const auto* c = static_cast<const std::uint8_t*>(data);
    b.insert(b.end(), c, c + size);
    while (b.size() % 4 != 0) b.push_back(0);
}

json embedded_buffer(const std::vector<std::uint8_t>& b) {
    return {{"byteLength", b.size()}, {"uri", "data:application/octet-stream;base64," + base64(b)}};
}

json buffer_view(std::size_t offset, std::size_t length) {
    return {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}};
}

json accessor(std::size_t view, int component_type, std::size_t count, const char* type) {
    return {
        {"bufferView", view}, {"componentType", component_type}, {"count", count}, {"type", type}};
}

json position_accessor(std::size_t view, std::size_t count, const json& min, const json& max) {
    json a = accessor(view, 5126, count, "VEC3");
    a["min"] = min;
    a["max"] = max;
    return a;
}

json document_json(std::span<const std::uint8_t> file_bytes) {
    if (!is_glb(file_bytes)) return json::parse(file_bytes.begin(), file_bytes.end());
    const std::uint32_t len = u32_at(file_bytes, 12);
    return json::parse(file_bytes.begin() + 20, file_bytes.begin() + 20 + len);
}

Doc load(const std::filesystem::path& file) {
    Doc d;
    d.dir = file.parent_path();
    const auto bytes = read_bytes(file);
    d.j = document_json(bytes);
    if (is_glb(bytes)) {
        const std::size_t at = 20 + std::size_t{u32_at(bytes, 12)};
        if (at + 8 <= bytes.size()) {
            const std::uint32_t bin_len = u32_at(bytes, at);
            d.bin.assign(bytes.begin() + static_cast<std::ptrdiff_t>(at + 8),
                         bytes.begin() + static_cast<std::ptrdiff_t>(at + 8 + bin_len));
        }
    }
    return d;
}

}  // namespace meshpost::test::gltf
