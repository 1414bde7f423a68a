// SPDX-License-Identifier: Apache-2.0
// Every material texture slot of a glTF input reaches the glTF output (issue #21):
// base colour, metallicRoughness, normal (scale), occlusion (strength), emissive with
// KHR_texture_transform, and KHR_materials_* extension textures, each with its
// texCoord, texture, sampler (filters and wrap modes) and image bytes. GLB embeds the
// images; a .gltf writes them as files beside it (CLI review L15), not into its .bin.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;
using json = nlohmann::json;

namespace {

// Two 1x1 RGB PNGs (red, blue), made with zlib.
const std::vector<std::uint8_t> kRed = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48,
    0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
    0x00, 0x90, 0x77, 0x53, 0xde, 0x00, 0x00, 0x00, 0x0c, 0x49, 0x44, 0x41, 0x54, 0x78,
    0x9c, 0x63, 0xf8, 0xcf, 0xc0, 0x00, 0x00, 0x03, 0x01, 0x01, 0x00, 0xc9, 0xfe, 0x92,
    0xef, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
const std::vector<std::uint8_t> kBlue = {
    0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d, 0x49, 0x48,
    0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
    0x00, 0x90, 0x77, 0x53, 0xde, 0x00, 0x00, 0x00, 0x0c, 0x49, 0x44, 0x41, 0x54, 0x78,
    0x9c, 0x63, 0x60, 0x60, 0xf8, 0x0f, 0x00, 0x01, 0x03, 0x01, 0x00, 0x08, 0x89, 0xc2,
    0xec, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};

// A quad (two triangles) with normals and two UV sets, and one material that uses
// every kind of texture slot.
json textured_document() {
    std::vector<std::uint8_t> b;
    put_floats(b, {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0});      // 0: positions, 48
    put_floats(b, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});      // 48: normals, 48
    put_floats(b, {0, 0, 1, 0, 1, 1, 0, 1});                  // 96: uv0, 32
    put_floats(b, {0, 0, 0.5f, 0, 0.5f, 0.5f, 0, 0.5f});      // 128: uv1, 32
    for (const std::uint16_t i : {0, 1, 2, 0, 2, 3, 0, 0}) {  // 160: indices, 12 (+4 pad)
        b.push_back(static_cast<std::uint8_t>(i & 0xff));
        b.push_back(static_cast<std::uint8_t>(i >> 8));
    }
    const json material = {
        {"name", "every slot"},
        {"pbrMetallicRoughness",
         {{"baseColorFactor", {1, 0.5, 0.5, 1}},
          {"baseColorTexture", {{"index", 0}}},
          {"metallicRoughnessTexture", {{"index", 1}, {"texCoord", 1}}}}},
        {"normalTexture", {{"index", 2}, {"scale", 0.5}, {"texCoord", 1}}},
        {"occlusionTexture", {{"index", 1}, {"strength", 0.7}}},
        {"emissiveTexture",
         {{"index", 0},
          {"extensions",
           {{"KHR_texture_transform",
             {{"offset", {0.5, 0}}, {"rotation", 0.3}, {"scale", {2, 2}}, {"texCoord", 1}}}}}}},
        {"emissiveFactor", {1, 1, 1}},
        {"extensions",
         {{"KHR_materials_clearcoat",
           {{"clearcoatFactor", 1}, {"clearcoatTexture", {{"index", 2}}}}},
          {"KHR_materials_emissive_strength", {{"emissiveStrength", 2}}}}},
        {"extras", {{"note", "kept"}}}};
    return {
        {"asset", {{"version", "2.0"}}},
        {"extensionsUsed",
         {"KHR_texture_transform", "KHR_materials_clearcoat", "KHR_materials_emissive_strength"}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"name", "quad"}, {"mesh", 0}}}},
        {"meshes",
         {{{"name", "quad"},
           {"primitives",
            {{{"attributes",
               {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}, {"TEXCOORD_1", 3}}},
              {"indices", 4},
              {"material", 0}}}}}}},
        {"materials", {material}},
        {"textures",
         {{{"source", 0}, {"sampler", 0}}, {{"source", 1}, {"sampler", 1}}, {{"source", 1}}}},
        {"samplers",
         {{{"magFilter", 9728}, {"minFilter", 9986}, {"wrapS", 33648}, {"wrapT", 33071}},
          {{"wrapS", 33071}, {"name", "clamped"}}}},
        {"images",
         {{{"uri", "data:image/png;base64," + base64(kRed)}, {"name", "red"}},
          {{"uri", "data:image/png;base64," + base64(kBlue)}}}},
        {"buffers", {embedded_buffer(b)}},
        {"bufferViews",
         {buffer_view(0, 48), buffer_view(48, 48), buffer_view(96, 32), buffer_view(128, 32),
          buffer_view(160, 12)}},
        {"accessors",
         {position_accessor(0, 4, {0, 0, 0}, {1, 1, 0}), accessor(1, 5126, 4, "VEC3"),
          accessor(2, 5126, 4, "VEC2"), accessor(3, 5126, 4, "VEC2"),
          accessor(4, 5123, 6, "SCALAR")}}};
}

std::vector<std::uint8_t> image_bytes(const Doc& d, const json& im) {
    if (im.contains("uri")) {
        const std::string uri = im["uri"].get<std::string>();
        if (uri.starts_with("data:")) return unbase64(uri.substr(uri.find(',') + 1));
        return read_bytes(d.dir / uri);
    }
    const json& bv = d.j["bufferViews"][im["bufferView"].get<std::size_t>()];
    const std::size_t off = bv.value("byteOffset", std::size_t{0});
    const std::size_t len = bv["byteLength"].get<std::size_t>();
    EXPECT_EQ(bv["buffer"], 0);
    EXPECT_LE(off + len, d.bin.size());
    if (off + len > d.bin.size()) return {};
    return {d.bin.begin() + static_cast<std::ptrdiff_t>(off),
            d.bin.begin() + static_cast<std::ptrdiff_t>(off + len)};
}

// The material with every texture slot's index replaced by what it stands for: the
// texture object, its sampler object and its image's bytes (indices resolved away).
json resolved_material(const Doc& d, std::size_t m) {
    json mat = d.j["materials"][m];
    std::function<void(json&)> walk = [&](json& obj) {
        for (auto& [key, v] : obj.items()) {
            if (!v.is_object()) continue;
            if (key.ends_with("Texture") && v.contains("index")) {
                json tex = d.j["textures"][v["index"].get<std::size_t>()];
                if (tex.contains("sampler"))
                    tex["sampler"] = d.j["samplers"][tex["sampler"].get<std::size_t>()];
                const json& im = d.j["images"][tex["source"].get<std::size_t>()];
                tex["source"] = base64(image_bytes(d, im));
                if (im.contains("name")) tex["image name"] = im["name"];
                v["index"] = tex;
            }
            walk(v);
        }
    };
    walk(mat);
    return mat;
}

}  // namespace

TEST(GltfMaterial, EveryTextureSlotWithItsSamplerAndImageIsKept) {
    const TempDir tmp;
    const fs::path in = tmp.path / "textured.gltf";
    const std::string text = textured_document().dump();
    write_bytes(in, as_bytes(text));
    auto d = read_scene(in);
    ASSERT_TRUE(d) << d.error().to_string();
    const Doc input = load(in);
    const json want = resolved_material(input, 0);
    for (const bool draco : {false, true})
        for (const char* name : {"out.glb", "out.gltf"}) {
            SCOPED_TRACE(std::string(name) + (draco ? " --draco" : ""));
            const fs::path dir = tmp.path / (draco ? "draco" : "plain");
            fs::create_directories(dir);
            const fs::path out = dir / name;
            WriteOptions wo;
            wo.draco = draco;
            auto w = write_scene(d->scene, out, wo);
            ASSERT_TRUE(w) << w.error().to_string();
            for (const Diagnostic& g : *w) EXPECT_NE(g.kind, Diagnostic::Kind::Loss) << g.message;
            const Doc output = load(out);
            EXPECT_EQ(resolved_material(output, 0), want);
            // One output texture, sampler and image per input one (none merged, none added).
            EXPECT_EQ(output.j["textures"].size(), 3u);
            EXPECT_EQ(output.j["samplers"].size(), 2u);
            EXPECT_EQ(output.j["images"].size(), 2u);
            for (const char* e : {"KHR_texture_transform", "KHR_materials_clearcoat",
                                  "KHR_materials_emissive_strength"}) {
                const json& used = output.j["extensionsUsed"];
                EXPECT_NE(std::find(used.begin(), used.end(), e), used.end()) << e;
            }
            if (std::string(name) == "out.gltf") {
                // L15: images are files beside the .gltf, not bytes of its .bin.
                for (const json& im : output.j["images"]) {
                    ASSERT_TRUE(im.contains("uri"));
                    const std::string uri = im["uri"].get<std::string>();
                    EXPECT_FALSE(uri.starts_with("data:"));
                    EXPECT_EQ(uri.find('/'), std::string::npos);
                    EXPECT_TRUE(fs::exists(dir / uri)) << uri;
                }
                const auto bin = read_bytes(dir / "out.bin");
                for (const auto& png : {kRed, kBlue})
                    EXPECT_EQ(std::search(bin.begin(), bin.end(), png.begin(), png.end()),
                              bin.end());
                // Another output in the same folder names its images after itself, as
                // its .bin: it never replaces out.gltf's (two models' DuckCM.png did).
                auto w2 = write_scene(d->scene, dir / "other.gltf", wo);
                ASSERT_TRUE(w2) << w2.error().to_string();
                const Doc other = load(dir / "other.gltf");
                ASSERT_EQ(other.j["images"].size(), output.j["images"].size());
                for (std::size_t i = 0; i < other.j["images"].size(); ++i) {
                    const std::string a = output.j["images"][i]["uri"],
                                      b = other.j["images"][i]["uri"];
                    EXPECT_TRUE(a.starts_with("out_")) << a;
                    EXPECT_TRUE(b.starts_with("other_")) << b;
                    EXPECT_EQ(read_bytes(dir / a), read_bytes(dir / b));
                }
            }
            if (node_tools_missing("gltf-validator").empty()) {
                // No error, and no warning the input does not have (it has
                // MESH_PRIMITIVE_GENERATED_TANGENT_SPACE: a normal map, no TANGENT).
                const json vi = json::parse(run_node("validate-gltf.mjs", quote(in)).out);
                std::set<std::string> input_codes;
                for (const json& m : vi["messages"]) input_codes.insert(m["code"]);
                const auto r = run_node("validate-gltf.mjs", quote(out));
                const json v = json::parse(r.out);
                EXPECT_EQ(v["errors"], 0) << r.out;
                for (const json& m : v["messages"])
                    EXPECT_TRUE(m["severity"] > 1 || input_codes.count(m["code"]) > 0) << r.out;
            }
        }
}
