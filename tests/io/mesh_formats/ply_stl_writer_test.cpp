// SPDX-License-Identifier: Apache-2.0
// The streaming PLY and STL writers against the old path they replace
// (mesh_to_draco + Draco's PlyEncoder / StlEncoder): the same bytes on every
// fixture and shared model we read, as read and after a refinement, on meshes
// whose normals are not per vertex and with unreferenced vertices, in memory and
// streamed into a file.
#include <draco/core/encoder_buffer.h>
#include <draco/io/ply_encoder.h>
#include <draco/io/stl_encoder.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/scene_graph.h"
#include "corpus.h"
#include "io/draco/draco_convert.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

// The old write_simple_mesh PLY/STL path, kept here as the oracle. Empty when it
// refused the mesh.
std::vector<std::uint8_t> through_draco(const Scene& scene, Format format) {
    Diagnostics diags;
    auto flat = detail::flatten_scene(scene, format == Format::Ply ? "PLY" : "STL", "out", diags);
    if (!flat) return {};
    Mesh trimmed = *flat;
    std::erase_if(trimmed.attributes, [&](const AttributeChannel& ch) {
        return format != Format::Ply || !(ch.kind == AttributeKind::Normal && ch.components == 3);
    });
    auto dm = detail::mesh_to_draco(trimmed);
    if (!dm) return {};
    draco::EncoderBuffer out;
    if (format == Format::Ply) {
        draco::PlyEncoder enc;
        if (!enc.EncodeToBuffer(**dm, &out)) return {};
    } else {
        draco::StlEncoder enc;
        if (!enc.EncodeToBuffer(**dm, &out).ok()) return {};
    }
    return std::vector<std::uint8_t>(out.data(), out.data() + out.size());
}

void expect_same(const Scene& scene, Format format, const std::string& what,
                 std::size_t& compared) {
    expect_oracle_bytes(through_draco(scene, format), scene, format, what, compared);
}

TEST(PlyStlWriter, SameBytesAsDracosEncodersOnEveryFixtureAndModel) {
    std::size_t compared = 0;
    for (const fs::path& in : writer_corpus()) {
        auto decoded = read_scene(in);
        if (!decoded) continue;  // inputs we reject on purpose
        expect_same(decoded->scene, Format::Ply, in.string() + " -> ply", compared);
        expect_same(decoded->scene, Format::Stl, in.string() + " -> stl", compared);
    }
    EXPECT_GT(compared, 80u);
}

TEST(PlyStlWriter, SameBytesAsDracosEncodersAfterRefinement) {
    std::size_t compared = 0;
    for_each_refined(
        [&](const Scene& scene, const std::string& what) {
            expect_same(scene, Format::Ply, what + " -> ply", compared);
            expect_same(scene, Format::Stl, what + " -> stl", compared);
        },
        {kModels / "libigl-tutorial-data" / "bunny.off"});
    EXPECT_GE(compared, 4u);
}

TEST(PlyStlWriter, SameBytesWithSplitNormalsUnreferencedAndDegenerateFaces) {
    // Per-corner and per-face normals make Draco split vertices into points; an
    // unreferenced vertex gets a point of its own; a zero-area face keeps its
    // unnormalised zero normal in STL; two normal channels split points by both.
    Mesh base;
    base.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {5, 5, 5}, {2, 0, 0}};
    base.indices = {0, 1, 2, 1, 3, 2, 0, 1, 5, 1, 1, 3};
    std::size_t compared = 0;
    for (const Binding binding : {Binding::PerVertex, Binding::PerFace, Binding::PerCorner}) {
        Mesh m = base;
        AttributeChannel n;
        n.kind = AttributeKind::Normal;
        n.name = "normal";
        n.components = 3;
        n.binding = binding;
        n.values = {0, 0, 1, 0, 0, -1, 0.6f, 0.8f, 0, 1, 0, 0, 0, 1, 0, 0.5f, 0.5f, 0.7f};
        if (binding == Binding::PerFace) n.indices = {0, 1, 1, 2};
        if (binding == Binding::PerCorner) n.indices = {0, 1, 2, 3, 1, 2, 0, 0, 5, 4, 4, 3};
        m.attributes.push_back(n);
        expect_same(Scene::from_mesh(m, "one"), Format::Ply, "ply one normal", compared);
        expect_same(Scene::from_mesh(m, "one"), Format::Stl, "stl one normal", compared);
        AttributeChannel second = n;
        second.name = "normal2";
        second.binding = Binding::PerCorner;
        second.indices = {5, 5, 5, 0, 1, 2, 3, 3, 3, 0, 1, 2};
        m.attributes.push_back(second);
        expect_same(Scene::from_mesh(m, "two"), Format::Ply, "ply two normals", compared);
    }
    const Mesh empty;
    expect_same(Scene::from_mesh(empty, "empty"), Format::Ply, "ply empty", compared);
    expect_same(Scene::from_mesh(empty, "empty"), Format::Stl, "stl empty", compared);
    EXPECT_GE(compared, 9u);
}

TEST(PlyStlWriter, StreamedFileEqualsTheInMemoryBytes) {
    const fs::path knot = fs::path(MESHPOST_FIXTURES_DIR) / "examples" / "knot.obj";
    auto decoded = read_scene(knot);
    ASSERT_TRUE(decoded);
    for (const Format format : {Format::Ply, Format::Stl}) {
        WriteOptions wo;
        wo.format = format;
        Diagnostics diags;
        auto memory = encode_scene(decoded->scene, wo, diags);
        ASSERT_TRUE(memory);
        const TempDir d;
        const fs::path file = d.path / (format == Format::Ply ? "out.ply" : "out.stl");
        ASSERT_TRUE(write_scene(decoded->scene, file, wo));
        std::ifstream in(file, std::ios::binary);
        const std::vector<std::uint8_t> streamed((std::istreambuf_iterator<char>(in)),
                                                 std::istreambuf_iterator<char>());
        EXPECT_EQ(streamed, *memory);
    }
}

}  // namespace
}  // namespace meshpost::test
