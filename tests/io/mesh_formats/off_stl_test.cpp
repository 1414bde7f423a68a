// SPDX-License-Identifier: Apache-2.0
// Our OFF and STL readers and OFF writer against the paths they replaced: OpenMesh's
// OFF and ASCII STL readers and OFF writer (off_openmesh_oracle.cpp, the former
// src/io/mesh_formats/off_openmesh.cpp) and Draco's binary STL decoder +
// mesh_from_draco: the same mesh on every OFF fixture and model and on OFF / STL
// files written from every model, and the same OFF bytes for every mesh OpenMesh
// can hold. Then what the readers reject.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "io/bytes/output_sink.h"
#include "io/mesh_formats/readers.h"
#include "off_openmesh_oracle.h"
#include "reader_oracle.h"

namespace meshpost::test {
namespace {

std::vector<std::uint8_t> ascii_stl_of(const Mesh& m) {
    std::string s = "solid test\n";
    char buf[32];
    auto num = [&](float f) { s += std::string(buf, std::to_chars(buf, buf + 32, f).ptr); };
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        s += "  facet normal 0 0 1\n    outer loop\n";
        for (const std::uint32_t v : m.face(f)) {
            s += "      vertex ";
            num(m.positions[v].x), s += ' ', num(m.positions[v].y), s += ' ', num(m.positions[v].z);
            s += '\n';
        }
        s += "    endloop\n  endfacet\n";
    }
    return text_bytes(s + "endsolid test\n");
}

std::vector<std::uint8_t> encoded(const Mesh& m, Format f) {
    WriteOptions wo;
    wo.format = f;
    Diagnostics d;
    auto b = encode_scene(Scene::from_mesh(m, "m"), wo, d);
    return b ? *b : std::vector<std::uint8_t>{};
}

TEST(OffStlReaders, SameMeshesAsOpenMeshAndDracoOnEveryModel) {
    Tally t;
    std::size_t off_bytes_same = 0, off_written = 0;
    for (const fs::path& in : sample_files({".off", ".obj", ".ply", ".wrl", ".x3d", ".drc"})) {
        const ReadOptions ro;
        Diagnostics a, b;
        const detail::ReadContext ours_ctx{in.string(), {}, &ro, &a};
        const detail::ReadContext oracle_ctx{in.string(), {}, &ro, &b};
        if (in.extension() == ".off") {
            const auto bytes = file_bytes(in);
            auto ours = detail::read_off(bytes, ours_ctx);
            auto oracle = detail::read_off_openmesh(bytes, oracle_ctx);
            ASSERT_EQ(bool(ours), bool(oracle)) << in;
            if (ours) expect_same_mesh(*ours, *oracle, in.string(), t);
            EXPECT_EQ(a.size(), b.size()) << in;
        }
        if (in.string().find("golden") != std::string::npos) continue;
        auto decoded = read_scene(in);
        if (!decoded || decoded->scene.shapes.empty()) continue;
        Mesh m = decoded->scene.shapes[0].mesh;
        m.attributes.clear();
        if (m.face_count() == 0) continue;
        SCOPED_TRACE(in.string());
        // STL, binary (vs Draco) and ASCII (vs OpenMesh).
        const auto bin = encoded(m, Format::Stl);
        ASSERT_FALSE(bin.empty());
        {
            Diagnostics x, y;
            auto ours = detail::read_stl(bin, {"b.stl", {}, &ro, &x});
            auto oracle = through_draco(bin, Format::Stl, {"b.stl", {}, &ro, &y});
            ASSERT_TRUE(ours && oracle);
            expect_same_mesh(*ours, *oracle, in.string() + " binary STL", t);
        }
        const auto ascii = ascii_stl_of(m);
        {
            Diagnostics x, y;
            auto ours = detail::read_stl(ascii, {"a.stl", {}, &ro, &x});
            auto oracle = detail::read_ascii_stl_openmesh(ascii, {"a.stl", {}, &ro, &y});
            ASSERT_TRUE(ours && oracle);
            // OpenMesh gives faces on non-manifold edges copies of their vertices; ours
            // keeps them: compare where OpenMesh kept the welded vertex count.
            if (ours->positions.size() == oracle->positions.size())
                expect_same_mesh(*ours, *oracle, in.string() + " ASCII STL", t);
        }
        // OFF bytes: ours against OpenMesh's writer.
        std::vector<std::uint8_t> ours_off;
        {
            detail::VectorSink sink(ours_off);
            Diagnostics d;
            ASSERT_TRUE(bool(detail::write_off(m, d, sink)));
            sink.flush();
        }
        Diagnostics d;
        auto oracle_off = detail::write_off_openmesh(m, d);
        ASSERT_TRUE(oracle_off);
        ++off_written;
        if (d.empty()) {  // OpenMesh could hold every face
            EXPECT_EQ(ours_off, *oracle_off) << "OFF bytes";
            off_bytes_same += ours_off == *oracle_off ? 1 : 0;
        }
        // And the OFF read back.
        Diagnostics x, y;
        auto back = detail::read_off(ours_off, {"o.off", {}, &ro, &x});
        auto back_oracle = detail::read_off_openmesh(ours_off, {"o.off", {}, &ro, &y});
        ASSERT_TRUE(back && back_oracle);
        expect_same_mesh(*back, *back_oracle, in.string() + " OFF", t);
        EXPECT_EQ(back->indices, m.indices);
    }
    EXPECT_GT(t.files, 50u);
    EXPECT_GT(off_bytes_same, 15u) << "of " << off_written;
    std::cout << "[ OffStl ] " << t.files << " meshes, " << t.ulps << " of " << t.floats
              << " floats one ulp apart; OFF bytes equal to OpenMesh's for " << off_bytes_same
              << " of " << off_written << "\n";
}

TEST(OffStlReaders, ReadsNormalsAndColoursOfNoffAndCoffThatOpenMeshLost) {
    const std::string noff = "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 1 0\n3 0 1 2\n";
    const std::string coff =
        "COFF\n# colours as bytes\n4 2 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 "
        "255\n1 1 0 10 20 30 255\n3 0 1 2\n4 0 1 3 2\n";
    for (const std::string& s : {noff, coff}) {
        const ReadOptions ro;
        Diagnostics a, b;
        auto ours = detail::read_off(text_bytes(s), {"c.off", {}, &ro, &a});
        auto oracle = detail::read_off_openmesh(text_bytes(s), {"c.off", {}, &ro, &b});
        ASSERT_TRUE(ours) << ours.error().to_string();
        ASSERT_TRUE(oracle);
        // The geometry is OpenMesh's; the channels are what the old path dropped.
        Mesh geometry = *ours;
        geometry.attributes.clear();
        Tally t;
        expect_same_mesh(geometry, *oracle, s.substr(0, 4), t);
        EXPECT_EQ(a.size(), b.size());
        ASSERT_EQ(ours->attributes.size(), 1u);
        const AttributeChannel& ch = ours->attributes[0];
        EXPECT_EQ(ch.binding, Binding::PerVertex);
        EXPECT_EQ(ch.value_count(), ours->positions.size());
        if (s == noff) {
            EXPECT_EQ(ch.name, "NORMAL");
            EXPECT_EQ(ch.values[8], 0.0f);
            EXPECT_EQ(ch.values[7], 1.0f);
        } else {
            EXPECT_EQ(ch.name, "COLOR_0");
            EXPECT_EQ(ch.values[0], 1.0f);
            EXPECT_EQ(ch.values[9], 10.0f / 255.0f);
        }
    }
}

void expect_error(const std::string& text, bool stl, ErrorCode code, std::uint32_t line,
                  const std::string& words) {
    const ReadOptions ro;
    Diagnostics d;
    const detail::ReadContext ctx{"bad", {}, &ro, &d};
    auto r =
        stl ? detail::read_stl(text_bytes(text), ctx) : detail::read_off(text_bytes(text), ctx);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().code, code) << r.error().to_string();
    EXPECT_EQ(r.error().where.line, line) << r.error().to_string();
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().to_string();
}

TEST(OffStlReaders, RejectBadInputNamingTheLine) {
    expect_error("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", false, ErrorCode::Parse, 6,
                 "index 7 is past the 3 vertices");
    expect_error("OFF\n3 1 0\n0 0 0\n1 0 0\n", false, ErrorCode::Parse, 4, "truncated: 2 of 3");
    expect_error("OFF\n1 0 0\n0 nan 0\n", false, ErrorCode::Parse, 3, "not finite");
    expect_error("OFF BINARY\n", false, ErrorCode::Unsupported, 1, "binary OFF");
    expect_error("OFF\n4000000000 1 0\n", false, ErrorCode::LimitExceeded, 2, "--max-vertices");
    expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\nendloop\n",
                 true, ErrorCode::Parse, 6, "3 numbers expected");
    expect_error("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\n", true,
                 ErrorCode::Parse, 5, "'vertex' expected");
}

TEST(OffStlReaders, RejectsBinaryStlWhoseCountOverrunsTheFile) {
    std::vector<std::uint8_t> b(84 + 50, 0);
    const std::uint32_t n = 1000;
    std::memcpy(b.data() + 80, &n, 4);
    const ReadOptions ro;
    Diagnostics d;
    auto r = detail::read_stl(b, {"t.stl", {}, &ro, &d});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.byte_offset, b.size());
    EXPECT_NE(r.error().message.find("1000 triangles need"), std::string::npos);
}

}  // namespace
}  // namespace meshpost::test
