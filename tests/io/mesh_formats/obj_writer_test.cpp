// SPDX-License-Identifier: Apache-2.0
// The streaming OBJ writer against the old path it replaces (mesh_to_draco +
// Draco's ObjEncoder): the same bytes on every fixture and shared model we read,
// as read and after a refinement (per-corner normals, seams), in memory and
// streamed into a file.
#include <draco/core/encoder_buffer.h>
#include <draco/io/obj_encoder.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/scene_graph.h"
#include "corpus.h"
#include "io/draco/draco_convert.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

// The old write_simple_mesh OBJ path, kept here as the oracle.
std::vector<std::uint8_t> obj_through_draco(const Scene& scene) {
    Diagnostics diags;
    auto flat = detail::flatten_scene(scene, "OBJ", "out.obj", diags);
    if (!flat) return {};
    Mesh trimmed = *flat;
    std::erase_if(trimmed.attributes, [](const AttributeChannel& ch) {
        return !((ch.kind == AttributeKind::Normal && ch.components == 3) ||
                 (ch.kind == AttributeKind::TexCoord && ch.components == 2));
    });
    auto dm = detail::mesh_to_draco(trimmed);
    if (!dm) return {};
    draco::EncoderBuffer out;
    draco::ObjEncoder enc;
    if (!enc.EncodeToBuffer(**dm, &out)) return {};
    return std::vector<std::uint8_t>(out.data(), out.data() + out.size());
}

void expect_same_obj(const Scene& scene, const std::string& what, std::size_t& compared) {
    expect_oracle_bytes(obj_through_draco(scene), scene, Format::Obj, what, compared);
}

TEST(ObjWriter, SameBytesAsDracosObjEncoderOnEveryFixtureAndModel) {
    std::size_t compared = 0;
    for (const fs::path& in : writer_corpus()) {
        auto decoded = read_scene(in);
        if (!decoded) continue;  // inputs we reject on purpose
        expect_same_obj(decoded->scene, in.string(), compared);
    }
    EXPECT_GT(compared, 40u);
}

TEST(ObjWriter, SameBytesAsDracosObjEncoderAfterRefinement) {
    std::size_t compared = 0;
    for_each_refined([&](const Scene& scene, const std::string& what) {
        expect_same_obj(scene, what, compared);
    });
    EXPECT_GE(compared, 2u);
}

TEST(ObjWriter, SameDigitsAsPrintfOnTiesSignsAndExtremes) {
    // x * 10^6 exactly halfway (1/128 -> 7812.5: printf rounds to even), negative
    // values that print as -0.000000, denormals, large values, random floats. Only
    // values whose "%f" fits 19 characters: Draco's encoder cut longer ones off
    // (next test).
    std::vector<float> values = {1.0f / 128, 3.0f / 128,  -1.0f / 128, 5.0f / 128, -0.0f,
                                 0.0f,       -1e-9f,      1e-45f,      -1e-38f,    123456.5f,
                                 9.9e10f,    -9.9e10f,    16777217.0f, 0.0000005f, -0.0000015f,
                                 2.0000005f, 4294967296.f};
    std::mt19937 rng(5);
    for (int i = 0; i < 30000; ++i) {
        std::uint32_t bits = rng();
        float v = 0;
        std::memcpy(&v, &bits, sizeof v);
        if (std::isfinite(v) && std::fabs(v) < 1e11f) values.push_back(v);
        values.push_back(std::uniform_real_distribution<float>(-10, 10)(rng));
    }
    while (values.size() % 9 != 0) values.push_back(0.25f);
    Mesh m;
    for (std::size_t i = 0; i < values.size(); i += 3)
        m.positions.push_back(Vec3f{values[i], values[i + 1], values[i + 2]});
    for (std::uint32_t v = 0; v + 2 < m.positions.size(); v += 3)
        m.indices.insert(m.indices.end(), {v, v + 1, v + 2});
    std::size_t compared = 0;
    expect_same_obj(Scene::from_mesh(m, "values"), "printf values", compared);
    EXPECT_EQ(compared, 1u);
}

TEST(ObjWriter, WritesLargeCoordinatesInFullWhereDracoCutThemOff) {
    // Draco's ObjEncoder printed into a 20-byte buffer: 1e20 became
    // "1000000000000000000" (1e18). We write printf's whole "%f".
    Mesh m;
    m.positions = {{1e20f, -3.4e38f, 0}, {1, 0, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2};
    WriteOptions wo;
    wo.format = Format::Obj;
    Diagnostics diags;
    auto ours = encode_scene(Scene::from_mesh(m, "big"), wo, diags);
    ASSERT_TRUE(ours);
    const std::string text(ours->begin(), ours->end());
    char expected[128];
    std::snprintf(expected, sizeof expected, "v %f %f %f\n", double(1e20f), double(-3.4e38f), 0.0);
    EXPECT_EQ(text.rfind(expected, 0), 0u) << text.substr(0, 120);
    auto back = read_scene(*ours, "big.obj");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->scene.shapes.at(0).mesh.positions.at(0).x, 1e20f);
}

TEST(ObjWriter, RoundedCoordinatesAreReportedAndCounted) {
    // 0.25 and 1 have 6 exact decimals; 0.1234567 and 1e-7 do not.
    Mesh m;
    m.positions = {{0.25f, 0, 0}, {1, 0.1234567f, 0}, {0, 1, 1e-7f}};
    m.indices = {0, 1, 2};
    WriteOptions wo;
    wo.format = Format::Obj;
    Diagnostics diags;
    ASSERT_TRUE(encode_scene(Scene::from_mesh(m, "tri"), wo, diags));
    std::string loss;
    for (const Diagnostic& d : diags)
        if (d.kind == Diagnostic::Kind::Loss) loss += d.message;
    EXPECT_NE(loss.find("6 decimal places; 2 position coordinates are rounded"), std::string::npos)
        << loss;
    // The warning is about our output, whatever the input was: no word of Draco.
    EXPECT_EQ(loss.find("Draco"), std::string::npos) << loss;

    m.positions[1].y = 0.5f;
    diags.clear();
    ASSERT_TRUE(encode_scene(Scene::from_mesh(m, "tri"), wo, diags));
    loss.clear();
    for (const Diagnostic& d : diags)
        if (d.kind == Diagnostic::Kind::Loss) loss += d.message;
    EXPECT_NE(loss.find("1 position coordinate is rounded"), std::string::npos) << loss;
}

TEST(ObjWriter, StreamedFileEqualsTheInMemoryBytes) {
    const fs::path knot = fs::path(MESHPOST_FIXTURES_DIR) / "examples" / "knot.obj";
    auto decoded = read_scene(knot);
    ASSERT_TRUE(decoded);
    WriteOptions wo;
    wo.format = Format::Obj;
    Diagnostics diags;
    auto memory = encode_scene(decoded->scene, wo, diags);
    ASSERT_TRUE(memory);
    const TempDir d;
    ASSERT_TRUE(write_scene(decoded->scene, d.path / "out.obj", wo));
    std::ifstream file(d.path / "out.obj", std::ios::binary);
    const std::vector<std::uint8_t> streamed((std::istreambuf_iterator<char>(file)),
                                             std::istreambuf_iterator<char>());
    EXPECT_EQ(streamed, *memory);
}

}  // namespace
}  // namespace meshpost::test
