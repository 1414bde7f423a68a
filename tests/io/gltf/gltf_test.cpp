// SPDX-License-Identifier: Apache-2.0
// glTF 2.0 / GLB input and output, with KHR_draco_mesh_compression; output checked
// by the Khronos glTF-Validator and npm draco3d.
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "core/channel.h"
#include "io/draco/draco_convert.h"
#include "io/gltf/glb.h"
#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;
using json = nlohmann::json;

namespace {

// What writing `scene` as VRML97 reports: where a glTF input's skins, animations
// and cameras are said to be lost (reading them is no loss; glTF output keeps them).
Diagnostics vrml_diagnostics(const Scene& scene) {
    Diagnostics d;
    WriteOptions o;
    o.format = Format::Vrml;
    auto bytes = encode_scene(scene, o, d);
    EXPECT_TRUE(bytes) << bytes.error().to_string();
    return d;
}

const fs::path kSamples = kModels / "glTF-Sample-Assets";

std::size_t count_kind(const Diagnostics& d, Diagnostic::Kind k) {
    std::size_t n = 0;
    for (const auto& x : d) n += x.kind == k ? 1 : 0;
    return n;
}

// The BIN chunk of one triangle: 3 float positions (36 bytes), then the indices
// 0, 1, `last` as UNSIGNED_SHORT (6 bytes, 2 of padding).
std::vector<std::uint8_t> one_triangle_bin(std::uint16_t last) {
    std::vector<std::uint8_t> bin;
    put_floats(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
    const std::uint16_t idx[3] = {0, 1, last};
    put_padded(bin, idx, sizeof idx);
    return bin;
}

// A GLB document over one_triangle_bin() whose POSITION accessor claims `count` vertices.
json one_triangle_document(const std::vector<std::uint8_t>& bin, std::size_t count) {
    return {{"asset", {{"version", "2.0"}}},
            {"buffers", {{{"byteLength", bin.size()}}}},
            {"bufferViews", {buffer_view(0, 36), buffer_view(36, 6)}},
            {"accessors",
             {position_accessor(0, count, {0, 0, 0}, {1, 1, 0}), accessor(1, 5123, 3, "SCALAR")}},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
            {"nodes", {{{"mesh", 0}}}},
            {"scenes", {{{"nodes", {0}}}}},
            {"scene", 0}};
}

// A scene with two nodes instancing one textured sphere, a second material-less
// shape under a child node, two materials and a PNG texture.
Scene sample_scene() {
    Scene s;
    s.name = "sample";
    Shape a;
    a.name = "sphere";
    a.mesh = uv_sphere(8, 12);
    a.material = 0;
    s.shapes.push_back(a);
    Shape b;
    b.name = "small";
    b.mesh = uv_sphere(4, 6, 0.5f);
    b.mesh.attributes.pop_back();  // no UVs
    b.material = 1;
    s.shapes.push_back(b);
    Material m0;
    m0.name = "textured";
    m0.base_color = {1, 0.5f, 0.25f, 1};
    m0.metallic = 0.1f;
    m0.roughness = 0.7f;
    m0.base_color_texture = 0;
    m0.double_sided = true;
    s.materials.push_back(m0);
    Material m1;
    m1.name = "blend";
    m1.alpha_mode = "BLEND";
    m1.base_color = {0, 1, 0, 0.5f};
    s.materials.push_back(m1);
    Texture t;
    t.name = "checker";
    t.mime_type = "image/png";
    // A 1x1 PNG.
    t.data = {0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
              0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
              0x00, 0x90, 0x77, 0x53, 0xDE, 0x00, 0x00, 0x00, 0x0C, 0x49, 0x44, 0x41, 0x54, 0x08,
              0xD7, 0x63, 0xF8, 0xCF, 0xC0, 0x00, 0x00, 0x03, 0x01, 0x01, 0x00, 0x18, 0xDD, 0x8D,
              0xB0, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};
    s.textures.push_back(t);
    Node root;
    root.name = "root";
    root.children = {1, 2};
    Node left;
    left.name = "left";
    left.transform.translation = {-3, 0, 0};
    left.shapes = {0};
    Node right;
    right.name = "right";
    right.transform.translation = {3, 0, 0};
    right.transform.rotation = {0, 0, 0.7071067811865476, 0.7071067811865476};
    right.shapes = {0};
    right.children = {3};
    Node child;
    child.name = "child";
    child.transform.scale = {2, 2, 2};
    child.shapes = {1};
    s.nodes = {root, left, right, child};
    s.roots = {0};
    return s;
}

// Runs tools/checks/node/validate-gltf.mjs; returns the parsed JSON summary.
json validate(const fs::path& file) {
    const auto r = run_node("validate-gltf.mjs", quote(file));
    EXPECT_EQ(r.status, 0) << r.out;
    try {
        return json::parse(r.out);
    } catch (const std::exception& e) {
        ADD_FAILURE() << "validator output is not JSON: " << r.out;
        return json::object();
    }
}

}  // namespace

TEST(GltfRead, DracoBoxGltfWithExternalBin) {
    const fs::path p = kSamples / "Box/glTF-Draco/Box.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    ASSERT_EQ(s.shapes.size(), 1u);
    EXPECT_EQ(s.shapes[0].mesh.face_count(), 12u);
    EXPECT_EQ(s.shapes[0].mesh.vertex_count(), 8u);
    EXPECT_NE(s.shapes[0].mesh.find(AttributeKind::Normal), nullptr);
    EXPECT_EQ(s.nodes.size(), 2u);
    ASSERT_EQ(s.roots.size(), 1u);
    EXPECT_EQ(s.nodes[s.roots[0]].children.size(), 1u);
    ASSERT_TRUE(s.nodes[s.roots[0]].transform.matrix.has_value());  // Y-up -> Z-up matrix
    EXPECT_EQ(s.materials.size(), 1u);
}

TEST(GltfRead, DuckKeepsTextureMaterialAndReportsCamera) {
    const fs::path p = kSamples / "Duck/glTF-Draco/Duck.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    ASSERT_EQ(s.shapes.size(), 1u);
    EXPECT_EQ(s.shapes[0].mesh.face_count(), 4212u);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].mime_type, "image/png");
    EXPECT_GT(s.textures[0].data.size(), 1000u);
    EXPECT_EQ(s.textures[0].uri, "DuckCM.png");
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].base_color_texture, 0);
    EXPECT_NE(s.shapes[0].mesh.find(AttributeKind::TexCoord), nullptr);
    EXPECT_FALSE(has_diagnostic(r->diagnostics, Diagnostic::Kind::Loss, "camera"));
    EXPECT_TRUE(has_diagnostic(vrml_diagnostics(s), Diagnostic::Kind::Loss, "camera"));
}

TEST(GltfRead, CesiumMilkTruckKeepsHierarchyMaterialsTexture) {
    const fs::path p = kSamples / "CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    const Scene& s = r->scene;
    EXPECT_EQ(s.shapes.size(), 4u);
    EXPECT_EQ(s.face_count(), 2856u);
    EXPECT_EQ(s.nodes.size(), 6u);
    EXPECT_EQ(s.materials.size(), 4u);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].mime_type, "image/jpeg");
    // Two wheel nodes share one mesh: instancing kept.
    std::size_t instanced = 0;
    std::vector<int> uses(s.shapes.size(), 0);
    for (const Node& n : s.nodes)
        for (const auto sh : n.shapes) ++uses[sh];
    for (const int u : uses) instanced += u > 1 ? 1 : 0;
    EXPECT_GE(instanced, 1u);
    EXPECT_FALSE(has_diagnostic(r->diagnostics, Diagnostic::Kind::Loss, "animation"));
    EXPECT_TRUE(has_diagnostic(vrml_diagnostics(s), Diagnostic::Kind::Loss, "animation"));
    std::size_t named = 0;
    for (const Node& n : s.nodes) named += n.name.empty() ? 0 : 1;
    EXPECT_GT(named, 0u);
}

TEST(GltfRead, BoxDracoGlb) {
    const fs::path p = kModels / "draco-testdata/Box_Draco.glb";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.face_count(), 12u);
    // From memory too (GLB is self-contained).
    const auto bytes = read_bytes(p);
    auto m = read_scene(bytes, "Box_Draco.glb");
    ASSERT_TRUE(m) << m.error().to_string();
    EXPECT_EQ(m->scene.face_count(), 12u);
}

TEST(GltfRead, TwoCylinderEngineDraco2017) {
    const fs::path p =
        kModels / "gltf-test-draco2017/2CylinderEngine/glTF-Draco/2CylinderEngine.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    auto r = read_scene(p);
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.shapes.size(), 34u);
    EXPECT_EQ(r->scene.face_count(), 65317u);
    EXPECT_EQ(r->scene.nodes.size(), 82u);
}

// Skins are kept for glTF output (a loss only when another format is written);
// morph targets are kept as MorphDelta channels (issue #21 item 2), no loss either.
TEST(GltfRead, MorphTargetsAndSkinsAreReportedNotFatal) {
    for (const char* f : {"MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf",
                          "RiggedSimple/glTF-Draco/RiggedSimple.gltf"}) {
        const fs::path p = kSamples / f;
        MESHPOST_SKIP_WITHOUT(p);
        auto r = read_scene(p);
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_GT(r->scene.face_count(), 0u);
        EXPECT_EQ(count_kind(r->diagnostics, Diagnostic::Kind::Loss), 0u) << f;
        if (std::string(f).starts_with("Morph")) {
            for (const Shape& s : r->scene.shapes)
                EXPECT_NE(s.mesh.find(std::string_view("TARGET_0_POSITION")), nullptr);
        } else {
            EXPECT_TRUE(has_diagnostic(vrml_diagnostics(r->scene), Diagnostic::Kind::Loss, "skin"))
                << f;
        }
    }
}

TEST(GltfRejects, MissingBinNamingTheFile) {
    const fs::path p = kSamples / "Box/glTF-Draco/Box.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    const TempDir tmp;
    fs::copy_file(p, tmp.path / "Box.gltf");
    auto r = read_scene(tmp.path / "Box.gltf");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Io);
    EXPECT_NE(r.error().message.find("Box.bin"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("/buffers/0/uri"), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().where.file, (tmp.path / "Box.gltf").string());
}

TEST(GltfRejects, UriEscapingTheInputDirectory) {
    const std::string doc =
        R"({"asset":{"version":"2.0"},"buffers":[{"uri":"../../etc/passwd","byteLength":4}]})";
    const TempDir tmp;
    write_bytes(tmp.path / "evil.gltf", as_bytes(doc));
    auto r = read_scene(tmp.path / "evil.gltf");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("/buffers/0/uri"), std::string::npos) << r.error().message;
}

TEST(GltfRejects, GlbWithWrongChunkLength) {
    const fs::path p = kModels / "draco-testdata/Box_Draco.glb";
    MESHPOST_SKIP_WITHOUT(p);
    auto bytes = read_bytes(p);
    ASSERT_GT(bytes.size(), 20u);
    const std::uint32_t bad = 0x7fffff00u;
    std::memcpy(bytes.data() + 12, &bad, 4);  // JSON chunk length
    auto r = read_scene(bytes, "bad_chunk.glb");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::Parse);
    EXPECT_NE(r.error().message.find("GLB_CHUNK_LENGTH_MISMATCH"), std::string::npos)
        << r.error().message;
    EXPECT_TRUE(r.error().where.has_byte_offset);
    EXPECT_EQ(r.error().where.file, "bad_chunk.glb");
    // Declared total length wrong.
    auto bytes2 = read_bytes(p);
    const std::uint32_t total = static_cast<std::uint32_t>(bytes2.size() + 100);
    std::memcpy(bytes2.data() + 8, &total, 4);
    auto r2 = read_scene(bytes2, "bad_length.glb");
    ASSERT_FALSE(r2);
    EXPECT_NE(r2.error().message.find("GLB_LENGTH_MISMATCH"), std::string::npos)
        << r2.error().message;
}

TEST(GltfRejects, TruncatedGlb) {
    const fs::path p = kModels / "draco-testdata/Box_Draco.glb";
    MESHPOST_SKIP_WITHOUT(p);
    auto bytes = read_bytes(p);
    ASSERT_GT(bytes.size(), 40u);
    bytes.resize(bytes.size() - 40);
    auto r = read_scene(bytes, "cut.glb");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.file, "cut.glb");
}

TEST(GltfRejects, AccessorOutOfRange) {
    // One triangle, but the POSITION accessor claims 30 vertices in a 36-byte view.
    const std::vector<std::uint8_t> bin = one_triangle_bin(2);
    json j = one_triangle_document(bin, 30);
    const auto glb = detail::build_glb(j.dump(), bin);
    auto r = read_scene(glb, "oob.glb");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("/accessors/0"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("ACCESSOR_TOO_LONG"), std::string::npos) << r.error().message;
    // The same file with a valid count decodes.
    j["accessors"][0]["count"] = 3;
    auto ok = read_scene(detail::build_glb(j.dump(), bin), "ok.glb");
    ASSERT_TRUE(ok) << ok.error().to_string();
    EXPECT_EQ(ok->scene.face_count(), 1u);
}

TEST(GltfRejects, IndexPastVertexCount) {
    const std::vector<std::uint8_t> bin = one_triangle_bin(7);
    const json j = one_triangle_document(bin, 3);
    auto r = read_scene(detail::build_glb(j.dump(), bin), "badindex.glb");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().where.file, "badindex.glb");
}

TEST(GltfRejects, NodeCycle) {
    const std::string doc =
        R"({"asset":{"version":"2.0"},"nodes":[{"children":[1]},{"children":[0]}],"scenes":[{"nodes":[0]}]})";
    auto r = read_scene(as_bytes(doc), "cycle.gltf");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("NODE_LOOP"), std::string::npos) << r.error().message;
}

TEST(GltfRejects, DeepJson) {
    std::string doc = R"({"asset":{"version":"2.0"},"extras":)";
    for (int i = 0; i < 200; ++i) doc += "[";
    for (int i = 0; i < 200; ++i) doc += "]";
    doc += "}";
    auto r = read_scene(as_bytes(doc), "deep.gltf");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, ErrorCode::LimitExceeded);
}

TEST(GltfWrite, GlbAndGltfPassTheValidator) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    const TempDir tmp;
    const Scene s = sample_scene();
    for (const char* name : {"out.glb", "out.gltf"}) {
        SCOPED_TRACE(name);
        WriteOptions wo;
        wo.generator = "meshpost-test";
        auto w = write_scene(s, tmp.path / name, wo);
        ASSERT_TRUE(w) << w.error().to_string();
        const json v = validate(tmp.path / name);
        EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
        EXPECT_EQ(v.value("warnings", -1), 0) << v.dump(1);
        EXPECT_EQ(v.value("generator", std::string()), "meshpost-test");
        EXPECT_EQ(v.value("triangles", 0), static_cast<int>(s.face_count()));
        // One glTF vertex per unique (position, uv) combination: the sphere's seam only.
        std::size_t expect_vertices = 0;
        for (const Shape& sh : s.shapes) {
            auto dm = detail::mesh_to_draco(sh.mesh);
            ASSERT_TRUE(dm);
            expect_vertices += (*dm)->num_points();
        }
        EXPECT_EQ(v.value("vertices", 0), static_cast<int>(expect_vertices));
    }
    EXPECT_TRUE(fs::exists(tmp.path / "out.bin"));
}

TEST(GltfWrite, RoundTripKeepsStructure) {
    const TempDir tmp;
    const Scene s = sample_scene();
    for (const char* name : {"rt.glb", "rt.gltf"}) {
        SCOPED_TRACE(name);
        auto w = write_scene(s, tmp.path / name);
        ASSERT_TRUE(w) << w.error().to_string();
        auto r = read_scene(tmp.path / name);
        ASSERT_TRUE(r) << r.error().to_string();
        const Scene& o = r->scene;
        EXPECT_EQ(o.nodes.size(), s.nodes.size());
        EXPECT_EQ(o.shapes.size(), s.shapes.size());
        EXPECT_EQ(o.materials.size(), s.materials.size());
        ASSERT_EQ(o.textures.size(), 1u);
        EXPECT_EQ(o.textures[0].data.size(), s.textures[0].data.size());
        EXPECT_EQ(o.textures[0].data, s.textures[0].data);
        EXPECT_EQ(o.face_count(), s.face_count());
        std::set<std::string> shape_names;
        for (const Shape& sh : o.shapes) shape_names.insert(sh.name);
        EXPECT_TRUE(shape_names.count("sphere")) << "glTF mesh names come from the shapes";
        std::set<std::string> names;
        for (const Node& n : o.nodes) names.insert(n.name);
        for (const Node& n : s.nodes) EXPECT_TRUE(names.count(n.name)) << n.name;
        // Materials and transforms.
        bool found_blend = false;
        for (const Material& m : o.materials)
            found_blend = found_blend || (m.name == "blend" && m.alpha_mode == "BLEND");
        EXPECT_TRUE(found_blend);
        for (const Node& n : o.nodes)
            if (n.name == "left") {
                EXPECT_DOUBLE_EQ(n.transform.to_matrix()[12], -3.0);
            }
        // Instancing: 'left' and 'right' share their shape.
        std::vector<std::uint32_t> left, right;
        for (const Node& n : o.nodes) {
            if (n.name == "left") left = n.shapes;
            if (n.name == "right") right = n.shapes;
        }
        EXPECT_EQ(left, right);
        EXPECT_FALSE(left.empty());
        // Geometry: the sphere comes back with the same positions per corner.
        const Mesh& a = s.shapes[0].mesh;
        const Mesh& b = o.shapes[left[0]].mesh;
        ASSERT_EQ(a.face_count(), b.face_count());
        expect_same_orientation(a, b);
    }
}

TEST(GltfWrite, DracoCompressedPassesValidatorAndDecodesToOurCounts) {
    std::string missing = node_tools_missing("gltf-validator");
    if (missing.empty()) missing = node_tools_missing("draco3d");
    if (!missing.empty()) FAIL() << missing;
    const TempDir tmp;
    const Scene s = sample_scene();
    WriteOptions wo;
    wo.draco = true;
    wo.draco_position_bits = 12;
    auto w = write_scene(s, tmp.path / "d.glb", wo);
    ASSERT_TRUE(w) << w.error().to_string();
    const json v = validate(tmp.path / "d.glb");
    EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
    EXPECT_EQ(v.value("warnings", -1), 0) << v.dump(1);
    // extensionsUsed and extensionsRequired both name KHR_draco_mesh_compression.
    const auto bytes = read_bytes(tmp.path / "d.glb");
    const detail::ReadContext ctx{"d.glb", {}, nullptr, nullptr};
    auto parts = detail::parse_glb(bytes, ctx);
    ASSERT_TRUE(parts);
    const json j = json::parse(parts->json);
    ASSERT_TRUE(j.contains("extensionsRequired"));
    EXPECT_NE(std::find(j["extensionsRequired"].begin(), j["extensionsRequired"].end(),
                        "KHR_draco_mesh_compression"),
              j["extensionsRequired"].end());
    EXPECT_NE(std::find(j["extensionsUsed"].begin(), j["extensionsUsed"].end(),
                        "KHR_draco_mesh_compression"),
              j["extensionsUsed"].end());
    // Each Draco payload, decoded by draco3d, has the faces and points we meant.
    ASSERT_EQ(j["meshes"].size(), 2u);
    std::size_t checked = 0;
    for (const auto& m : j["meshes"])
        for (const auto& p : m["primitives"]) {
            const auto& ext = p["extensions"]["KHR_draco_mesh_compression"];
            const auto& bv = j["bufferViews"][ext["bufferView"].get<std::size_t>()];
            const std::size_t off = bv.value("byteOffset", 0u),
                              len = bv["byteLength"].get<std::size_t>();
            const fs::path drc = tmp.path / ("p" + std::to_string(checked) + ".drc");
            write_bytes(drc, parts->bin.subspan(off, len));
            const auto res = run_node("draco-decode.mjs", quote(drc));
            ASSERT_EQ(res.status, 0) << res.out;
            const json d = json::parse(res.out);
            const std::size_t idx_count =
                j["accessors"][p["indices"].get<std::size_t>()]["count"].get<std::size_t>();
            EXPECT_EQ(d["faces"].get<std::size_t>() * 3, idx_count);
            const std::size_t pos_count =
                j["accessors"][p["attributes"]["POSITION"].get<std::size_t>()]["count"]
                    .get<std::size_t>();
            EXPECT_EQ(d["points"].get<std::size_t>(), pos_count);
            ++checked;
        }
    EXPECT_EQ(checked, 2u);
    // Our reader gets the scene back.
    auto r = read_scene(tmp.path / "d.glb");
    ASSERT_TRUE(r) << r.error().to_string();
    EXPECT_EQ(r->scene.face_count(), s.face_count());
}

TEST(GltfWrite, ConvertsSharedSamplesToValidOutput) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    std::vector<fs::path> inputs;
    for (const char* f :
         {"glTF-Sample-Assets/CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf",
          "glTF-Sample-Assets/Duck/glTF-Draco/Duck.gltf",
          "gltf-test-draco2017/2CylinderEngine/glTF-Draco/2CylinderEngine.gltf",
          // Skinned: JOINTS_0 must come out as integers, with WEIGHTS_0.
          "glTF-Sample-Assets/RiggedSimple/glTF-Draco/RiggedSimple.gltf",
          "glTF-Sample-Assets/BrainStem/glTF-Draco/BrainStem.gltf", "draco-testdata/Box_Draco.glb"})
        if (fs::exists(kModels / f)) inputs.push_back(kModels / f);
    if (inputs.empty()) GTEST_SKIP() << "shared glTF models absent";
    const TempDir tmp;
    for (const fs::path& in : inputs) {
        SCOPED_TRACE(in.string());
        auto r = read_scene(in);
        ASSERT_TRUE(r) << r.error().to_string();
        for (const bool draco : {false, true}) {
            WriteOptions wo;
            wo.draco = draco;
            const fs::path out = tmp.path / (in.stem().string() + (draco ? "_draco.glb" : ".gltf"));
            auto w = write_scene(r->scene, out, wo);
            ASSERT_TRUE(w) << w.error().to_string();
            const json v = validate(out);
            EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
            auto back = read_scene(out);
            ASSERT_TRUE(back) << back.error().to_string();
            EXPECT_EQ(back->scene.nodes.size(), r->scene.nodes.size());
            EXPECT_EQ(back->scene.materials.size(), r->scene.materials.size());
            EXPECT_EQ(back->scene.textures.size(), r->scene.textures.size());
            if (!draco) {
                EXPECT_EQ(back->scene.face_count(), r->scene.face_count());
            }
        }
    }
}

TEST(GltfWrite, FailedWriteLeavesNoFile) {
    const TempDir tmp;
    WriteOptions wo;
    wo.draco = true;
    wo.draco_position_bits = 0;
    auto w = write_scene(sample_scene(), tmp.path / "x.glb", wo);
    ASSERT_FALSE(w);
    EXPECT_FALSE(fs::exists(tmp.path / "x.glb"));
}

TEST(GltfRead, PointPrimitivePassesThroughWithANote) {
    std::vector<std::uint8_t> bin;
    put_floats(bin, {0, 0, 0, 1, 0, 0, 0, 1, 0});
    const json j = {
        {"asset", {{"version", "2.0"}}},
        {"buffers", {{{"byteLength", bin.size()}}}},
        {"bufferViews", json::array({buffer_view(0, 36)})},
        {"accessors", json::array({position_accessor(0, 3, {0, 0, 0}, {1, 1, 0})})},
        {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}}},
        {"nodes", {{{"mesh", 0}}}},
        {"scenes", {{{"nodes", {0}}}}},
        {"scene", 0}};
    auto r = read_scene(detail::build_glb(j.dump(), bin), "points.glb");
    if (!r) {
        // Draco's glTF decoder may refuse point primitives; it must then say so clearly.
        EXPECT_EQ(r.error().where.file, "points.glb");
        GTEST_SKIP() << "Draco refuses point primitives: " << r.error().to_string();
    }
    ASSERT_EQ(r->scene.shapes.size(), 1u);
    EXPECT_EQ(r->scene.shapes[0].mode, PrimitiveMode::Points);
    EXPECT_EQ(r->scene.shapes[0].mesh.vertex_count(), 3u);
    EXPECT_TRUE(has_diagnostic(r->diagnostics, Diagnostic::Kind::Note, "points"));
    // And out again as points.
    Diagnostics d;
    WriteOptions wo;
    wo.format = Format::Glb;
    auto bytes = encode_scene(r->scene, wo, d);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    auto back = read_scene(*bytes, "points_out.glb");
    ASSERT_TRUE(back) << back.error().to_string();
    ASSERT_EQ(back->scene.shapes.size(), 1u);
    EXPECT_EQ(back->scene.shapes[0].mode, PrimitiveMode::Points);
    EXPECT_EQ(back->scene.shapes[0].mesh.vertex_count(), 3u);
}

TEST(GltfWrite, CarriesNodeAndMaterialExtras) {
    Scene s = sample_scene();
    s.nodes[1].extras_json = R"({"extras":{"tag":"left-node"}})";
    s.materials[0].extras_json = R"({"extras":{"shader":"x"}})";
    Diagnostics d;
    WriteOptions wo;
    wo.format = Format::Glb;
    auto bytes = encode_scene(s, wo, d);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    auto r = read_scene(*bytes, "extras.glb");
    ASSERT_TRUE(r) << r.error().to_string();
    bool node_ok = false, mat_ok = false;
    for (const Node& n : r->scene.nodes)
        node_ok = node_ok || n.extras_json.find("left-node") != std::string::npos;
    for (const Material& m : r->scene.materials)
        mat_ok = mat_ok || m.extras_json.find("shader") != std::string::npos;
    EXPECT_TRUE(node_ok);
    EXPECT_TRUE(mat_ok);
}

TEST(GltfWrite, TextureTransformRoundTrips) {
    Scene s = sample_scene();
    const double r = 0.5, c = std::cos(r), sn = std::sin(r), sx = 2, sy = 3;
    s.materials[0].texture_transform = std::array<float, 9>{
        float(c * sx), float(sn * sx), 0, float(-sn * sy), float(c * sy), 0, 0.25f, 0.5f, 1};
    Diagnostics d;
    WriteOptions wo;
    wo.format = Format::Glb;
    auto bytes = encode_scene(s, wo, d);
    ASSERT_TRUE(bytes) << bytes.error().to_string();
    EXPECT_FALSE(has_diagnostic(d, Diagnostic::Kind::Loss, "texture transform"));
    auto back = read_scene(*bytes, "tt.glb");
    ASSERT_TRUE(back) << back.error().to_string();
    const Material* m = nullptr;
    for (const Material& x : back->scene.materials)
        if (x.name == "textured") m = &x;
    ASSERT_NE(m, nullptr);
    ASSERT_TRUE(m->texture_transform.has_value());
    for (int i = 0; i < 9; ++i)
        EXPECT_NEAR((*m->texture_transform)[i], (*s.materials[0].texture_transform)[i], 1e-5) << i;
}

TEST(GltfWrite, EmptyShapeIsSkippedWithANoteAndOutputStaysValid) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    Scene s = sample_scene();
    s.shapes.push_back(Shape{});
    s.nodes[3].shapes.push_back(static_cast<std::uint32_t>(s.shapes.size() - 1));
    const TempDir tmp;
    auto w = write_scene(s, tmp.path / "e.glb");
    ASSERT_TRUE(w) << w.error().to_string();
    EXPECT_TRUE(has_diagnostic(*w, Diagnostic::Kind::Note, "empty shapes"));
    const json v = validate(tmp.path / "e.glb");
    EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
}

TEST(GltfWrite, WeightsWithoutWrittenJointsAreDroppedAndReported) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    // Three shapes: WEIGHTS alone (a file an earlier meshpost wrote from a skinned
    // input); WEIGHTS beside JOINTS that are not joint indices (not written); and two
    // sets, of which only the second's joints are written, so the second weights
    // (0.25, 0.75) are the ones kept.
    Scene s;
    auto channel = [](const char* name, AttributeKind kind, std::size_t nv,
                      std::initializer_list<float> value) {
        AttributeChannel c{name, kind, Binding::PerVertex, 4, {}, {}};
        for (std::size_t v = 0; v < nv; ++v) c.values.insert(c.values.end(), value);
        return c;
    };
    for (int variant = 0; variant < 3; ++variant) {
        Shape sh;
        sh.mesh = uv_sphere(6, 8);
        const std::size_t nv = sh.mesh.vertex_count();
        auto& at = sh.mesh.attributes;
        at.push_back(channel("WEIGHTS_0", AttributeKind::Weights, nv, {0.5f, 0.5f, 0, 0}));
        if (variant > 0)
            at.push_back(channel("JOINTS_0", AttributeKind::Joints, nv, {0.5f, 1, 0, 0}));
        if (variant == 2) {
            at.push_back(channel("WEIGHTS_1", AttributeKind::Weights, nv, {0.25f, 0.75f, 0, 0}));
            at.push_back(channel("JOINTS_1", AttributeKind::Joints, nv, {2, 3, 0, 0}));
        }
        s.shapes.push_back(sh);
    }
    const TempDir tmp;
    const fs::path out = tmp.path / "weights.glb";
    auto w = write_scene(s, out);
    ASSERT_TRUE(w) << w.error().to_string();
    EXPECT_TRUE(has_diagnostic(*w, Diagnostic::Kind::Loss, "3 WEIGHTS channels have no JOINTS"));
    EXPECT_TRUE(has_diagnostic(*w, Diagnostic::Kind::Loss, "not joint indices"));
    const json v = validate(out);
    EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
    auto back = read_scene(out);
    ASSERT_TRUE(back) << back.error().to_string();
    ASSERT_EQ(back->scene.shapes.size(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
        const Mesh& m = back->scene.shapes[i].mesh;
        EXPECT_NE(m.find(AttributeKind::Normal), nullptr);  // the rest is there
        const AttributeChannel* bw = m.find(AttributeKind::Weights);
        const AttributeChannel* bj = m.find(AttributeKind::Joints);
        if (i < 2) {
            EXPECT_EQ(bw, nullptr);
            EXPECT_EQ(bj, nullptr);
            continue;
        }
        ASSERT_NE(bw, nullptr);
        ASSERT_NE(bj, nullptr);
        EXPECT_FLOAT_EQ(bw->value(0)[1], 0.75f);
        EXPECT_FLOAT_EQ(bj->value(0)[1], 3.0f);
    }
}

TEST(GltfWrite, NonUnitNormalsAreNormalizedAndZeroOnesRepaired) {
    const std::string missing = node_tools_missing("gltf-validator");
    if (!missing.empty()) FAIL() << missing;
    Scene s;
    Shape sh;
    sh.mesh = uv_sphere(6, 8);
    AttributeChannel* n = sh.mesh.find(AttributeKind::Normal);
    ASSERT_NE(n, nullptr);
    ASSERT_EQ(n->binding, Binding::PerVertex);
    for (float& x : n->values) x *= 3.0f;               // length 3
    n->values[0] = n->values[1] = n->values[2] = 0.0f;  // one zero normal on the sphere
    // and one on a vertex no face uses
    sh.mesh.positions.push_back({5, 5, 5});
    n->values.insert(n->values.end(), {0.0f, 0.0f, 0.0f});
    s.shapes.push_back(sh);
    const TempDir tmp;
    const fs::path out = tmp.path / "normals.glb";
    auto w = write_scene(s, out);
    ASSERT_TRUE(w) << w.error().to_string();
    EXPECT_TRUE(has_diagnostic(*w, Diagnostic::Kind::Note, "normalized"));
    // One repair line with both counts.
    EXPECT_TRUE(has_diagnostic(*w, Diagnostic::Kind::Repair,
                               "glTF output: 2 normals were zero or not finite: 1 written as the "
                               "normal of the faces around them, 1 where no face with area uses "
                               "them as (0, 0, 1) (glTF requires unit normals)"));
    EXPECT_EQ(std::count_if(w->begin(), w->end(),
                            [](const Diagnostic& x) {
                                return x.message.find("zero or not finite") != std::string::npos;
                            }),
              1);
    EXPECT_FALSE(has_diagnostic(*w, Diagnostic::Kind::Loss, "zero"));
    const auto r = run_node("validate-gltf.mjs", quote(out));
    const json v = json::parse(r.out);
    EXPECT_EQ(v.value("errors", -1), 0) << v.dump(1);
    auto back = read_scene(out);
    ASSERT_TRUE(back) << back.error().to_string();
    const Mesh& bm = back->scene.shapes[0].mesh;
    const AttributeChannel* bn = bm.find(AttributeKind::Normal);
    ASSERT_NE(bn, nullptr);
    for (std::size_t i = 0; i < bn->value_count(); ++i) {
        const auto x = bn->value(i);
        EXPECT_NEAR(x[0] * x[0] + x[1] * x[1] + x[2] * x[2], 1.0f, 1e-6f) << i;
    }
    // The repaired one is its faces' normal: on the unit sphere, about its position.
    const Vec3f p0 = sh.mesh.positions[0];
    bool found = false;
    for (std::size_t vi = 0; vi < bm.vertex_count(); ++vi) {
        if (!(bm.positions[vi] == p0)) continue;
        found = true;
        for (std::size_t c = 0; c < bm.indices.size(); ++c)
            if (bm.indices[c] == vi) {
                const auto nv = bn->value(detail::value_index(bm, *bn, c));
                const double dot = nv[0] * p0.x + nv[1] * p0.y + nv[2] * p0.z;
                EXPECT_GT(dot, 0.9) << "the repaired normal points away from the sphere";
            }
    }
    EXPECT_TRUE(found);
}
