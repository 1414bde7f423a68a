// SPDX-License-Identifier: Apache-2.0
// Integer feature ids (EXT_mesh_features' _FEATURE_ID_n, any integer custom attribute)
// keep their names through a glTF input, are never blended by refinement (a new vertex
// takes an endpoint's id), and are written back under their names as whole numbers
// (issue #21, item 3; as FLOAT, not yet with an integer component type). A second
// custom attribute, which Draco's decoder drops, is named in a warning.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "helpers.h"
#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"
#include "meshpost/refine.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;
using json = nlohmann::json;

namespace {

// A 3 x 3 grid of vertices (8 triangles, bent so that adaptive refinement splits edges
// too) whose left and right halves are features 3 and 7 (_FEATURE_ID_0, UNSIGNED_SHORT),
// with a float _TEMPERATURE that rises across it.
json feature_document() {
    std::vector<float> pos;
    std::vector<std::uint16_t> fid;
    std::vector<float> temp;
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x) {
            pos.insert(pos.end(), {float(x), float(y), x == 1 && y == 1 ? 0.8f : 0.0f});
            fid.push_back(x < 2 ? 3 : 7);
            temp.push_back(10.0f * x);
        }
    std::vector<std::uint16_t> idx;
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) {
            const auto v = static_cast<std::uint16_t>(3 * y + x);
            idx.insert(idx.end(), {v, std::uint16_t(v + 1), std::uint16_t(v + 4), v,
                                   std::uint16_t(v + 4), std::uint16_t(v + 3)});
        }
    std::vector<std::uint8_t> b;
    put_padded(b, pos.data(), 4 * pos.size());
    const std::size_t fid_at = b.size();
    put_padded(b, fid.data(), 2 * fid.size());
    const std::size_t temp_at = b.size();
    put_padded(b, temp.data(), 4 * temp.size());
    const std::size_t idx_at = b.size();
    put_padded(b, idx.data(), 2 * idx.size());
    return {{"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"mesh", 0}}}},
            {"meshes",
             {{{"primitives",
                {{{"attributes", {{"POSITION", 0}, {"_FEATURE_ID_0", 1}, {"_TEMPERATURE", 2}}},
                  {"indices", 3}}}}}}},
            {"buffers", {embedded_buffer(b)}},
            {"bufferViews",
             {buffer_view(0, 4 * pos.size()), buffer_view(fid_at, 2 * fid.size()),
              buffer_view(temp_at, 4 * temp.size()), buffer_view(idx_at, 2 * idx.size())}},
            {"accessors",
             {position_accessor(0, 9, {0, 0, 0}, {2, 2, 0.8}), accessor(1, 5123, 9, "SCALAR"),
              accessor(2, 5126, 9, "SCALAR"), accessor(3, 5123, 24, "SCALAR")}}};
}

}  // namespace

TEST(GltfFeatureId, IdsKeepTheirNameAreNeverBlendedAndAreWrittenAsWholeNumbers) {
    const TempDir tmp;
    const fs::path in = tmp.path / "features.gltf";
    const std::string text = feature_document().dump();
    write_bytes(in, as_bytes(text));
    auto d = read_scene(in);
    ASSERT_TRUE(d) << d.error().to_string();
    ASSERT_EQ(d->scene.shapes.size(), 1u);
    const Mesh& m = d->scene.shapes[0].mesh;
    const AttributeChannel* id = m.find(std::string_view("_FEATURE_ID_0"));
    ASSERT_NE(id, nullptr) << "the id's name is lost";
    EXPECT_EQ(id->kind, AttributeKind::Id);
    // Draco's decoder reads one custom attribute a primitive (the first by name): the
    // other is reported by name, not dropped silently.
    EXPECT_EQ(m.find(std::string_view("_TEMPERATURE")), nullptr);
    EXPECT_TRUE(has_diagnostic(d->diagnostics, Diagnostic::Kind::Loss, "_TEMPERATURE"));

    for (const bool uniform : {true, false}) {
        SCOPED_TRACE(uniform ? "uniform" : "adaptive");
        auto r = refine(m, refine_options(2, uniform));
        ASSERT_TRUE(r) << r.error().to_string();
        ASSERT_GT(r->mesh.vertex_count(), m.vertex_count());
        const AttributeChannel* rid = r->mesh.find(std::string_view("_FEATURE_ID_0"));
        ASSERT_NE(rid, nullptr);
        // Ids: only the input's values, never a blend (5 would be the midpoint of 3 and 7).
        const std::set<float> ids(rid->values.begin(), rid->values.end());
        EXPECT_EQ(ids, (std::set<float>{3.0f, 7.0f}));

        Scene out = d->scene;
        out.shapes[0].mesh = r->mesh;
        for (const bool draco : {false, true}) {
            SCOPED_TRACE(draco ? "--draco" : "plain");
            const fs::path glb = tmp.path / (draco ? "draco.glb" : "plain.glb");
            WriteOptions wo;
            wo.draco = draco;
            auto w = write_scene(out, glb, wo);
            ASSERT_TRUE(w) << w.error().to_string();
            const json j = document_json(read_bytes(glb));
            const json& attrs = j["meshes"][0]["primitives"][0]["attributes"];
            ASSERT_TRUE(attrs.contains("_FEATURE_ID_0")) << attrs.dump();
            // Written as FLOAT (which EXT_mesh_features allows for feature ids), whole
            // numbers: Draco's GltfEncoder drops integer GENERIC attributes.
            const json& acc = j["accessors"][attrs["_FEATURE_ID_0"].get<std::size_t>()];
            EXPECT_EQ(acc["type"], "SCALAR") << acc.dump();
            EXPECT_FALSE(acc.value("normalized", false));
            if (node_tools_missing("gltf-validator").empty()) {
                const auto v = run_node("validate-gltf.mjs", quote(glb));
                EXPECT_EQ(json::parse(v.out)["errors"], 0) << v.out;
            }
            auto back = read_scene(glb);
            ASSERT_TRUE(back) << back.error().to_string();
            // Names of Draco-compressed input primitives' custom attributes are not
            // restored yet (docs/gltf.md, "Not done yet").
            if (draco) continue;
            const AttributeChannel* bid =
                back->scene.shapes[0].mesh.find(std::string_view("_FEATURE_ID_0"));
            ASSERT_NE(bid, nullptr);
            EXPECT_EQ(bid->kind, AttributeKind::Id);
            const std::set<float> back_ids(bid->values.begin(), bid->values.end());
            EXPECT_EQ(back_ids, (std::set<float>{3.0f, 7.0f}));
        }
    }
}
