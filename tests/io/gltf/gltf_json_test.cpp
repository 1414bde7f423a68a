// SPDX-License-Identifier: Apache-2.0
// gltf::for_each_texture_slot (src/io/gltf/gltf_json.h), the one walk over a glTF
// material's texture slots that the reader (carrying a material) and the writer
// (writing it again) share: which members are slots, their paths, document order,
// "extras" left alone, and slots erased when the visitor says so.
#include "io/gltf/gltf_json.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace meshpost::detail::gltf {
namespace {

using nlohmann::json;

json material() {
    return json::parse(R"({
      "name": "m",
      "pbrMetallicRoughness": {"baseColorTexture": {"index": 0},
                               "metallicRoughnessTexture": {"index": 1, "texCoord": 1}},
      "normalTexture": {"index": 2, "scale": 0.5},
      "occlusionTexture": {"strength": 1},
      "emissiveTexture": {"index": 3},
      "extensions": {"KHR_materials_clearcoat": {"clearcoatTexture": {"index": 4},
                                                 "clearcoatFactor": 1}},
      "extras": {"myTexture": {"index": 9}},
      "Texture": {"index": 8}
    })");
}

TEST(GltfJson, TextureSlotsAreNamedTextureAndHoldAnIndex) {
    EXPECT_TRUE(is_texture_slot("normalTexture", json{{"index", 0}}));
    EXPECT_FALSE(is_texture_slot("normalTexture", json{{"scale", 1}}));
    EXPECT_FALSE(is_texture_slot("Texture", json{{"index", 0}}));
    EXPECT_FALSE(is_texture_slot("normalTexture", json::array({0})));
    EXPECT_FALSE(is_texture_slot("normalMap", json{{"index", 0}}));
}

TEST(GltfJson, EverySlotIsVisitedOnceWithItsPathButNotInsideExtras) {
    json m = material();
    const json before = m;
    std::vector<std::string> paths;
    for_each_texture_slot(m, [&](json& slot, const std::string& path) {
        EXPECT_TRUE(slot.contains("index")) << path;
        paths.push_back(path);
        return true;
    });
    // nlohmann::json keeps object members sorted by key.
    const std::vector<std::string> expected = {
        "/emissiveTexture", "/extensions/KHR_materials_clearcoat/clearcoatTexture",
        "/normalTexture", "/pbrMetallicRoughness/baseColorTexture",
        "/pbrMetallicRoughness/metallicRoughnessTexture"};
    EXPECT_EQ(paths, expected);
    EXPECT_EQ(m, before);
}

TEST(GltfJson, SlotsTheVisitorRejectsAreErasedAndTheOthersKeepItsChanges) {
    json m = material();
    for_each_texture_slot(m, [](json& slot, const std::string&) {
        const auto i = slot["index"].get<int>();
        if (i % 2 == 1) return false;
        slot["index"] = 10 + i;
        return true;
    });
    EXPECT_FALSE(m["pbrMetallicRoughness"].contains("metallicRoughnessTexture"));
    EXPECT_FALSE(m.contains("emissiveTexture"));
    EXPECT_EQ(m["pbrMetallicRoughness"]["baseColorTexture"]["index"], 10);
    EXPECT_EQ(m["normalTexture"]["index"], 12);
    EXPECT_EQ(m["normalTexture"]["scale"], 0.5);
    EXPECT_EQ(m["extensions"]["KHR_materials_clearcoat"]["clearcoatTexture"]["index"], 14);
    EXPECT_EQ(m["extras"]["myTexture"]["index"], 9);
    EXPECT_EQ(m["occlusionTexture"], json({{"strength", 1}}));
}

TEST(GltfJson, ANonObjectMaterialIsLeftAlone) {
    json m = json::array({json{{"baseColorTexture", {{"index", 0}}}}});
    int calls = 0;
    for_each_texture_slot(m, [&](json&, const std::string&) { return ++calls > 0; });
    EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace meshpost::detail::gltf
