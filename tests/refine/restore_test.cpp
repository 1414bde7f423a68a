// SPDX-License-Identifier: Apache-2.0
// restore() (issue 24): vertices never leave their quantization cells (checked in
// the integer grid), a quantized sphere comes back closer to the true sphere, and a
// mesh without quantization information is left alone. The Draco reader's grid is
// checked against a plain Draco decode.
#include "meshpost/restore.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "helpers.h"
#include "io/draco/draco_convert.h"
#include "io_helpers.h"
#include "meshpost/io.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

// Our fixtures, encoded by Draco at `bits` and read back (quantized, with the grid).
Mesh draco_round_trip(const Mesh& mesh, int bits) {
    WriteOptions wo;
    wo.format = Format::Drc;
    wo.draco_position_bits = bits;
    auto back = encode_and_read(Scene::from_mesh(mesh, "m"), wo, "m.drc");
    EXPECT_TRUE(back) << back.error().to_string();
    if (!back) return {};
    return back->scene.shapes.at(0).mesh;
}

// Every coordinate of `after` re-quantizes to the same integer as `before`'s.
void expect_inside_cells(const Mesh& before, const Mesh& after) {
    const Quantization& q = before.quantization;
    ASSERT_TRUE(q.has_grid);
    ASSERT_EQ(before.positions.size(), after.positions.size());
    std::size_t outside = 0;
    for (std::size_t v = 0; v < before.positions.size(); ++v) {
        const float* a = &before.positions[v].x;
        const float* b = &after.positions[v].x;
        for (int k = 0; k < 3; ++k)
            outside += quantized_coordinate(q, k, a[k]) != quantized_coordinate(q, k, b[k]);
    }
    EXPECT_EQ(outside, 0u);
}

std::vector<fs::path> quantized_inputs() {
    std::vector<fs::path> out;
    for (const char* dir : {"wrl", "x3d", "examples"})
        for (const auto& e : fs::directory_iterator(fs::path(MESHPOST_FIXTURES_DIR) / dir))
            out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

struct SphereError {
    double rms_radius = 0;   // RMS of | |x| - 1 | over vertices
    double mean_normal = 0;  // mean angle (radians) of vertex normals to the true normal
};

SphereError sphere_error(const Mesh& m) {
    SphereError e;
    const std::vector<Vec3f> n = vertex_normals(m);
    for (std::size_t v = 0; v < m.positions.size(); ++v) {
        const Vec3f& p = m.positions[v];
        const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
        e.rms_radius += (r - 1) * (r - 1);
        const double c = (p.x * n[v].x + p.y * n[v].y + p.z * n[v].z) / r;
        e.mean_normal += std::acos(std::clamp(c, -1.0, 1.0));
    }
    e.rms_radius = std::sqrt(e.rms_radius / double(m.positions.size()));
    e.mean_normal /= double(m.positions.size());
    return e;
}

}  // namespace

TEST(Restore, KeepsEveryVertexInItsCellOnEveryFixture) {
    std::size_t checked = 0, moved = 0;
    for (const fs::path& p : quantized_inputs()) {
        auto r = read_scene(p);
        if (!r) continue;  // fixtures for other tests may be refused on purpose
        for (const Shape& s : r->scene.shapes) {
            if (s.mode != PrimitiveMode::Triangles || s.mesh.face_count() == 0) continue;
            for (const int bits : {4, 6, 8, 11}) {
                SCOPED_TRACE(p.string() + " shape " + s.name + " qp " + std::to_string(bits));
                const Mesh decoded = draco_round_trip(s.mesh, bits);
                ASSERT_TRUE(decoded.quantization.has_grid);
                EXPECT_EQ(decoded.quantization.bits, bits);
                const Restored out = restore(decoded);
                EXPECT_TRUE(out.stats.applied);
                EXPECT_LE(out.stats.max_move, 0.5);
                expect_inside_cells(decoded, out.mesh);
                ++checked;
                moved += out.stats.moved;
            }
        }
    }
    EXPECT_GT(checked, 20u);
    EXPECT_GT(moved, 0u);
}

TEST(Restore, KeepsEveryVertexInItsCellOnTheSharedDracoFiles) {
    std::size_t checked = 0;
    for (const char* dir : {"draco-testdata", "draco-encoded"}) {
        const fs::path d = kModels / dir;
        if (!fs::exists(d)) continue;
        for (const auto& e : fs::directory_iterator(d)) {
            if (e.path().extension() != ".drc") continue;
            SCOPED_TRACE(e.path().string());
            auto r = read_scene(e.path());
            if (!r) continue;  // point clouds
            const Mesh& m = r->scene.shapes.at(0).mesh;
            if (!m.quantization.is_set()) continue;
            expect_inside_cells(m, restore(m).mesh);
            ++checked;
        }
    }
    if (checked == 0) GTEST_SKIP() << "no quantized .drc under " << kModels;
}

TEST(Restore, DracoGridPositionsAreThoseOfAPlainDecode) {
    const fs::path p = kModels / "draco-encoded" / "fandisk_qp8.drc";
    MESHPOST_SKIP_WITHOUT(p);
    std::ifstream in(p, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    draco::DecoderBuffer buffer;
    buffer.Init(bytes.data(), bytes.size());
    draco::Decoder decoder;
    auto plain = decoder.DecodeMeshFromBuffer(&buffer);
    ASSERT_TRUE(plain.ok());
    detail::FromDracoOptions opt;
    opt.weld_duplicate_positions = true;
    auto expected = detail::mesh_from_draco(*plain.value(), detail::ReadContext{}, opt);
    ASSERT_TRUE(expected);
    auto ours = read_scene(p);
    ASSERT_TRUE(ours);
    const Mesh& m = ours->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.positions, expected->positions);
    EXPECT_EQ(m.indices, expected->indices);
    ASSERT_TRUE(m.quantization.has_grid);
    EXPECT_EQ(m.quantization.bits, 8);
    for (const Vec3f& v : m.positions) {
        const float* c = &v.x;
        for (int k = 0; k < 3; ++k) {
            const double t = (c[k] - m.quantization.origin[k]) / m.quantization.step;
            EXPECT_NEAR(t, std::round(t), 1e-3);  // decoded positions are grid points
        }
    }
}

TEST(Restore, SphereQuantizedToSixBitsComesBackCloserToTheSphere) {
    const Mesh sphere = icosphere(4);
    Mesh decoded = sphere;
    decoded.quantization = grid_from_bounds(sphere, 6);
    const Quantization& q = decoded.quantization;
    ASSERT_TRUE(q.is_set());
    for (Vec3f& v : decoded.positions) {
        float* c = &v.x;
        for (int k = 0; k < 3; ++k)
            c[k] =
                static_cast<float>(q.origin[k] + double(quantized_coordinate(q, k, c[k])) * q.step);
    }
    const Restored out = restore(decoded);
    expect_inside_cells(decoded, out.mesh);
    const SphereError before = sphere_error(decoded), after = sphere_error(out.mesh);
    std::printf(
        "6-bit sphere: RMS radius error %.5f -> %.5f, mean normal deviation %.3f -> %.3f deg\n",
        before.rms_radius, after.rms_radius, before.mean_normal * 180 / M_PI,
        after.mean_normal * 180 / M_PI);
    EXPECT_LE(after.rms_radius, 0.7 * before.rms_radius);
    EXPECT_LE(after.mean_normal, 0.7 * before.mean_normal);
}

TEST(Restore, LeavesAMeshWithoutQuantizationUnchanged) {
    const Mesh sphere = icosphere(3);
    const Restored out = restore(sphere);
    EXPECT_FALSE(out.stats.applied);
    EXPECT_EQ(out.stats.moved, 0u);
    EXPECT_EQ(out.mesh.positions, sphere.positions);
    EXPECT_EQ(out.mesh.indices, sphere.indices);
}

TEST(Restore, QuantizationTravelsThroughTheDecoderSandbox) {
    // read_scene decodes Draco in a child process by default; its grid must arrive.
    const Mesh decoded = draco_round_trip(icosphere(2), 7);
    ASSERT_TRUE(decoded.quantization.has_grid);
    EXPECT_EQ(decoded.quantization.bits, 7);
    EXPECT_GT(decoded.quantization.step, 0);
    EXPECT_NEAR(decoded.quantization.step * 127, decoded.quantization.range, 1e-6);
}

namespace {

int run_cli(const std::string& args) {
    const std::string cmd = std::string(MESHPOST_CLI) + " " + args + " 2>/dev/null";
    return std::system(cmd.c_str());
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace

TEST(RestoreCli, NoRestoreGivesTheOutputOfRefiningTheDecodedMesh) {
    const TempDir dir;
    const fs::path drc = dir.path / "knot.drc", ply = dir.path / "knot.ply";
    const std::string knot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";
    ASSERT_EQ(run_cli("convert " + knot + " -o " + drc.string() + " --qp 6 -q"), 0);
    ASSERT_EQ(run_cli("convert " + drc.string() + " -o " + ply.string() + " -q"), 0);
    const fs::path a = dir.path / "a.ply", b = dir.path / "b.ply", c = dir.path / "c.ply";
    // The decoded mesh through a lossless PLY carries no quantization, the .drc does
    // (the offset bound reads its step): --error-slack -1 makes them refine alike.
    ASSERT_EQ(run_cli("refine " + ply.string() + " -o " + a.string() + " -q"), 0);
    ASSERT_EQ(run_cli("refine " + drc.string() + " -o " + b.string() +
                      " --no-restore --error-slack -1 -q"),
              0);
    EXPECT_TRUE(slurp(a) == slurp(b));
    // Off by default (docs/restore.md): the default is --no-restore; --restore is not.
    ASSERT_EQ(run_cli("refine " + drc.string() + " -o " + b.string() + " --no-restore -q"), 0);
    ASSERT_EQ(run_cli("refine " + drc.string() + " -o " + c.string() + " -q"), 0);
    EXPECT_TRUE(slurp(b) == slurp(c));
    ASSERT_EQ(run_cli("refine " + drc.string() + " -o " + c.string() + " --restore -q"), 0);
    EXPECT_TRUE(slurp(b) != slurp(c));
}

// An option that does nothing is a warning (it was a note, seen only with -v).
TEST(RestoreCli, RestoreWithoutQuantizationIsANoOpWithAWarning) {
    const TempDir dir;
    const std::string knot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";
    const fs::path a = dir.path / "a.ply", b = dir.path / "b.ply", report = dir.path / "r.json";
    ASSERT_EQ(run_cli("refine " + knot + " -o " + a.string() + " --restore -q --report " +
                      report.string()),
              0);
    ASSERT_EQ(run_cli("refine " + knot + " -o " + b.string() + " --no-restore -q"), 0);
    EXPECT_TRUE(slurp(a) == slurp(b));
    const auto j = nlohmann::json::parse(slurp(report));
    EXPECT_FALSE(j["files"][0]["restore"]["applied"].get<bool>());
    bool noted = false;
    for (const auto& d : j["files"][0]["diagnostics"])
        noted = noted || (d["kind"] == "warning" &&
                          d["message"].get<std::string>().find("--restore") != std::string::npos);
    EXPECT_TRUE(noted);
}

TEST(RestoreCli, QuantizationAndCellFlagsRestoreAndReport) {
    const TempDir dir;
    const fs::path drc = dir.path / "knot.drc", ply = dir.path / "knot.ply";
    const std::string knot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";
    ASSERT_EQ(run_cli("convert " + knot + " -o " + drc.string() + " --qp 6 -q"), 0);
    ASSERT_EQ(run_cli("convert " + drc.string() + " -o " + ply.string() + " -q"), 0);
    const fs::path a = dir.path / "a.ply", b = dir.path / "b.ply", ra = dir.path / "ra.json";
    // --quantization 6 rebuilds Draco's grid from the bounding box: same restoration.
    ASSERT_EQ(run_cli("refine " + ply.string() + " -o " + a.string() +
                      " -l 0 --quantization 6 -q --report " + ra.string()),
              0);
    ASSERT_EQ(run_cli("refine " + drc.string() + " -o " + b.string() + " -l 0 --restore -q"), 0);
    {
        // The same cells up to the float rounding of Draco's step.
        auto ma = read_scene(a), mb = read_scene(b);
        ASSERT_TRUE(ma && mb);
        const Mesh& x = ma->scene.shapes.at(0).mesh;
        const Mesh& y = mb->scene.shapes.at(0).mesh;
        ASSERT_EQ(x.positions.size(), y.positions.size());
        const double tol = 1e-5 * bounds(x.positions).diagonal();
        for (std::size_t v = 0; v < x.positions.size(); ++v) {
            EXPECT_NEAR(x.positions[v].x, y.positions[v].x, tol);
            EXPECT_NEAR(x.positions[v].y, y.positions[v].y, tol);
            EXPECT_NEAR(x.positions[v].z, y.positions[v].z, tol);
        }
    }
    const auto j = nlohmann::json::parse(slurp(ra));
    const auto& r = j["files"][0]["restore"];
    EXPECT_TRUE(r["applied"].get<bool>());
    EXPECT_GT(r["vertices_moved"].get<int>(), 0);
    EXPECT_LE(r["max_move"].get<double>(), 0.5);
    EXPECT_GT(r["mean_move"].get<double>(), 0);
    const fs::path c = dir.path / "c.ply";
    EXPECT_EQ(run_cli("refine " + ply.string() + " -o " + c.string() + " --cell 0.01 -q"), 0);
    EXPECT_NE(run_cli("refine " + ply.string() + " -o " + c.string() + " --cell -1 -q"), 0);
    EXPECT_NE(run_cli("refine " + ply.string() + " -o " + c.string() +
                      " --cell 0.01 --quantization 6 -q"),
              0);
}
