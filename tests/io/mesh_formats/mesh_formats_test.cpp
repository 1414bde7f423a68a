// SPDX-License-Identifier: Apache-2.0
// OBJ / PLY / OFF / STL readers and writers (Draco's and OpenMesh's codecs) and the
// draco::Mesh <-> meshpost::Mesh conversion.
#include <draco/attributes/point_attribute.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "io/draco/draco_convert.h"
#include "io_helpers.h"
#include "meshpost/meshpost.h"

namespace fs = std::filesystem;
using namespace meshpost;

namespace {

const fs::path kModels = MESHPOST_SHARED_MODELS_DIR;

// A closed octahedron, 6 vertices, 8 faces, CCW seen from outside.
Mesh octahedron() {
    Mesh m;
    m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    m.indices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    return m;
}

// A 3x3 grid of quads (16 vertices, 18 triangles) with a per-corner UV seam down the
// middle column: one position, two UVs.
Mesh grid_with_seam() {
    Mesh m;
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x)
            m.positions.push_back({0.25f * x + 0.1f, 0.3f * y - 0.2f, 0.01f * x * y});
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x) {
            const std::uint32_t a = y * 4 + x, b = a + 1, c = a + 4, d = a + 5;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    // Values: per vertex, plus a second copy for the x == 2 column (seam).
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) uv.values.insert(uv.values.end(), {x / 3.0f, y / 3.0f});
    for (int y = 0; y < 4; ++y) uv.values.insert(uv.values.end(), {0.9f, y / 3.0f});
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const bool right = f % 6 >= 4;  // faces of the last column
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = m.indices[3 * f + k];
            const bool seam = v % 4 == 2;
            uv.indices.push_back(right && seam ? 16 + v / 4 : v);
        }
    }
    m.attributes.push_back(std::move(uv));
    return m;
}

Result<Decoded> round_trip(const Mesh& mesh, Format format) {
    Diagnostics diags;
    WriteOptions wo;
    wo.format = format;
    auto bytes = encode_scene(Scene::from_mesh(mesh, "m"), wo, diags);
    if (!bytes) return std::move(bytes).error();
    return read_scene(*bytes, std::string("roundtrip.") + to_string(format));
}

bool has_diag(const Diagnostics& d, Diagnostic::Kind kind, const std::string& word) {
    for (const auto& x : d)
        if (x.kind == kind && x.message.find(word) != std::string::npos) return true;
    return false;
}

void expect_same_positions(const Mesh& a, const Mesh& b, float tol) {
    ASSERT_EQ(a.positions.size(), b.positions.size());
    for (std::size_t i = 0; i < a.positions.size(); ++i) {
        EXPECT_NEAR(a.positions[i].x, b.positions[i].x, tol) << i;
        EXPECT_NEAR(a.positions[i].y, b.positions[i].y, tol) << i;
        EXPECT_NEAR(a.positions[i].z, b.positions[i].z, tol) << i;
    }
}

}  // namespace

TEST(MeshFormats, ObjRoundTripKeepsCountsAndPositions) {
    const Mesh m = octahedron();
    auto r = round_trip(m, Format::Obj);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(out.face_count(), m.face_count());
    expect_same_positions(m, out, 1e-6f);
    EXPECT_EQ(out.indices, m.indices);
}

TEST(MeshFormats, PlyRoundTripIsExact) {
    const Mesh m = octahedron();
    auto r = round_trip(m, Format::Ply);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(out.indices, m.indices);
    expect_same_positions(m, out, 0.0f);
}

TEST(MeshFormats, OffRoundTripIsExact) {
    const Mesh m = grid_with_seam();
    Mesh plain = m;
    plain.attributes.clear();
    auto r = round_trip(plain, Format::Off);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(out.indices, plain.indices);
    expect_same_positions(plain, out, 0.0f);
}

TEST(MeshFormats, StlRoundTripWeldsTheSoupAndSaysSo) {
    const Mesh m = octahedron();
    auto r = round_trip(m, Format::Stl);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(out.face_count(), 8u);
    EXPECT_EQ(out.vertex_count(), 6u);
    EXPECT_TRUE(has_diag(r->diagnostics, Diagnostic::Kind::Repair, "welded"));
    for (std::size_t c = 0; c < out.indices.size(); ++c)
        EXPECT_EQ(out.positions[out.indices[c]], m.positions[m.indices[c]]) << c;
}

TEST(MeshFormats, ObjKeepsUvSeamAsOnePositionTwoUvs) {
    const Mesh m = grid_with_seam();
    auto r = round_trip(m, Format::Obj);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(out.vertex_count(), 16u);
    EXPECT_EQ(out.face_count(), 18u);
    const AttributeChannel* uv = out.find(AttributeKind::TexCoord);
    ASSERT_NE(uv, nullptr);
    EXPECT_EQ(uv->binding, Binding::PerCorner);
    const AttributeChannel& in_uv = m.attributes[0];
    for (std::size_t c = 0; c < out.indices.size(); ++c)
        for (int k = 0; k < 2; ++k)
            EXPECT_NEAR(uv->value(uv->indices[c])[k], in_uv.value(in_uv.indices[c])[k], 1e-6f);
}

TEST(MeshFormats, DracoConversionSplitsOnlyAtSeams) {
    const Mesh m = grid_with_seam();
    auto dm = detail::mesh_to_draco(m);
    ASSERT_TRUE(dm) << dm.error().to_string();
    EXPECT_EQ((*dm)->num_points(), 16u + 4u);  // 4 seam vertices get a second point
    EXPECT_EQ((*dm)->num_faces(), 18u);
    Diagnostics diags;
    const detail::ReadContext ctx{"x", {}, nullptr, &diags};
    auto back = detail::mesh_from_draco(**dm, ctx);
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->positions, m.positions);
    EXPECT_EQ(back->indices, m.indices);
    ASSERT_EQ(back->attributes.size(), 1u);
    EXPECT_EQ(back->attributes[0].binding, Binding::PerCorner);
}

TEST(MeshFormats, DracoConversionKeepsPerVertexChannels) {
    Mesh m = octahedron();
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
    for (const Vec3f& p : m.positions) n.values.insert(n.values.end(), {p.x, p.y, p.z});
    m.attributes.push_back(n);
    auto dm = detail::mesh_to_draco(m);
    ASSERT_TRUE(dm);
    EXPECT_EQ((*dm)->num_points(), 6u);
    const detail::ReadContext ctx{"x", {}, nullptr, nullptr};
    auto back = detail::mesh_from_draco(**dm, ctx);
    ASSERT_TRUE(back);
    ASSERT_EQ(back->attributes.size(), 1u);
    EXPECT_EQ(back->attributes[0].binding, Binding::PerVertex);
    EXPECT_EQ(back->attributes[0].name, "NORMAL");
    EXPECT_EQ(back->attributes[0].values, n.values);
}

TEST(MeshFormats, ReadsStanfordBunnyObjWithUnreferencedVertices) {
    const fs::path p = kModels / "common-3d-test-models/stanford-bunny.obj";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    const Mesh& m = r->scene.shapes[0].mesh;
    EXPECT_EQ(m.vertex_count(), 35947u);
    EXPECT_EQ(m.face_count(), 69451u);
    EXPECT_EQ(detail::count_unreferenced_vertices(m), 1113u);
    EXPECT_TRUE(validate(m));
}

TEST(MeshFormats, ReadsDecimatedKnightOff) {
    const fs::path p = kModels / "libigl-tutorial-data/decimated-knight.off";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& m = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.vertex_count(), 502u);
    EXPECT_EQ(m.face_count(), 1000u);
}

TEST(MeshFormats, FanTriangulatesQuadOff) {
    const fs::path p = kModels / "libigl-tutorial-data/halftunnel.off";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& m = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.vertex_count(), 831u);
    EXPECT_EQ(m.face_count(), 2u * 784u);
}

TEST(MeshFormats, ReadsBunnyPly) {
    const fs::path p = kModels / "draco-testdata/bun_zipper.ply";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& m = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.vertex_count(), 35947u);
    EXPECT_EQ(m.face_count(), 69451u);
}

TEST(MeshFormats, ReadsHorseBinaryPly) {
    const fs::path p = kModels / "common-3d-test-models/horse.ply";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& m = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.vertex_count(), 48485u);
    EXPECT_EQ(m.face_count(), 96966u);
}

TEST(MeshFormats, RejectsGarbageObjNamingTheFile) {
    const std::string text = "v 1 2 3\nf 1 2 9\n";
    auto r = read_scene(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                        "broken.obj");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.file, "broken.obj");
}

TEST(MeshFormats, RejectsTruncatedPly) {
    const std::string text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n";
    auto r = read_scene(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                        "cut.ply");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.file, "cut.ply");
}

TEST(MeshFormats, FlattensTransformedInstancesForSingleMeshOutput) {
    Scene s = Scene::from_mesh(octahedron(), "a");
    Node second;
    second.name = "moved";
    second.transform.translation = {10, 0, 0};
    second.shapes.push_back(0);
    s.nodes.push_back(second);
    s.roots.push_back(1);
    WriteOptions wo;
    wo.format = Format::Ply;
    Diagnostics diags;
    auto bytes = encode_scene(s, wo, diags);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    EXPECT_TRUE(has_diag(diags, Diagnostic::Kind::Loss, "flattened"));
    auto r = read_scene(*bytes, "flat.ply");
    ASSERT_TRUE(r);
    const Mesh& m = r->scene.shapes.at(0).mesh;
    EXPECT_EQ(m.face_count(), 16u);
    EXPECT_FLOAT_EQ(bounds(m.positions).max.x, 11.0f);
}

TEST(MeshFormats, ObjOutputSaysWhenDracoRoundsCoordinates) {
    Mesh m = octahedron();
    m.positions[0].x = 1e-7f;
    Diagnostics diags;
    WriteOptions wo;
    wo.format = Format::Obj;
    auto bytes = encode_scene(Scene::from_mesh(m, "m"), wo, diags);
    ASSERT_TRUE(bytes);
    EXPECT_TRUE(has_diag(diags, Diagnostic::Kind::Loss, "rounded"));
    Diagnostics none;
    ASSERT_TRUE(encode_scene(Scene::from_mesh(octahedron(), "m"), wo, none));
    EXPECT_FALSE(has_diag(none, Diagnostic::Kind::Loss, "rounded"));
}

TEST(MeshFormats, ReadsAsciiStl) {
    const std::string text =
        "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 "
        "1 0\n"
        "  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 "
        "0\n"
        "   vertex 0 1 0\n  endloop\n endfacet\nendsolid t\n";
    auto r = read_scene(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                        "t.stl");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.at(0).mesh.face_count(), 2u);
    EXPECT_EQ(r->scene.shapes.at(0).mesh.vertex_count(), 4u);
}

TEST(MeshFormats, RejectsOffFaceIndexPastVertexCount) {
    const std::string text = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
    auto r = read_scene(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                        "bad.off");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.file, "bad.off");
    EXPECT_EQ(r.error().where.line, 6u);
    EXPECT_NE(r.error().message.find("index 7"), std::string::npos) << r.error().message;
}

TEST(MeshFormats, RejectsOffWithFewerVerticesThanFacesUseInsteadOfHanging) {
    // OpenMesh's reader loops forever on this (vertex lines read as faces).
    const std::string text =
        "OFF\n2 8 0\n1 0 0\n-1 0 0\n0 1 0\n0 -1 0\n0 0 1\n0 0 -1\n3 0 2 4\n3 2 1 4\n"
        "3 1 3 4\n3 3 0 4\n3 2 0 5\n3 1 2 5\n3 3 1 5\n3 0 3 5\n";
    auto r = read_scene(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                        "short.off");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
}

TEST(MeshFormats, TruncationsAndByteFlipsFailCleanly) {
    Mesh m = octahedron();
    AttributeChannel n{"NORMAL", AttributeKind::Normal, Binding::PerVertex, 3, {}, {}};
    for (const Vec3f& p : m.positions) n.values.insert(n.values.end(), {p.x, p.y, p.z});
    m.attributes.push_back(n);
    std::mt19937 rng(777);
    for (const Format f : {Format::Obj, Format::Ply, Format::Off, Format::Stl}) {
        Diagnostics d;
        WriteOptions wo;
        wo.format = f;
        auto bytes = encode_scene(Scene::from_mesh(m, "m"), wo, d);
        ASSERT_TRUE(bytes);
        const std::string name = std::string("x.") + to_string(f);
        SCOPED_TRACE(name);
        // Draco's decoders run in a child process (a fork per read): dense cuts over
        // the header, sampled after it.
        const std::size_t stride = std::max<std::size_t>(1, bytes->size() / 200);
        for (std::size_t k = 0; k < bytes->size(); k += k < 256 ? 1 : stride) {
            std::vector<std::uint8_t> cut(bytes->begin(),
                                          bytes->begin() + static_cast<std::ptrdiff_t>(k));
            auto r = read_scene(cut, name);
            if (!r) {
                EXPECT_EQ(r.error().where.file, name);
            }
        }
        for (int i = 0; i < 600; ++i) {
            std::vector<std::uint8_t> bad = *bytes;
            bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
            auto r = read_scene(bad, name);
            if (!r) {
                EXPECT_EQ(r.error().where.file, name);
            }
        }
    }
}
