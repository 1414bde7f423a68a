// SPDX-License-Identifier: Apache-2.0
// Internal: small readers of glTF JSON fields, shared by the glTF reader
// (gltf_reader.cpp), its direct accessor path (gltf_direct.cpp) and the glTF writer
// (gltf_writer.cpp).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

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

/// Whether `key: v` is a texture slot: glTF names every textureInfo "...Texture"
/// (baseColorTexture, normalTexture, KHR_materials_clearcoat's clearcoatTexture, ...),
/// an object with an "index".
inline bool is_texture_slot(const std::string& key, const nlohmann::json& v) {
    return key.size() > 7 && key.ends_with("Texture") && v.is_object() && v.contains("index");
}

/// Calls `visit(slot, path)` for every texture slot (is_texture_slot) of a glTF
/// material, at any depth (pbrMetallicRoughness, the KHR_materials_* extensions), in
/// document order, but not inside "extras". `path` is the slot's JSON pointer below the
/// material ("/pbrMetallicRoughness/baseColorTexture"), `at` that of `material`
/// itself. A slot for which `visit` returns false is erased from its object.
/// Nothing happens when `material` is not an object.
template <class Visit>
void for_each_texture_slot(nlohmann::json& material, Visit&& visit, const std::string& at = {}) {
    static_assert(std::is_invocable_r_v<bool, Visit&, nlohmann::json&, const std::string&>);
    if (!material.is_object()) return;
    for (auto it = material.begin(); it != material.end();) {
        const std::string key = it.key();
        const std::string path = at + "/" + key;
        if (key != "extras" && is_texture_slot(key, *it)) {
            if (!visit(*it, path)) {
                it = material.erase(it);
                continue;
            }
        } else if (key != "extras") {
            for_each_texture_slot(*it, visit, path);
        }
        ++it;
    }
}

}  // namespace meshpost::detail::gltf
