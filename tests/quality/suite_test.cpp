// SPDX-License-Identifier: Apache-2.0
// The measuring instrument of issue 19: check_hard_surface() on generated shapes,
// `meshpost quality-check`, and the quick part of tools/bench/quality_suite.sh with its
// "no harm" criterion (criterion 1) for the default `meshpost refine`.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"

namespace meshpost {
namespace {

using json = nlohmann::json;

/// Fewer distance samples than the default: the shapes are small.
HardSurfaceOptions quick() {
    HardSurfaceOptions o;
    o.distance.samples = 20000;
    o.uv_samples = 20000;
    return o;
}

TEST(HardSurface, AShapeAgainstItselfIsUnchanged) {
    const Scene cube = Scene::from_mesh(test::cube());
    const HardSurfaceReport r = check_hard_surface(cube, cube, quick()).value();
    EXPECT_EQ(r.parts, 1u);
    EXPECT_EQ(r.max_part_growth, 0);
    // The 12 edges of the cube are 90 degree creases; the 6 diagonals are flat.
    EXPECT_EQ(r.input_hard_edges, 12u);
    EXPECT_NEAR(r.kept_hard_length, r.input_hard_length, 1e-9);
    EXPECT_EQ(r.flat_vertices, 0u);  // no new vertex
    EXPECT_LT(r.distance.rel(r.distance.hausdorff), 1e-6);
}

TEST(HardSurface, UniformButterflyMakesACubeAPillow) {
    const Mesh cube = test::cube();
    RefineOptions o;
    o.uniform = true;
    o.tension = Tension::off();
    o.levels = 1;
    const Mesh refined = refine(cube, o).value().mesh;
    const HardSurfaceReport r =
        check_hard_surface(Scene::from_mesh(cube), Scene::from_mesh(refined), quick()).value();
    // New edge points bulge out of the faces: the box grows, the flat faces bend
    // and the dihedral angles at the old creases fall below 30 degrees somewhere.
    EXPECT_GT(r.max_part_growth, 0.01);
    EXPECT_GT(r.flat_vertices, 0u);
    EXPECT_GT(r.flat_max_rel, 1e-3);
    EXPECT_EQ(r.flat_above_1e6, r.flat_vertices);
    EXPECT_GT(r.distance.rel(r.distance.b_to_a.max), 0.01);
}

TEST(HardSurface, SlidingTextureCoordinatesAreMeasured) {
    // A grid with u = x, v = y per vertex; the copy's u is shifted by 0.01.
    Mesh m = test::grid(8);
    AttributeChannel uv;
    uv.name = "TEXCOORD_0";
    uv.kind = AttributeKind::TexCoord;
    uv.components = 2;
    for (const Vec3f& p : m.positions) uv.values.insert(uv.values.end(), {p.x, p.y});
    m.attributes.push_back(uv);
    Mesh shifted = m;
    for (std::size_t i = 0; i < shifted.attributes[0].values.size(); i += 2)
        shifted.attributes[0].values[i] += 0.01f;
    const HardSurfaceReport same =
        check_hard_surface(Scene::from_mesh(m), Scene::from_mesh(m), quick()).value();
    EXPECT_GT(same.uv_samples_used, 10000u);
    EXPECT_LT(same.uv_max, 1e-5);
    const HardSurfaceReport slid =
        check_hard_surface(Scene::from_mesh(m), Scene::from_mesh(shifted), quick()).value();
    EXPECT_NEAR(slid.uv_mean, 0.01, 1e-4);
    EXPECT_NEAR(slid.uv_max, 0.01, 1e-4);
}

TEST(HardSurface, RejectsScenesWithDifferentParts) {
    Scene two = Scene::from_mesh(test::cube());
    two.shapes.push_back(two.shapes[0]);
    const auto r = check_hard_surface(Scene::from_mesh(test::cube()), two);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidMesh);
}

TEST(QualityCheckCli, ReportsThePillowOfARefinedCube) {
    const test::TempDir dir;
    ASSERT_TRUE(write_scene(Scene::from_mesh(test::cube()), dir.path / "cube.off").has_value());
    const auto refined = test::run(
        std::string(MESHPOST_CLI) + " refine " + test::quote(dir.path / "cube.off") + " -o " +
        test::quote(dir.path / "uniform.off") + " --uniform --no-tension -l 1 -q");
    ASSERT_EQ(refined.status, 0);
    const auto r = test::run(std::string(MESHPOST_CLI) + " quality-check " +
                             test::quote(dir.path / "cube.off") + " " +
                             test::quote(dir.path / "uniform.off") + " --json --samples 20000");
    ASSERT_EQ(r.status, 0) << r.out;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["parts"], 1);
    EXPECT_GT(j["max_part_growth"].get<double>(), 0.01);
    EXPECT_GT(j["flat_max_rel"].get<double>(), 1e-3);
    EXPECT_EQ(j["input_hard_edges"], 12);
}

/// Runs tools/bench/quality_suite.sh --quick into `dir` and returns its suite.json.
json run_quick_suite(const test::TempDir& dir) {
    const std::string cmd =
        "MESHPOST=" + test::quote(MESHPOST_CLI) + " " +
        test::quote(std::string(MESHPOST_SOURCE_DIR) + "/tools/bench/quality_suite.sh") +
        " --quick --no-images -j 2 --models " + test::quote(MESHPOST_SHARED_MODELS_DIR) + " " +
        test::quote(dir.path / "suite") + " >/dev/null";
    const auto r = test::run(cmd);
    EXPECT_EQ(r.status, 0) << cmd;
    return json::parse(test::read_bytes(dir.path / "suite" / "suite.json"));
}

#define MESHPOST_SKIP_WITHOUT_SUITE_TOOLS()                                                      \
    MESHPOST_SKIP_WITHOUT(test::shared_model("common-3d-test-models/fandisk.obj"));              \
    if (test::run("command -v jq >/dev/null 2>&1 && command -v bc >/dev/null 2>&1").status != 0) \
    GTEST_SKIP() << "tools/bench/quality_suite.sh needs jq and bc"

TEST(QualitySuite, QuickRunMeasuresEveryCase) {
    MESHPOST_SKIP_WITHOUT_SUITE_TOOLS();
    const test::TempDir dir;
    const json s = run_quick_suite(dir);
    ASSERT_EQ(s["summary"]["cases"], 6);
    EXPECT_EQ(s["summary"]["hard_cases"], 2);
    EXPECT_EQ(s["summary"]["failed"], 0);
    for (const auto& c : s["cases"]) {
        SCOPED_TRACE(c["id"].get<std::string>());
        for (const char* v : {"decoded", "uniform", "paper", "default"}) {
            ASSERT_TRUE(c[v].is_object()) << v;
            EXPECT_GT(c[v]["faces"].get<std::size_t>(), 0u) << v;
            EXPECT_GE(c[v]["hausdorff_rel"].get<double>(), c[v]["rms_rel"].get<double>()) << v;
        }
        // Uniform MBS splits every face into 4 per level.
        EXPECT_EQ(
            c["uniform"]["faces"].get<std::size_t>() % c["decoded"]["faces"].get<std::size_t>(),
            0u);
        ASSERT_TRUE(c["criteria"].is_object());
    }
    for (const auto& h : s["hard"]) {
        SCOPED_TRACE(h["id"].get<std::string>());
        ASSERT_TRUE(h["default"].is_object());
        EXPECT_EQ(h["default"]["parts"], 1);
        EXPECT_EQ(h["default"]["input"]["faces"], 12);
        ASSERT_TRUE(h["criteria"].is_object());
    }
    const auto md = test::read_bytes(dir.path / "suite" / "suite.md");
    EXPECT_NE(std::string(md.begin(), md.end()).find("| fandisk-r10-qp11 | sharp |"),
              std::string::npos);
}

// Criterion 1 of issue 19 for the default `meshpost refine`: on every case, RMS
// and Hausdorff distance to the original at most 1.02x and 1.05x the decoded
// mesh's. The paper's rules (--paper, the old defaults) fail it on the sharp cases
// (the cube and Box become pillows, fandisk spikes); the feature rules pass it.
TEST(QualitySuite, DefaultRefineDoesNoHarm) {
    MESHPOST_SKIP_WITHOUT_SUITE_TOOLS();
    const test::TempDir dir;
    const json s = run_quick_suite(dir);
    ASSERT_GT(s["summary"]["cases"].get<int>(), 0);
    for (const auto& c : s["cases"]) {
        ASSERT_TRUE(c["criteria"].is_object()) << c["id"];
        const auto& k = c["criteria"];
        EXPECT_TRUE(k["no_harm"].get<bool>())
            << c["id"].get<std::string>() << ": default refine RMS "
            << k["rms_vs_decoded"].get<double>() << "x and Hausdorff "
            << k["hausdorff_vs_decoded"].get<double>()
            << "x the decoded mesh's (limits 1.02x and 1.05x)";
    }
}

}  // namespace
}  // namespace meshpost
