// SPDX-License-Identifier: Apache-2.0
// External check: compare() agrees with MeshLab's "Hausdorff Distance" filter
// (meshlabserver 2020.09 under xvfb-run, through tools/checks/meshlab/meshlab-hausdorff.sh) to
// within 1 % on the same pairs. Skipped, with the install command, when
// meshlabserver or xvfb-run is missing.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/experiment/simplify.h"
#include "meshpost/io.h"
#include "meshpost/quality.h"

namespace meshpost {
namespace {

/// ASCII PLY with every float printed round-trip exactly; the test's own writer
/// so that the check does not depend on the library's writers.
void write_ascii_ply(const Mesh& m, const std::filesystem::path& file) {
    FILE* f = std::fopen(file.string().c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fprintf(
        f,
        "ply\nformat ascii 1.0\ncomment meshpost test\nelement vertex %zu\nproperty float x\n"
        "property float y\nproperty float z\nelement face %zu\nproperty list uchar int "
        "vertex_indices\n"
        "end_header\n",
        m.vertex_count(), m.face_count());
    for (const Vec3f& p : m.positions) std::fprintf(f, "%.9g %.9g %.9g\n", p.x, p.y, p.z);
    for (std::size_t i = 0; i < m.face_count(); ++i) {
        const auto [a, b, c] = m.face(i);
        std::fprintf(f, "3 %u %u %u\n", a, b, c);
    }
    std::fclose(f);
}

bool have_meshlab() {
    return test::run(
               "command -v meshlabserver >/dev/null 2>&1 && command -v xvfb-run >/dev/null 2>&1")
               .status == 0;
}

void expect_within(const char* what, double ours, double meshlab, double tolerance) {
    EXPECT_NEAR(ours, meshlab, tolerance * std::abs(meshlab))
        << what << ": meshpost " << ours << ", MeshLab " << meshlab;
    std::printf("  %-16s meshpost %.6g  MeshLab %.6g  diff %+.3f %%\n", what, ours, meshlab,
                meshlab != 0 ? 100 * (ours - meshlab) / meshlab : 0.0);
}

nlohmann::json meshlab(const test::TempDir& dir, const char* mode, int samples) {
    const auto r =
        test::run(test::quote(test::kToolsDir / "checks/meshlab/meshlab-hausdorff.sh") + " " +
                  test::quote(dir.path / "a.ply") + " " + test::quote(dir.path / "b.ply") + " " +
                  std::to_string(samples) + " " + mode);
    EXPECT_EQ(r.status, 0) << "meshlab-hausdorff.sh failed: " << r.out;
    return r.status == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
}

// Maxima against MeshLab's default sampling (vertices + edges + faces), means and
// RMS against its face-only (area-uniform) sampling, which is what meshpost's
// mean and RMS are; MeshLab's vertex and edge samples bias its mean (by 2-13 % on
// these pairs: the vertices of a simplified mesh lie on the original).
void check_pair(const std::string& name, const Mesh& a, const Mesh& b) {
    const test::TempDir dir;
    write_ascii_ply(a, dir.path / "a.ply");
    write_ascii_ply(b, dir.path / "b.ply");
    const auto all = meshlab(dir, "all", 1'000'000);
    const auto faces = meshlab(dir, "faces", 200'000);
    if (all.is_null() || faces.is_null()) return;
    const QualityReport q = compare(a, b, {.samples = 200'000}).value();
    std::printf("%s (A %zu faces, B %zu faces):\n", name.c_str(), a.face_count(), b.face_count());
    // MeshLab prints 6 decimals; the pairs have distances of 1e-2 or more, so that
    // is well inside 1 %.
    expect_within("hausdorff", q.hausdorff, all["hausdorff"], 0.01);
    expect_within("A->B max", q.a_to_b.max, all["a_to_b"]["max"], 0.01);
    expect_within("B->A max", q.b_to_a.max, all["b_to_a"]["max"], 0.01);
    expect_within("A->B mean", q.a_to_b.mean, faces["a_to_b"]["mean"], 0.01);
    expect_within("B->A mean", q.b_to_a.mean, faces["b_to_a"]["mean"], 0.01);
    expect_within("A->B rms", q.a_to_b.rms, faces["a_to_b"]["rms"], 0.01);
    expect_within("B->A rms", q.b_to_a.rms, faces["b_to_a"]["rms"], 0.01);
    expect_within("bbox diagonal", q.diagonal, all["bbox_diag"], 1e-4);
}

Mesh scaled(Mesh m, float s) {
    for (auto& p : m.positions) p = {p.x * s, p.y * s, p.z * s};
    return m;
}

TEST(CompareMeshlab, AgreesWithinOnePercentOnGeneratedPairs) {
    if (!have_meshlab())
        GTEST_SKIP() << "meshlabserver/xvfb-run not installed: apt-get install -y "
                        "--no-install-recommends meshlab "
                        "xvfb xauth";
    check_pair("bumpy sphere vs icosphere", test::bumpy_sphere(4, 3), test::icosphere(4));
    const Mesh torus = test::torus(96, 48);
    check_pair("torus vs its 600-face simplification", torus,
               simplify(torus, {.target_faces = 600}).value().mesh);
}

TEST(CompareMeshlab, AgreesWithinOnePercentOnTheBunny) {
    if (!have_meshlab())
        GTEST_SKIP() << "meshlabserver/xvfb-run not installed: apt-get install -y "
                        "--no-install-recommends meshlab "
                        "xvfb xauth";
    const auto file = test::shared_model("common-3d-test-models/stanford-bunny.obj");
    if (file.empty()) GTEST_SKIP() << "../shared/models is absent";
    // MeshLab samples unreferenced vertices too (the bunny has 1113); meshpost
    // does not, so compare on the faces' own vertices. x100 so MeshLab's 6
    // printed decimals resolve the distances.
    const Mesh bunny =
        scaled(simplify(flatten(read_scene(file).value().scene, {.keep_attributes = false}).value(),
                        {.target_faces = 70000})
                   .value()
                   .mesh,
               100);
    check_pair("bunny vs 1000-face simplification", bunny,
               simplify(bunny, {.target_faces = 1000}).value().mesh);
}

}  // namespace
}  // namespace meshpost
