// SPDX-License-Identifier: Apache-2.0
// Raw Draco (.drc) input and output, checked against Debian's draco_decoder and
// npm draco3d as independent decoders.
#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "io/draco/draco_convert.h"
#include "io/draco/drc_header.h"
#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

std::vector<fs::path> shared_drc_files() {
    std::vector<fs::path> out;
    for (const char* dir : {"draco-testdata", "draco-encoded"}) {
        const fs::path d = kModels / dir;
        if (!fs::exists(d)) continue;
        for (const auto& e : fs::directory_iterator(d))
            if (e.path().extension() == ".drc") out.push_back(e.path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

Result<std::vector<std::uint8_t>> encode(const Mesh& mesh, WriteOptions wo) {
    wo.format = Format::Drc;
    Diagnostics d;
    return encode_scene(Scene::from_mesh(mesh, "m"), wo, d);
}

}  // namespace

TEST(DracoDecode, ReadsEveryMeshInTheSharedModels) {
    const auto files = shared_drc_files();
    if (files.empty()) GTEST_SKIP() << "no .drc under " << kModels << " (shared models absent)";
    std::size_t meshes = 0;
    for (const fs::path& p : files) {
        SCOPED_TRACE(p.string());
        auto r = read_scene(p);
        if (p.filename() == "pc_color.drc") {
            ASSERT_FALSE(r);
            continue;
        }
        ASSERT_TRUE(r) << r.error().to_string();
        ASSERT_EQ(r->scene.shapes.size(), 1u);
        const Mesh& m = r->scene.shapes[0].mesh;
        EXPECT_GT(m.face_count(), 0u);
        EXPECT_TRUE(validate(m));
        ++meshes;
        const std::string name = p.filename().string();
        if (name.starts_with("bunny")) {
            EXPECT_EQ(m.face_count(), 69451u);
        }
        if (name.starts_with("fandisk")) {
            EXPECT_EQ(m.face_count(), 12946u);
        }
        if (name.starts_with("test_nm")) {
            EXPECT_EQ(m.face_count(), 170u);
        }
        if (name.starts_with("cube_att")) {
            EXPECT_EQ(m.face_count(), 12u);
            EXPECT_EQ(m.vertex_count(), 8u) << "seam points weld to the cube's 8 corners";
            EXPECT_NE(m.find(AttributeKind::TexCoord), nullptr);
            EXPECT_NE(m.find(AttributeKind::Normal), nullptr);
        }
    }
    EXPECT_GE(meshes, 10u);
}

TEST(DracoDecode, HeaderCountsAgreeWithTheDecoder) {
    const auto files = shared_drc_files();
    if (files.empty()) GTEST_SKIP() << "no .drc under " << kModels << " (shared models absent)";
    for (const fs::path& p : files) {
        SCOPED_TRACE(p.string());
        const auto bytes = read_bytes(p);
        const detail::ReadContext ctx{p.string(), {}, nullptr, nullptr};
        auto h = detail::parse_draco_header(bytes, ctx);
        ASSERT_TRUE(h) << h.error().to_string();
        if (!h->declared_faces) continue;
        auto r = read_scene(p);
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_EQ(*h->declared_faces, r->scene.shapes[0].mesh.face_count());
    }
}

TEST(DracoDecode, WeldsSeamPointsAndReportsIt) {
    const fs::path p = kModels / "draco-testdata/cube_att.obj.sequential.cl3.2.2.drc";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes[0].mesh.vertex_count(), 8u);
    EXPECT_TRUE(has_diagnostic(r->diagnostics, Diagnostic::Kind::Repair, "welded 16"));
    const AttributeChannel* uv = r->scene.shapes[0].mesh.find(AttributeKind::TexCoord);
    ASSERT_NE(uv, nullptr);
    EXPECT_EQ(uv->binding, Binding::PerCorner);
}

// Debian's draco_decoder writes the same points and faces to PLY; our decode must
// give the same position (and normal) at every corner, bit for bit.
TEST(DracoDecode, MatchesDebianDracoDecoderVertexForVertex) {
    if (run("command -v draco_decoder >/dev/null 2>&1").status != 0)
        FAIL() << "draco_decoder (Debian package draco) is missing: run tools/setup.sh";
    std::vector<fs::path> files;
    for (const char* f :
         {"draco-testdata/car.drc", "draco-testdata/bunny_gltf.drc",
          "draco-testdata/test_nm.obj.edgebreaker.0.9.1.drc",
          "draco-testdata/cube_att.obj.sequential.cl3.2.2.drc", "draco-encoded/fandisk_qp8.drc"})
        if (fs::exists(kModels / f)) files.push_back(kModels / f);
    const TempDir tmp;
    if (files.empty()) {
        // No shared models: check our own encoding instead.
        auto bytes = encode(uv_sphere(), {});
        ASSERT_TRUE(bytes);
        write_bytes(tmp.path / "sphere.drc", *bytes);
        files.push_back(tmp.path / "sphere.drc");
    }
    for (const fs::path& p : files) {
        SCOPED_TRACE(p.string());
        const fs::path ply = tmp.path / (p.stem().string() + ".ply");
        const auto rc = run("draco_decoder -i " + quote(p) + " -o " + quote(ply) + " >/dev/null");
        ASSERT_EQ(rc.status, 0) << "draco_decoder failed on " << p;
        auto ref = read_scene(ply);
        ASSERT_TRUE(ref) << ref.error().to_string();
        auto ours = read_scene(p);
        ASSERT_TRUE(ours) << ours.error().to_string();
        const Mesh& a = ref->scene.shapes[0].mesh;
        const Mesh& b = ours->scene.shapes[0].mesh;
        ASSERT_EQ(a.face_count(), b.face_count());
        std::size_t diff = 0;
        for (std::size_t c = 0; c < a.indices.size(); ++c)
            diff += a.positions[a.indices[c]] == b.positions[b.indices[c]] ? 0 : 1;
        EXPECT_EQ(diff, 0u) << "corners whose position differs from draco_decoder's";
        const AttributeChannel* na = a.find(AttributeKind::Normal);
        const AttributeChannel* nb = b.find(AttributeKind::Normal);
        if (na && nb) {
            std::size_t ndiff = 0;
            for (std::size_t c = 0; c < a.indices.size(); ++c) {
                const std::uint32_t ia =
                    na->binding == Binding::PerVertex ? a.indices[c] : na->indices[c];
                const std::uint32_t ib =
                    nb->binding == Binding::PerVertex ? b.indices[c] : nb->indices[c];
                for (int k = 0; k < 3; ++k) {
                    const bool same = na->value(ia)[k] == nb->value(ib)[k];
                    if (!same && ndiff < 3)
                        ADD_FAILURE() << "corner " << c << " normal[" << k << "] "
                                      << na->value(ia)[k] << " vs " << nb->value(ib)[k];
                    ndiff += same ? 0 : 1;
                }
            }
            EXPECT_EQ(ndiff, 0u) << "normal components that differ from draco_decoder's";
        }
    }
}

TEST(DracoRoundTrip, Qp11KeepsFacesOrientationAndBounds) {
    const Mesh in = uv_sphere(16, 24);
    for (const int level : {7, 0, 10}) {
        SCOPED_TRACE("compression level " + std::to_string(level));
        WriteOptions wo;
        wo.draco_position_bits = 11;
        wo.draco_compression_level = level;
        auto bytes = encode(in, wo);
        ASSERT_TRUE(bytes) << bytes.error().to_string();
        auto r = read_scene(*bytes, "sphere.drc");
        ASSERT_TRUE(r) << r.error().to_string();
        const Mesh& out = r->scene.shapes[0].mesh;
        EXPECT_EQ(out.face_count(), in.face_count());
        EXPECT_EQ(out.vertex_count(), in.vertex_count());
        expect_same_orientation(in, out);
        const Bounds a = bounds(in.positions), b = bounds(out.positions);
        const float step = 4.0f / ((1 << 11) - 1);  // range 4 over 11 bits
        EXPECT_NEAR(a.min.x, b.min.x, step);
        EXPECT_NEAR(a.max.x, b.max.x, step);
        EXPECT_NEAR(a.min.y, b.min.y, step);
        EXPECT_NEAR(a.max.y, b.max.y, step);
        EXPECT_NEAR(a.min.z, b.min.z, step);
        EXPECT_NEAR(a.max.z, b.max.z, step);
        EXPECT_NE(out.find(AttributeKind::Normal), nullptr);
        const AttributeChannel* uv = out.find(AttributeKind::TexCoord);
        ASSERT_NE(uv, nullptr);
        EXPECT_EQ(uv->binding, Binding::PerCorner);
    }
}

TEST(DracoRoundTrip, LosslessWhenQuantizationIsOff) {
    const Mesh in = uv_sphere(6, 8);
    WriteOptions wo;
    wo.draco_position_bits = 0;
    wo.draco_normal_bits = 0;
    wo.draco_texcoord_bits = 0;
    wo.draco_compression_level = 0;  // sequential keeps face order
    auto bytes = encode(in, wo);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    auto r = read_scene(*bytes, "sphere.drc");
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->scene.shapes[0].mesh;
    ASSERT_EQ(out.face_count(), in.face_count());
    for (std::size_t c = 0; c < in.indices.size(); ++c)
        EXPECT_EQ(out.positions[out.indices[c]], in.positions[in.indices[c]]) << c;
}

TEST(DracoRoundTrip, RejectsBadQuantizationBits) {
    WriteOptions wo;
    wo.draco_position_bits = 31;
    auto bytes = encode(uv_sphere(4, 4), wo);
    ASSERT_FALSE(bytes);
    EXPECT_EQ(bytes.error().code, ErrorCode::Usage);
}

TEST(DracoRejects, TruncatedFileWithAParseErrorNamingIt) {
    auto bytes = encode(uv_sphere(), {});
    ASSERT_TRUE(bytes);
    for (const std::size_t keep :
         {std::size_t{4}, std::size_t{9}, std::size_t{14}, bytes->size() / 2, bytes->size() - 3}) {
        SCOPED_TRACE(keep);
        std::vector<std::uint8_t> cut(bytes->begin(),
                                      bytes->begin() + static_cast<std::ptrdiff_t>(keep));
        ReadOptions o;
        o.format = Format::Drc;
        auto r = read_scene(cut, "cut.drc", o);
        ASSERT_FALSE(r);
        EXPECT_EQ(r.error().code, ErrorCode::Parse);
        EXPECT_EQ(r.error().where.file, "cut.drc");
        EXPECT_NE(r.error().to_string().find("cut.drc"), std::string::npos);
    }
}

TEST(DracoRejects, TruncatedSharedFile) {
    const fs::path p = kModels / "draco-testdata/car.drc";
    MESHPOST_SKIP_WITHOUT(p);
    auto bytes = read_bytes(p);
    bytes.resize(bytes.size() / 2);
    auto r = read_scene(bytes, "car_half.drc");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_NE(r.error().to_string().find("car_half.drc"), std::string::npos);
    EXPECT_NE(r.error().message.find("decode failed"), std::string::npos) << r.error().message;
}

TEST(DracoRejects, PointCloudSaysSo) {
    const fs::path p = kModels / "draco-testdata/pc_color.drc";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("Draco point cloud (7733 points, no faces)"),
              std::string::npos)
        << r.error().message;
    EXPECT_EQ(r.error().where.file, p.string());
}

TEST(DracoRejects, NewerBitstreamVersionNamingIt) {
    auto bytes = encode(uv_sphere(4, 4), {});
    ASSERT_TRUE(bytes);
    (*bytes)[5] = 3;
    auto r = read_scene(*bytes, "future.drc");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Unsupported);
    EXPECT_NE(r.error().message.find("3.2"), std::string::npos) << r.error().message;
}

TEST(DracoRejects, HugeDeclaredFaceCountBeforeDecoding) {
    WriteOptions wo;
    wo.draco_compression_level = 0;  // sequential: counts follow the header
    auto bytes = encode(uv_sphere(4, 4), wo);
    ASSERT_TRUE(bytes);
    ASSERT_EQ((*bytes)[8], 0);  // sequential
    // Replace the num_faces varint with 2^32 - 1.
    std::vector<std::uint8_t> evil(bytes->begin(), bytes->begin() + 11);
    evil.insert(evil.end(), {0xff, 0xff, 0xff, 0xff, 0x0f});
    std::size_t pos = 11;
    while ((*bytes)[pos] & 0x80) ++pos;
    evil.insert(evil.end(), bytes->begin() + static_cast<std::ptrdiff_t>(pos + 1), bytes->end());
    auto r = read_scene(evil, "evil.drc");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
    EXPECT_NE(r.error().message.find("4294967295 faces"), std::string::npos) << r.error().message;
}

TEST(DracoDraco3d, DecodesOurOutputToTheCountsWeMeant) {
    const std::string missing = node_tools_missing("draco3d");
    if (!missing.empty()) FAIL() << missing;
    const TempDir tmp;
    const Mesh in = uv_sphere(10, 14);
    for (const int level : {0, 7}) {
        SCOPED_TRACE(level);
        WriteOptions wo;
        wo.draco_position_bits = 11;
        wo.draco_compression_level = level;
        const fs::path out = tmp.path / ("sphere" + std::to_string(level) + ".drc");
        auto w = write_scene(Scene::from_mesh(in, "s"), out, wo);
        ASSERT_TRUE(w) << w.error().to_string();
        const auto res = run_node("draco-decode.mjs", quote(out));
        ASSERT_EQ(res.status, 0) << res.out;
        const auto j = nlohmann::json::parse(res.out);
        EXPECT_EQ(j["geometry"], "mesh");
        EXPECT_EQ(j["faces"].get<std::size_t>(), in.face_count());
        // Points: one per (position, uv) combination, 15 more than vertices for the seam.
        auto ours = detail::mesh_to_draco(in);
        ASSERT_TRUE(ours);
        EXPECT_EQ(j["points"].get<std::size_t>(), (*ours)->num_points());
        const Bounds b = bounds(in.positions);
        const double step = 4.0 / ((1 << 11) - 1);
        EXPECT_NEAR(j["bboxMin"][0].get<double>(), b.min.x, step);
        EXPECT_NEAR(j["bboxMax"][0].get<double>(), b.max.x, step);
        EXPECT_NEAR(j["bboxMin"][2].get<double>(), b.min.z, step);
        EXPECT_NEAR(j["bboxMax"][2].get<double>(), b.max.z, step);
        EXPECT_EQ(j["attributes"].size(), 3u);
    }
}

// Issue #3: mesh -> Draco (qp 11) -> decode -> refine -> glTF, with counts,
// orientation and bounds as expected, and the GLB valid.
TEST(DracoPipeline, DecodeRefineAndEmitValidGlb) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    const TempDir tmp;
    const Mesh in = uv_sphere(10, 16);
    WriteOptions wo;
    wo.draco_position_bits = 11;
    ASSERT_TRUE(write_scene(Scene::from_mesh(in, "sphere"), tmp.path / "s.drc", wo));
    auto decoded = read_scene(tmp.path / "s.drc");
    ASSERT_TRUE(decoded) << decoded.error().to_string();
    const Mesh& d = decoded->scene.shapes.at(0).mesh;
    ASSERT_EQ(d.face_count(), in.face_count());
    auto refined = refine(d, refine_options(1, true));
    ASSERT_TRUE(refined) << refined.error().to_string();
    const Mesh& r = refined->mesh;
    EXPECT_EQ(r.face_count(), 4 * in.face_count());
    expect_same_orientation(in, r);
    const Bounds a = bounds(in.positions), b = bounds(r.positions);
    EXPECT_NEAR(a.min.x, b.min.x, 0.05);
    EXPECT_NEAR(a.max.z, b.max.z, 0.05);
    const WriteOptions go;
    auto w = write_scene(Scene::from_mesh(r, "refined"), tmp.path / "refined.glb", go);
    ASSERT_TRUE(w) << w.error().to_string();
    const auto res = run_node("validate-gltf.mjs", quote(tmp.path / "refined.glb"));
    EXPECT_EQ(res.status, 0) << res.out;
    const auto v = nlohmann::json::parse(res.out);
    EXPECT_EQ(v["errors"].get<int>(), 0) << res.out;
    EXPECT_EQ(v["triangles"].get<std::size_t>(), r.face_count());
    auto back = read_scene(tmp.path / "refined.glb");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->scene.face_count(), r.face_count());
    expect_same_orientation(r, back->scene.shapes.at(0).mesh);
}

// Every truncation and a fixed set of byte flips of small Draco and GLB inputs
// either decode or fail with an error naming the input; never crash (run under
// ASan/UBSan in CI).
TEST(DracoRejects, TruncationsAndByteFlipsFailCleanly) {
    std::vector<std::pair<std::string, std::vector<std::uint8_t>>> inputs;
    WriteOptions wo;
    for (const int level : {0, 7}) {
        wo.draco_compression_level = level;
        auto b = encode(uv_sphere(3, 4), wo);
        ASSERT_TRUE(b);
        inputs.emplace_back("gen" + std::to_string(level) + ".drc", *b);
    }
    {
        const Scene sc = Scene::from_mesh(uv_sphere(3, 4), "s");
        Diagnostics d;
        WriteOptions g;
        g.format = Format::Glb;
        auto glb = encode_scene(sc, g, d);
        ASSERT_TRUE(glb);
        inputs.emplace_back("plain.glb", *glb);
        g.draco = true;
        auto dglb = encode_scene(sc, g, d);
        ASSERT_TRUE(dglb);
        inputs.emplace_back("draco.glb", *dglb);
    }
    for (const char* f : {"draco-testdata/cube_att.drc", "draco-testdata/Box_Draco.glb",
                          "draco-testdata/octagon_preserved.drc"})
        if (fs::exists(kModels / f))
            inputs.emplace_back(fs::path(f).filename().string(), read_bytes(kModels / f));
    std::mt19937 rng(12345);
    for (const auto& [name, bytes] : inputs) {
        SCOPED_TRACE(name);
        // Every Draco decode forks a child (decode budget, ROBUSTNESS.md D3), so the
        // cuts are dense only over the headers and sampled after them.
        const std::size_t stride = std::max<std::size_t>(1, bytes.size() / 200);
        for (std::size_t n = 0; n < bytes.size(); n += n < 128 ? 1 : stride) {
            std::vector<std::uint8_t> cut(bytes.begin(),
                                          bytes.begin() + static_cast<std::ptrdiff_t>(n));
            auto r = read_scene(cut, name);
            if (!r) {
                EXPECT_EQ(r.error().where.file, name);
            }
        }
        for (int i = 0; i < 300; ++i) {
            std::vector<std::uint8_t> bad = bytes;
            bad[rng() % bad.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
            auto r = read_scene(bad, name);
            if (!r) {
                EXPECT_EQ(r.error().where.file, name);
            }
        }
    }
}

// Mesh::source_error (the simplification's error meshpost roundtrip records) goes into
// the file as standard Draco geometry metadata, which Draco's own decoder reads, and
// comes back; a mesh without one writes no entry.
TEST(DracoRoundTrip, SourceErrorTravelsAsGeometryMetadata) {
    Mesh m = icosphere(2);
    m.source_error = 0.0125;
    WriteOptions wo;
    wo.draco_position_bits = 11;
    auto bytes = encode(m, wo);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes->data()), bytes->size());
    draco::Decoder decoder;
    auto dm = decoder.DecodeMeshFromBuffer(&buffer);
    ASSERT_TRUE(dm.ok());
    ASSERT_NE(dm.value()->GetMetadata(), nullptr);
    double e = 0;
    EXPECT_TRUE(
        dm.value()->GetMetadata()->GetEntryDouble(std::string(detail::kSourceErrorKey), &e));
    EXPECT_EQ(e, 0.0125);
    auto back = read_scene(std::span<const std::uint8_t>(*bytes), "m.drc");
    ASSERT_TRUE(back) << back.error().to_string();
    ASSERT_EQ(back->scene.shapes.size(), 1u);
    EXPECT_EQ(back->scene.shapes[0].mesh.source_error, 0.0125);
    EXPECT_TRUE(back->scene.shapes[0].mesh.quantization.is_set());

    m.source_error = 0;
    auto plain = encode(m, wo);
    ASSERT_TRUE(plain);
    auto plain_back = read_scene(std::span<const std::uint8_t>(*plain), "m.drc");
    ASSERT_TRUE(plain_back);
    EXPECT_EQ(plain_back->scene.shapes[0].mesh.source_error, 0.0);
    EXPECT_LT(plain->size(), bytes->size());
}
