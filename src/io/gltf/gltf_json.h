// SPDX-License-Identifier: Apache-2.0
// Internal: small readers of glTF JSON fields, shared by the glTF reader
// (gltf_reader.cpp) and its direct accessor path (gltf_direct.cpp).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace meshpost::detail::gltf {

/// `j[key]` if it is an unsigned number, else `def`.
inline std::uint64_t get_u64(const nlohmann::json& j, const char* key, std::uint64_t def = 0) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number_unsigned()) return def;
    return it->get<std::uint64_t>();
}

/// Bytes of one component of a glTF componentType; 0 if unknown.
inline std::uint64_t component_size(std::uint64_t type) {
    switch (type) {
        case 5120:
        case 5121:
            return 1;
        case 5122:
        case 5123:
            return 2;
        case 5125:
        case 5126:
            return 4;
        default:
            return 0;
    }
}

/// Components of a glTF accessor type ("VEC3" -> 3); 0 if unknown.
inline std::uint64_t type_components(const std::string& t) {
    if (t == "SCALAR") return 1;
    if (t == "VEC2") return 2;
    if (t == "VEC3") return 3;
    if (t == "VEC4") return 4;
    if (t == "MAT2") return 4;
    if (t == "MAT3") return 9;
    if (t == "MAT4") return 16;
    return 0;
}

}  // namespace meshpost::detail::gltf
