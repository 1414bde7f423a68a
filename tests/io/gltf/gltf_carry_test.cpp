// SPDX-License-Identifier: Apache-2.0
// Skins, animations and cameras of a glTF input reach the glTF output (issue #21) on the
// right nodes, also when the decoder numbers the nodes differently from the document
// (Draco's scene decoder numbers them in preorder from the scene roots).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;
using json = nlohmann::json;

namespace {

// Node 0 "root" has children [2, 1] (document order), so the decoded scene numbers
// them root, joint, mesh. Node 1 "mesh" is skinned with joint node 2 "joint", which an
// animation moves and which carries a camera.
json skinned_document() {
    std::vector<std::uint8_t> b;
    put_floats(b, {0, 0, 0, 1, 0, 0, 0, 1, 0});                       // 0: positions, 36 bytes
    for (int v = 0; v < 3; ++v) b.insert(b.end(), {0, 0, 0, 0});      // 36: joints, 12 bytes
    for (int v = 0; v < 3; ++v) put_floats(b, {1, 0, 0, 0});          // 48: weights, 48 bytes
    put_floats(b, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});  // 96: IBM, 64 bytes
    put_floats(b, {0, 1});                                            // 160: times, 8 bytes
    put_floats(b, {0, 0, 0, 0, 2, 0});                                // 168: translations, 24
    json j = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes",
         {{{"name", "root"}, {"children", {2, 1}}},
          {{"name", "mesh"}, {"mesh", 0}, {"skin", 0}},
          {{"name", "joint"}, {"camera", 0}}}},
        {"cameras", {{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.1}}}}}},
        {"meshes",
         {{{"primitives",
            {{{"attributes", {{"POSITION", 0}, {"JOINTS_0", 1}, {"WEIGHTS_0", 2}}}}}}}}},
        {"skins", {{{"joints", {2}}, {"inverseBindMatrices", 3}}}},
        {"animations",
         {{{"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "translation"}}}}}},
           {"samplers", {{{"input", 4}, {"output", 5}}}}}}},
        {"buffers", {embedded_buffer(b)}},
        {"bufferViews",
         {buffer_view(0, 36), buffer_view(36, 12), buffer_view(48, 48), buffer_view(96, 64),
          buffer_view(160, 8), buffer_view(168, 24)}},
        {"accessors",
         {position_accessor(0, 3, {0, 0, 0}, {1, 1, 0}), accessor(1, 5121, 3, "VEC4"),
          accessor(2, 5126, 3, "VEC4"), accessor(3, 5126, 1, "MAT4"),
          accessor(4, 5126, 2, "SCALAR"), accessor(5, 5126, 2, "VEC3")}}};
    // Keyframe times: an animation sampler's input needs its min and max.
    j["accessors"][4]["min"] = json::array({0});
    j["accessors"][4]["max"] = json::array({1});
    return j;
}

std::size_t node_named(const json& j, const std::string& name) {
    for (std::size_t i = 0; i < j["nodes"].size(); ++i)
        if (j["nodes"][i].value("name", std::string()) == name) return i;
    ADD_FAILURE() << "no node named " << name;
    return 0;
}

// skinned_document() written as skinned.gltf in `tmp`, read back.
Result<Decoded> read_skinned(const TempDir& tmp) {
    const std::string text = skinned_document().dump();
    const fs::path in = tmp.path / "skinned.gltf";
    write_bytes(in, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
    return read_scene(in);
}

}  // namespace

TEST(GltfCarry, SkinAnimationAndCameraStayOnTheirNodesWhenTheDecoderRenumbersThem) {
    const TempDir tmp;
    auto d = read_skinned(tmp);
    ASSERT_TRUE(d) << d.error().to_string();
    for (const char* ext : {"out.glb", "out.gltf"}) {
        SCOPED_TRACE(ext);
        const fs::path out = tmp.path / ext;
        auto w = write_scene(d->scene, out);
        ASSERT_TRUE(w) << w.error().to_string();
        for (const Diagnostic& g : *w) EXPECT_EQ(g.message.find("dropped"), std::string::npos);
        const json j = document_json(read_bytes(out));
        const std::size_t mesh = node_named(j, "mesh"), joint = node_named(j, "joint");
        // The decoder's (and so the output's) order is preorder: the test is only a
        // test of the node map if it differs from the document's.
        EXPECT_EQ(joint, 1u);
        EXPECT_EQ(mesh, 2u);
        ASSERT_TRUE(j["nodes"][mesh].contains("skin"));
        ASSERT_TRUE(j["nodes"][mesh].contains("mesh"));
        const json& skin = j["skins"][j["nodes"][mesh]["skin"].get<std::size_t>()];
        EXPECT_EQ(skin["joints"], json::array({joint}));
        ASSERT_EQ(j["animations"].size(), 1u);
        EXPECT_EQ(j["animations"][0]["channels"][0]["target"]["node"], joint);
        ASSERT_TRUE(j["nodes"][joint].contains("camera"));
        EXPECT_EQ(j["cameras"][j["nodes"][joint]["camera"].get<std::size_t>()]["type"],
                  "perspective");
        // The animation's keyframes are the input's bytes.
        const json& out_acc =
            j["accessors"][j["animations"][0]["samplers"][0]["output"].get<std::size_t>()];
        EXPECT_EQ(out_acc["count"], 2);
        EXPECT_EQ(out_acc["type"], "VEC3");
        if (node_tools_missing("gltf-validator").empty()) {
            const auto r = run_node("validate-gltf.mjs", quote(out));
            const json v = json::parse(r.out);
            EXPECT_EQ(v["errors"], 0) << r.out;
        }
    }
}

// Reading them is no loss; writing another format is one, named by the writer: a
// glTF-to-GLB run has no loss (so --strict passes), a glTF-to-VRML one says what
// is dropped, with the counts.
TEST(GltfCarry, OnlyWritersOfOtherFormatsReportThemLost) {
    const TempDir tmp;
    auto d = read_skinned(tmp);
    ASSERT_TRUE(d) << d.error().to_string();
    for (const Diagnostic& g : d->diagnostics)
        EXPECT_NE(g.kind, Diagnostic::Kind::Loss) << g.to_string();
    auto glb = write_scene(d->scene, tmp.path / "out.glb");
    ASSERT_TRUE(glb) << glb.error().to_string();
    for (const Diagnostic& g : *glb) EXPECT_NE(g.kind, Diagnostic::Kind::Loss) << g.to_string();
    for (const char* ext : {"out.wrl", "out.x3d", "out.ply", "out.drc"}) {
        SCOPED_TRACE(ext);
        auto w = write_scene(d->scene, tmp.path / ext);
        ASSERT_TRUE(w) << w.error().to_string();
        std::size_t found = 0;
        for (const Diagnostic& g : *w)
            found += g.kind == Diagnostic::Kind::Loss &&
                     g.message ==
                         "1 glTF animation, 1 glTF skin, 1 node with a glTF camera dropped (only "
                         "glTF/GLB output keeps them)";
        EXPECT_EQ(found, 1u);
    }
}
