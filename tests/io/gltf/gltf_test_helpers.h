// SPDX-License-Identifier: Apache-2.0
// Building glTF documents by hand and reading written ones back, for the glTF suites:
// base64 data URIs, little-endian buffer bytes, the buffer/bufferView/accessor objects
// (glTF 2.0 §5.3, §5.10, §5.11), and the JSON (and BIN) of a .gltf or .glb file, parsed
// here independently of the reader under test.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace meshpost::test::gltf {

/// RFC 4648 base64 with '=' padding.
std::string base64(std::span<const std::uint8_t> in);
/// The bytes of `s`, up to its first '=' or non-alphabet character.
std::vector<std::uint8_t> unbase64(std::string_view s);

/// Appends each float's 4 bytes (host order; the tests run little-endian).
void put_floats(std::vector<std::uint8_t>& b, std::initializer_list<float> values);
/// Appends `size` bytes, then zeros up to a multiple of 4 (glTF accessor alignment).
void put_padded(std::vector<std::uint8_t>& b, const void* data, std::size_t size);

/// {"byteLength", "uri": data:application/octet-stream;base64,...} holding `b`.
nlohmann::json embedded_buffer(const std::vector<std::uint8_t>& b);
/// A view of buffer 0.
nlohmann::json buffer_view(std::size_t offset, std::size_t length);
/// An accessor without min/max, e.g. accessor(1, 5126, 4, "VEC3").
nlohmann::json accessor(std::size_t view, int component_type, std::size_t count, const char* type);
/// A FLOAT VEC3 accessor with the min and max glTF requires of POSITION.
nlohmann::json position_accessor(std::size_t view, std::size_t count, const nlohmann::json& min,
                                 const nlohmann::json& max);

/// The JSON of a written file: a GLB's JSON chunk, or the whole text of a .gltf.
nlohmann::json document_json(std::span<const std::uint8_t> file_bytes);

/// A document as read back: its JSON, the GLB BIN chunk (if any) and the folder of
/// its side files.
struct Doc {
    nlohmann::json j;
    std::vector<std::uint8_t> bin;
    std::filesystem::path dir;
};
Doc load(const std::filesystem::path& file);

}  // namespace meshpost::test::gltf
