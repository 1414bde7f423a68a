// SPDX-License-Identifier: Apache-2.0
// The glTF census of issue #21 (tools/checks/gltf_census.py) as a test: every glTF/GLB
// sample of ../shared/models refined with the default rules and with --paper, checked
// with the Khronos validator, and its parts counted in the input and the output
// (tools/checks/node/gltf-census.mjs). What the output must show:
//   - no validator error, and no validator warning that the input does not have too;
//   - indexed output: at most 1.05 vertices per distinct attribute tuple;
//   - every counted part (meshes, skins, animations, morph targets, cameras, textures,
//     samplers, material texture slots, ...) as many as in the input, except the known
//     losses below, each of which must be reported on standard error as a warning;
//   - three.js (GLTFLoader, AnimationMixer at t = 1 s) finds the same meshes, skinned
//     meshes, animations and cameras as in `meshpost convert` of the input, and (default
//     rules) the posed bounding box within 1 % of its diagonal.
// The known losses are a ratchet: a loss not listed fails, and so does a listed one that
// no longer happens (remove it from the list). docs/gltf.md has the table.
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "io_helpers.h"

using namespace meshpost::test;

namespace {

using json = nlohmann::json;

// (sample stem, part) -> the word that the reader's warning uses for it ("" when the
// loss is silent today, which the test reports as a failure of its own).
// By the refine options: morph targets are not written with --draco yet.
const std::map<std::pair<std::string, std::string>, std::string>& known_losses(
    const std::string& options) {
    static const std::map<std::pair<std::string, std::string>, std::string> none;
    static const std::map<std::pair<std::string, std::string>, std::string> draco = {
        {{"MorphPrimitivesTest", "morphTargets"}, "morph targets"},
    };
    return options.find("--draco") != std::string::npos ? draco : none;
}

const char* const kParts[] = {"meshes",   "primitives",   "nodes",       "skins",  "animations",
                              "channels", "morphTargets", "cameras",     "images", "textures",
                              "samplers", "materials",    "textureSlots"};

void check_census(const std::string& options, bool check_pose) {
    MESHPOST_SKIP_WITHOUT(kModels / "glTF-Sample-Assets");
    if (const std::string missing = node_tools_missing("gltf-validator"); !missing.empty())
        GTEST_FAIL() << missing;
    if (const std::string missing = node_tools_missing("draco3d"); !missing.empty())
        GTEST_FAIL() << missing;
    const TempDir tmp;
    const CommandResult r =
        run("python3 " + quote(kToolsDir / "checks/gltf_census.py") + " " + quote(MESHPOST_CLI) +
            " --models " + quote(kModels) + " --out " + quote(tmp.path) + " --json -- " + options);
    ASSERT_EQ(r.status, 0) << r.out;
    std::istringstream lines(r.out);
    std::string line;
    int measured = 0;
    while (std::getline(lines, line)) {
        const json rec = json::parse(line);
        if (rec.value("absent", false)) continue;
        const std::string sample = rec["sample"].get<std::string>();
        const std::string stem = fs::path(sample).stem().string();
        SCOPED_TRACE(sample + " " + options);
        ASSERT_EQ(rec["exit"].get<int>(), 0) << rec.dump();
        ++measured;
        const json& v = rec["validator"];
        EXPECT_EQ(v["errors"].get<int>(), 0) << v.dump();
        // No warning that the input does not have itself (BrainStem and RiggedSimple
        // have NODE_SKINNED_MESH_NON_ROOT: their skinned mesh node has a parent).
        std::set<std::string> input_codes;
        for (const json& c : rec["validator_input"]["codes"])
            input_codes.insert(c.get<std::string>());
        for (const json& c : v["codes"])
            EXPECT_TRUE(input_codes.count(c.get<std::string>())) << "validator warning " << c;
        const json& in = rec["input"];
        const json& out = rec["output"];
        const double vertices = out["vertices"].get<double>();
        const double distinct = out["distinctTuples"].get<double>();
        EXPECT_LE(vertices, 1.05 * distinct) << "not indexed: " << vertices << " vertices for "
                                             << distinct << " distinct attribute tuples";
        // three.js: the same objects as the unrefined conversion, posed at t = 1 s
        // (AnimationMixer, skinning applied) within 1 % of the bounding box diagonal.
        if (rec.contains("three")) {
            const json& t = rec["three"];
            const json& ref = rec["three_reference"];
            ASSERT_FALSE(t.contains("error")) << t.dump();
            for (const char* k : {"meshes", "skinnedMeshes", "animations", "cameras"})
                EXPECT_EQ(t[k], ref[k]) << "three.js " << k;
            EXPECT_EQ(t["morphTargets"], ref["morphTargets"]) << "three.js morph targets";
            if (check_pose) {
                EXPECT_LE(rec["pose_deviation"].get<double>(), 0.01) << t.dump() << "\n"
                                                                     << ref.dump();
                // Morph targets in full (influence 1): refined vs unrefined, same bound.
                if (ref["morphTargets"].get<int>() > 0) {
                    ASSERT_TRUE(rec.contains("pose_deviation_morph1")) << rec.dump();
                    EXPECT_LE(rec["pose_deviation_morph1"].get<double>(), 0.01)
                        << rec["three_morph1"].dump() << "\n"
                        << rec["three_reference_morph1"].dump();
                }
            }
        }
        std::string warnings;
        for (const json& w : rec["warnings"]) warnings += w.get<std::string>() + "\n";
        for (const char* part : kParts) {
            const auto k = known_losses(options).find({stem, part});
            const bool equal = in[part] == out[part];
            if (k == known_losses(options).end()) {
                EXPECT_TRUE(equal) << part << ": " << in[part] << " in, " << out[part] << " out";
            } else {
                EXPECT_FALSE(equal) << part << " is kept now: remove it from known_losses()";
                if (!equal && !k->second.empty()) {
                    EXPECT_NE(warnings.find(k->second), std::string::npos)
                        << part << " lost without a warning naming " << k->second << ":\n"
                        << warnings;
                }
            }
        }
    }
    EXPECT_GT(measured, 0);
}

}  // namespace

TEST(GltfCensus, DefaultRulesKeepTheSamplesPartsAndValidate) { check_census("", true); }

// The paper's rules round the samples' box corners off by up to 5 % of the diagonal at
// rest (the refinement itself, not the skinning): no 1 % bound on the posed box there.
TEST(GltfCensus, PaperRulesKeepTheSamplesPartsAndValidate) { check_census("--paper", false); }

// KHR_draco_mesh_compression output (the census decodes it with draco3d; no three.js).
TEST(GltfCensus, DracoOutputKeepsTheSamplesPartsAndValidates) { check_census("--draco", false); }
