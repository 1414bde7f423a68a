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

#include <algorithm>
#include <string>
#include <vector>

#include "core/channel.h"
#include "core/scene_graph.h"
#include "corpus.h"
#include "io/draco/draco_convert.h"
#include "io_helpers.h"
#include "meshpost/refine.h"

namespace meshpost::test {
namespace {

// The first channel of a kind (and component count) that has values, or null.
const AttributeChannel* first_of(const Mesh& m, AttributeKind kind, int comps_min, int comps_max) {
    for (const AttributeChannel& ch : m.attributes)
        if (ch.kind == kind && ch.components >= comps_min && ch.components <= comps_max &&
            ch.value_count() > 0)
            return &ch;
    return nullptr;
}

// Draco's PLY/STL encoders on the channels our writer keeps (PLY: the first normal
// channel, points split by normal value, not value index), the oracle. Empty when Draco refused the
// mesh. Not for meshes with texture coordinates or colours (`skip`): Draco's encoder splits points
// at UV seams to write them per face, ours writes the per-corner list without splitting; it writes
// float colours, which its own decoder refuses, ours 8-bit ones. Those are checked by reading back
// (PlyStlWriter.UvsAndColoursReadBack; PlyReader's oracle reads our colours with Draco's decoder).
std::vector<std::uint8_t> through_draco(const Scene& scene, Format format, bool& skip) {
    Diagnostics diags;
    auto flat = detail::flatten_scene(scene, format == Format::Ply ? "PLY" : "STL", "out", diags);
    skip = false;
    if (!flat) return {};
    Mesh trimmed = *flat;
    const AttributeChannel* nrm = first_of(trimmed, AttributeKind::Normal, 3, 3);
    skip = format == Format::Ply && (first_of(trimmed, AttributeKind::TexCoord, 2, 2) ||
                                     first_of(trimmed, AttributeKind::Color, 3, 4));
    if (skip) return {};
    std::vector<AttributeChannel> kept;
    if (format == Format::Ply)
        for (const AttributeChannel& ch : trimmed.attributes)
            if (&ch == nrm) kept.push_back(ch);
    trimmed.attributes = std::move(kept);
    // PLY: a vertex's corners whose normals are bit-identical share one point (as in
    // glTF output): Draco's own encoder split them by value index into identical
    // points, which read back as a duplicate vertex (PlyStlWriter.OwnOutputReadsBackStrict).
    detail::ToDracoOptions options;
    options.weld_equal_values = format == Format::Ply;
    auto dm = detail::mesh_to_draco(trimmed, options);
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
    bool skip = false;
    const std::vector<std::uint8_t> oracle = through_draco(scene, format, skip);
    if (skip) return;  // PlyStlWriter.UvsAndColoursReadBack
    expect_oracle_bytes(oracle, scene, format, what, compared);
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

// Texture coordinates (per corner, with a seam) and colours (8-bit) written to PLY
// read back as they were: the UV of every corner exactly, no vertex split at the
// seam, the colours to the nearest 1/255 (and a warning when that rounds), and
// MeshLab-style headers. Before, PLY output dropped both ("is not written").
TEST(PlyStlWriter, UvsAndColoursReadBack) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2, 0, 2, 3};
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    uv.values = {0, 0, 0.25f, 0, 0.25f, 0.25f, 0.5f, 0.5f, 0.75f, 0.75f, 0.5f, 0.75f};
    uv.indices = {0, 1, 2, 3, 4, 5};  // the second triangle has its own chart: a seam
    AttributeChannel col{"COLOR_0", AttributeKind::Color, Binding::PerVertex, 4, {}, {}};
    col.values = {1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 0.5f, 0.2f, 0.2f, 0.2f, 1};
    m.attributes = {uv, col};
    for (const bool refine_first : {false, true}) {
        SCOPED_TRACE(refine_first ? "refined" : "as given");
        Mesh in = m;
        if (refine_first) {
            RefineOptions o;
            o.uniform = true;
            o.levels = 1;
            in = refine(m, o).value().mesh;
        }
        WriteOptions wo;
        wo.format = Format::Ply;
        Diagnostics d;
        const auto bytes = encode_scene(Scene::from_mesh(in, "quad"), wo, d);
        ASSERT_TRUE(bytes) << bytes.error().to_string();
        const std::string text(bytes->begin(), bytes->end());
        EXPECT_NE(text.find("property uchar red\nproperty uchar green\nproperty uchar blue\n"
                            "property uchar alpha\n"),
                  std::string::npos);
        EXPECT_NE(text.find("property list uchar float texcoord\n"), std::string::npos);
        bool rounded = false;
        for (const Diagnostic& x : d) {
            EXPECT_EQ(x.message.find("is not written"), std::string::npos) << x.message;
            rounded =
                rounded || x.message.find("colours are written with 8 bits") != std::string::npos;
        }
        EXPECT_TRUE(rounded);  // 0.2 and 0.5 are not whole 255ths
        const TempDir dir;
        const fs::path out = dir.path / "q.ply";
        write_bytes(out, *bytes);
        auto back = read_scene(out);
        ASSERT_TRUE(back) << back.error().to_string();
        const Mesh& b = back->scene.shapes.at(0).mesh;
        ASSERT_EQ(b.positions, in.positions);  // nothing split at the seam
        ASSERT_EQ(b.indices, in.indices);
        const AttributeChannel* buv = nullptr;
        const AttributeChannel* bcol = nullptr;
        for (const AttributeChannel& ch : b.attributes) {
            if (ch.kind == AttributeKind::TexCoord) buv = &ch;
            if (ch.kind == AttributeKind::Color) bcol = &ch;
        }
        ASSERT_TRUE(buv && bcol);
        const AttributeChannel& iuv = in.attributes[0];
        const AttributeChannel& icol = in.attributes[1];
        for (std::size_t c = 0; c < in.indices.size(); ++c)
            for (std::size_t k = 0; k < 2; ++k)
                EXPECT_EQ(buv->values[2 * detail::value_index(b, *buv, c) + k],
                          iuv.values[2 * detail::value_index(in, iuv, c) + k])
                    << "corner " << c;
        for (std::size_t c = 0; c < in.indices.size(); ++c)
            for (std::size_t k = 0; k < 4; ++k)
                EXPECT_NEAR(bcol->values[4 * detail::value_index(b, *bcol, c) + k],
                            icol.values[4 * detail::value_index(in, icol, c) + k],
                            0.5f / 255 + 1e-6f)
                    << "corner " << c;
    }
}

// A PLY that meshpost wrote without a loss reads back under --strict: split normals
// (the Box's cube corners), per-face colours and per-corner normals, refined meshes
// (whose new corners repeat values under new indices) and colours that round to the same
// 8 bits give seam points, never two identical points, and the reader takes seams as
// they are. Before, every such file read back with "merged N of M PLY vertices" as a
// repair, which --strict refused. The same corners come back, value for value.
TEST(PlyStlWriter, OwnOutputReadsBackStrict) {
    const fs::path fixtures = MESHPOST_FIXTURES_DIR;
    std::vector<Scene> scenes;
    std::vector<std::string> names;
    for (const fs::path& in :
         {kModels / "glTF-Sample-Assets" / "Box" / "glTF-Draco" / "Box.gltf",
          fixtures / "wrl" / "ccw_false.wrl", fixtures / "x3d" / "all_fields.x3dv"}) {
        if (!fs::exists(in)) continue;
        auto decoded = read_scene(in);
        ASSERT_TRUE(decoded) << in << ": " << decoded.error().to_string();
        for (const bool uniform : {false, true}) {
            scenes.push_back(decoded->scene);
            names.push_back(in.filename().string() + (uniform ? " uniform" : " as read"));
            if (!uniform) continue;
            RefineOptions ro;
            ro.uniform = true;
            ro.levels = 1;
            for (Shape& s : scenes.back().shapes) s.mesh = refine(s.mesh, ro).value().mesh;
        }
    }
    // Two colours that are one 8-bit value, per corner on one vertex.
    Mesh tri;
    tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    tri.indices = {0, 1, 2, 2, 1, 3};
    tri.attributes.push_back(AttributeChannel{"COLOR_0",
                                              AttributeKind::Color,
                                              Binding::PerCorner,
                                              3,
                                              {0.5f, 0.5f, 0.5f, 0.5001f, 0.5f, 0.5f},
                                              {0, 0, 0, 1, 1, 1}});
    scenes.push_back(Scene::from_mesh(tri, "rounded"));
    names.push_back("rounded colours");
    ASSERT_GE(scenes.size(), 5u);
    for (std::size_t i = 0; i < scenes.size(); ++i) {
        SCOPED_TRACE(names[i]);
        Scene scene = scenes[i];
        scene.materials.clear();  // PLY writes no materials (a loss of its own)
        for (Shape& s : scene.shapes) s.material = -1;
        WriteOptions wo;
        wo.format = Format::Ply;
        Diagnostics wd;
        const auto bytes = encode_scene(scene, wo, wd);
        ASSERT_TRUE(bytes) << bytes.error().to_string();
        for (const Diagnostic& x : wd)
            EXPECT_TRUE(x.kind != Diagnostic::Kind::Repair &&
                        x.message.find("coincident") == std::string::npos)
                << x.message;
        auto back = read_scene(std::span<const std::uint8_t>(*bytes), "back.ply");
        ASSERT_TRUE(back) << back.error().to_string();
        // What --strict refuses: any diagnostic but a note.
        for (const Diagnostic& x : back->diagnostics)
            EXPECT_EQ(x.kind, Diagnostic::Kind::Note) << x.to_string();
        Diagnostics fd;
        const auto flat = detail::flatten_scene(scene, "PLY", "out", fd);
        ASSERT_TRUE(flat);
        const Mesh& b = back->scene.shapes.at(0).mesh;
        ASSERT_EQ(b.indices.size(), flat->indices.size());
        EXPECT_EQ(b.positions.size(), flat->positions.size());
        for (const AttributeChannel& ch : flat->attributes) {
            if (ch.kind != AttributeKind::Normal) continue;
            const AttributeChannel* bn = nullptr;
            for (const AttributeChannel& c : b.attributes)
                if (c.kind == AttributeKind::Normal) bn = &c;
            ASSERT_NE(bn, nullptr);
            for (std::size_t c = 0; c < b.indices.size(); ++c)
                for (std::size_t k = 0; k < 3; ++k)
                    ASSERT_EQ(bn->values[3 * detail::value_index(b, *bn, c) + k],
                              ch.values[3 * detail::value_index(*flat, ch, c) + k])
                        << "corner " << c;
            break;
        }
    }
}

// Vertices that coincide in every property written (two instances over each other,
// flattened) cannot stay apart in PLY: the writer says so, as a loss, where it used to
// write them silently and the read back merged them as a repair.
TEST(PlyStlWriter, CoincidentVerticesAreALossWhenWritten) {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    m.indices = {0, 1, 2, 3, 4, 5};
    WriteOptions wo;
    wo.format = Format::Ply;
    Diagnostics d;
    ASSERT_TRUE(encode_scene(Scene::from_mesh(m, "twice"), wo, d));
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].kind, Diagnostic::Kind::Loss);
    EXPECT_NE(d[0].message.find("PLY output: 3 vertices equal another in position and every "
                                "property written"),
              std::string::npos)
        << d[0].message;
}

}  // namespace
}  // namespace meshpost::test
