// SPDX-License-Identifier: Apache-2.0
// simplify() and `meshpost roundtrip` / `meshpost compare` end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/experiment/simplify.h"
#include "meshpost/quality.h"

namespace meshpost {
namespace {

using json = nlohmann::json;

TEST(RoundtripSimplify, ReachesTheTargetAndStaysClose) {
    const Mesh m = test::torus(64, 32);  // 4096 faces
    const Simplified s = simplify(m, {.target_faces = 500}).value();
    EXPECT_LE(s.mesh.face_count(), 500u);
    EXPECT_GE(s.mesh.face_count(), 450u);
    EXPECT_EQ(s.refused_faces, 0u);
    EXPECT_EQ(test::euler_characteristic(s.mesh), 0);
    const QualityReport q = compare(m, s.mesh).value();
    EXPECT_LT(q.rel(q.hausdorff), 0.02);
    EXPECT_LT(q.rel(q.rms), 0.003);
}

TEST(RoundtripSimplify, WeldsSplitVerticesAndDropsUnreferencedOnes) {
    Mesh m = test::icosphere(2);
    // Unweld: every face gets its own three vertices, plus one stray vertex.
    Mesh soup;
    for (const std::uint32_t i : m.indices) {
        soup.indices.push_back(static_cast<std::uint32_t>(soup.positions.size()));
        soup.positions.push_back(m.positions[i]);
    }
    soup.positions.push_back({5, 5, 5});
    const Simplified s = simplify(soup, {.target_faces = 100}).value();
    EXPECT_EQ(s.welded_vertices, soup.indices.size() - m.vertex_count());
    EXPECT_LE(s.mesh.face_count(), 100u);
    EXPECT_EQ(test::count_boundary_edges(s.mesh), 0u);
    EXPECT_LT(bounds(s.mesh.positions).max.x, 1.01f);
}

TEST(Roundtrip, RunsEndToEndOnASmallGeneratedMesh) {
    const test::TempDir dir;
    const auto in = dir.path / "bumpy.off";
    ASSERT_TRUE(write_scene(Scene::from_mesh(test::bumpy_sphere(4, 2)), in).has_value());
    const std::string cmd =
        std::string(MESHPOST_CLI) + " roundtrip " + test::quote(in) +
        " --ratio 10 --qp 12 --thresholds 0.75,0.85 --levels 2 --samples 20000 --sweep" +
        " --json " + test::quote(dir.path / "t.json") + " --markdown " +
        test::quote(dir.path / "t.md") + " --plot " + test::quote(dir.path / "t.svg") +
        " --images " + test::quote(dir.path / "img");
    const auto r = test::run(cmd);
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("| Uniform MBS | 2 |"), std::string::npos) << r.out;

    const json j = json::parse(test::read_bytes(dir.path / "t.json"));
    const auto& rows = j["rows"];
    // Original, Simplified, Draco, then per level: uniform, adaptive with and without tension.
    ASSERT_EQ(rows.size(), 3u + 2 * 3);
    EXPECT_EQ(rows[0]["faces"], 5120);
    const std::size_t simplified = rows[1]["faces"];
    EXPECT_LE(simplified, 512u);
    EXPECT_EQ(rows[2]["faces"], simplified);
    EXPECT_EQ(rows[3]["step"], "Uniform MBS");
    EXPECT_EQ(rows[3]["faces"], 4 * simplified);
    EXPECT_EQ(rows[6]["faces"], 16 * simplified);
    for (std::size_t i = 1; i < rows.size(); ++i) {
        EXPECT_GT(rows[i]["hausdorff_rel"].get<double>(), 0) << i;
        EXPECT_LT(rows[i]["hausdorff_rel"].get<double>(), 0.1) << i;
    }
    for (const std::size_t i : {4u, 5u, 7u, 8u}) {
        EXPECT_EQ(rows[i]["step"], "Adaptive");
        EXPECT_LE(rows[i]["faces"].get<std::size_t>(),
                  rows[i - 1 - (i == 5 || i == 8)]["faces"].get<std::size_t>());
    }
    EXPECT_EQ(j["sweep"].size(), 2u + 9u);
    const auto md = test::read_bytes(dir.path / "t.md");
    EXPECT_NE(std::string(md.begin(), md.end()).find("| Adaptive | 2 | 0.75,0.85 | on |"),
              std::string::npos);
    const auto svg = test::read_bytes(dir.path / "t.svg");
    EXPECT_NE(std::string(svg.begin(), svg.end()).find("<polyline"), std::string::npos);
    EXPECT_TRUE(std::filesystem::exists(dir.path / "img" / "bumpy-roundtrip.png"));
}

TEST(CompareCli, JsonAgreesWithTheLibrary) {
    const test::TempDir dir;
    const Mesh a = test::icosphere(3);
    Mesh b = a;
    for (auto& p : b.positions) p = {p.x * 1.02f, p.y * 1.02f, p.z * 1.02f};
    ASSERT_TRUE(write_scene(Scene::from_mesh(a), dir.path / "a.off").has_value());
    ASSERT_TRUE(write_scene(Scene::from_mesh(b), dir.path / "b.ply").has_value());
    const auto r =
        test::run(std::string(MESHPOST_CLI) + " compare " + test::quote(dir.path / "a.off") + " " +
                  test::quote(dir.path / "b.ply") + " --json --samples 30000");
    ASSERT_EQ(r.status, 0);
    const json j = json::parse(r.out);
    const QualityReport q = compare(a, b, {.samples = 30000}).value();
    EXPECT_NEAR(j["hausdorff"].get<double>(), q.hausdorff, 1e-6);
    EXPECT_NEAR(j["a_to_b"]["rms"].get<double>(), q.a_to_b.rms, 1e-6);
    EXPECT_NEAR(j["hausdorff"].get<double>(), 0.02, 2e-4);
    EXPECT_EQ(j["a"]["faces"], a.face_count());

    const auto text =
        test::run(std::string(MESHPOST_CLI) + " compare " + test::quote(dir.path / "a.off") + " " +
                  test::quote(dir.path / "b.ply") + " --samples 30000");
    EXPECT_EQ(text.status, 0);
    EXPECT_NE(text.out.find("Hausdorff distance"), std::string::npos);
}

TEST(CompareCli, MissingFileIsAnInputError) {
    const auto r = test::run(std::string(MESHPOST_CLI) +
                             " compare /nonexistent/a.off /nonexistent/b.off 2>&1");
    EXPECT_EQ(WEXITSTATUS(r.status), 1);
    EXPECT_NE(r.out.find("/nonexistent/a.off"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace meshpost
