// SPDX-License-Identifier: Apache-2.0
// Our OBJ reader against the path it replaced (Draco's ObjDecoder, deduplication
// off, + mesh_from_draco, run here in-process on files it reads safely): the same
// mesh -- positions, faces, every channel's name, kind, binding, values and
// indices -- on every OBJ fixture and shared model, on OBJs written from every
// model, and on hand-written files for the syntax corners (relative indices,
// polygons, usemtl / o, missing vt/vn indices). Numbers: ours are correctly
// rounded (std::from_chars); Draco's own parser may be one ulp off, and that is the
// only difference allowed, counted and bounded.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/mesh_formats/readers.h"
#include "reader_oracle.h"

namespace meshpost::test {
namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) { return file_bytes(p); }
std::vector<std::uint8_t> bytes_of(const std::string& s) { return text_bytes(s); }

void expect_same(const std::vector<std::uint8_t>& bytes, const std::string& what, Tally& t) {
    const ReadOptions ro;
    Diagnostics ours_d, draco_d;
    const detail::ReadContext ours_ctx{what, {}, &ro, &ours_d};
    const detail::ReadContext draco_ctx{what, {}, &ro, &draco_d};
    auto ours = detail::read_obj(bytes, ours_ctx);
    const std::optional<Mesh> oracle = through_draco(bytes, Format::Obj, draco_ctx);
    ASSERT_TRUE(oracle.has_value()) << what << ": Draco's path does not read it";
    ASSERT_TRUE(ours) << what << ": " << ours.error().to_string();
    expect_same_mesh(*ours, *oracle, what, t);
    EXPECT_EQ(ours_d.size(), draco_d.size()) << what;
}

TEST(ObjReader, SameMeshAsDracosPathOnEveryObjAndOnObjsWrittenFromEveryModel) {
    Tally t;
    const std::vector<fs::path> sources =
        sample_files({".obj", ".ply", ".off", ".wrl", ".x3d", ".glb", ".drc"});
    std::size_t written = 0;
    for (const fs::path& in : sources) {
        if (in.extension() == ".obj") expect_same(bytes_of(in), in.string(), t);
        if (written >= 60 || in.string().find("golden") != std::string::npos) continue;
        auto decoded = read_scene(in);
        if (!decoded) continue;
        WriteOptions wo;
        wo.format = Format::Obj;
        Diagnostics diags;
        auto obj = encode_scene(decoded->scene, wo, diags);
        if (!obj) continue;
        ++written;
        expect_same(*obj, in.string() + " as OBJ", t);
    }
    EXPECT_GT(t.files, 30u);
    // Draco's float parser sums digits in double: rarely one ulp off.
    EXPECT_LT(t.ulps * 1000, t.floats + 1000) << t.ulps << " of " << t.floats << " floats";
    std::cout << "[ ObjReader ] " << t.files << " files, " << t.floats << " floats, " << t.ulps
              << " one ulp apart from Draco's parse\n";
}

TEST(ObjReader, SameMeshAsDracosPathOnTheSyntaxCorners) {
    Tally t;
    const char* const cases[] = {
        // relative indices, a quad and a pentagon, comments, CRLF
        "# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\nf -5 -4 -3 -2\r\nf 1 2 3 4 5\n",
        // vt / vn with corners lacking them, unreferenced normal, negative tex
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 1 0 0\n"
        "f 1/1/1 2/2/1 3/3/1\nf 2//2 4//2 3//2\nf 2/-2 4/-1 3\n",
        // usemtl and o: numbered in first-use order
        "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nusemtl b\no one\n"
        "f 2 4 3\nusemtl a\nf 1 3 4\no two\nusemtl b\ng grp\ns 1\nf 1 2 4\n",
        // per-vertex UVs in another order than the vertices
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvt 0 1\nvt 1 0\nf 1/2 2/3 3/1\n",
        // duplicate values, unreferenced vertex, w and colour extras, scientific numbers
        "v 1e-3 -2.5E+2 .5 1\nv 1 0 0 0.1 0.2 0.3\nv 0 1 0\nv 9 9 9\nvn 0 0 1\nvn 0 0 1\n"
        "f 1//1 2//2 3//1\n",
        // faces before the vertices they use
        "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n",
    };
    int k = 0;
    for (const char* c : cases)
        expect_same(bytes_of(std::string(c)), "case" + std::to_string(k++), t);
    EXPECT_EQ(t.files, std::size(cases));
}

Result<Mesh> read_text(const std::string& text, const ReadOptions& ro = {}) {
    Diagnostics d;
    const detail::ReadContext ctx{"bad.obj", {}, &ro, &d};
    return detail::read_obj(bytes_of(text), ctx);
}

void expect_error_at(const std::string& text, ErrorCode code, std::uint32_t line,
                     std::uint32_t column, const std::string& words, const ReadOptions& ro = {}) {
    auto r = read_text(text, ro);
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().code, code) << text;
    EXPECT_EQ(r.error().where.file, "bad.obj");
    EXPECT_EQ(r.error().where.line, line) << r.error().to_string();
    EXPECT_EQ(r.error().where.column, column) << r.error().to_string();
    EXPECT_NE(r.error().message.find(words), std::string::npos) << r.error().to_string();
}

TEST(ObjReader, RejectsIndexPastTheVerticesNamingLineAndColumn) {
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1  2 7\n", ErrorCode::Parse, 5, 8,
                    "vertex index 7 is past the 3 vertices");
    expect_error_at("v 0 0 0\nv 1 0 0\nf -1 -2 -3\n", ErrorCode::Parse, 3, 9,
                    "index -3 reaches before the first of the 2 vertices");
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", ErrorCode::Parse, 5, 9,
                    "texture coordinate index 2 is past the 1");
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", ErrorCode::Parse, 4, 7, "index 0");
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999\n", ErrorCode::Parse, 4, 7,
                    "out of range");
}

TEST(ObjReader, RejectsBadNumbersAndShortFaces) {
    expect_error_at("v 0 nan 0\n", ErrorCode::Parse, 1, 5, "not a finite number");
    expect_error_at("v 0 1e999 0\n", ErrorCode::Parse, 1, 5, "not a finite number");
    expect_error_at("v 0 0\nf 1 1 1\n", ErrorCode::Parse, 1, 6, "3 numbers expected");
    expect_error_at("v 0 x 0\n", ErrorCode::Parse, 1, 5, "3 numbers expected");
    expect_error_at("v 0 0 0\nv 1 0 0\nf 1 2\n", ErrorCode::Parse, 3, 2, "at least 3");
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", ErrorCode::Parse, 4, 8,
                    "unexpected character");
}

TEST(ObjReader, RejectsCountsOverTheLimits) {
    ReadOptions ro;
    ro.limits.max_vertices = 2;
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\n", ErrorCode::LimitExceeded, 3, 1, "--max-vertices",
                    ro);
    ReadOptions rf;
    rf.limits.max_faces = 2;
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\nf 1 2 3\n",
                    ErrorCode::LimitExceeded, 6, 2, "--max-faces", rf);
    ReadOptions rp;
    rp.limits.max_polygon_size = 4;
    expect_error_at("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 1 2\n", ErrorCode::LimitExceeded, 4, 11,
                    "polygon limit", rp);
}

TEST(ObjReader, ReadsPolygonsPastDracosEightCorners) {
    std::string text;
    for (int i = 0; i < 12; ++i)
        text += "v " + std::to_string(std::cos(i * 0.5236)) + " " +
                std::to_string(std::sin(i * 0.5236)) + " 0\n";
    text += "f 1 2 3 4 5 6 7 8 9 10 11 12\n";
    auto r = read_text(text);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->face_count(), 10u);
    EXPECT_EQ(r->face(9)[0], 0u);
    EXPECT_EQ(r->face(9)[2], 11u);
}

}  // namespace
}  // namespace meshpost::test
