// SPDX-License-Identifier: Apache-2.0
// Plain glTF primitives read straight from their accessors (src/io/gltf_direct.cpp)
// must give exactly the meshes Draco's own glTF decoder gives. The oracle is the
// same file with every primitive carrying an extension the direct path does not
// take (and Draco ignores), so that Draco's scene decoder reads it.
#include "io/gltf/gltf_direct.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/gltf/glb.h"
#include "io_helpers.h"

using namespace meshpost;
using namespace meshpost::test;
using json = nlohmann::json;

namespace {

// A glTF document under construction: a BIN buffer and its views and accessors.
struct Doc {
    json j = {{"asset", {{"version", "2.0"}}},
              {"accessors", json::array()},
              {"bufferViews", json::array()},
              {"materials",
               {{{"name", "red"}, {"pbrMetallicRoughness", {{"baseColorFactor", {1, 0, 0, 1}}}}},
                {{"name", "two-sided"}, {"doubleSided", true}}}},
              {"meshes", {{{"name", "grid"}, {"primitives", json::array()}}}},
              {"nodes", {{{"mesh", 0}, {"name", "a"}}, {{"mesh", 0}, {"translation", {2, 0, 0}}}}},
              {"scenes", {{{"nodes", {0, 1}}}}},
              {"scene", 0}};
    std::vector<std::uint8_t> bin;

    std::size_t view(const void* data, std::size_t bytes, std::size_t stride = 0) {
        while (bin.size() % 4) bin.push_back(0);
        json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes}};
        if (stride) v["byteStride"] = stride;
        const auto* p = static_cast<const std::uint8_t*>(data);
        bin.insert(bin.end(), p, p + bytes);
        j["bufferViews"].push_back(v);
        return j["bufferViews"].size() - 1;
    }
    std::size_t accessor(std::size_t view, std::size_t offset, int ctype, std::size_t count,
                         const char* type, bool normalized = false) {
        json a = {{"bufferView", view},
                  {"byteOffset", offset},
                  {"componentType", ctype},
                  {"count", count},
                  {"type", type}};
        if (normalized) a["normalized"] = true;
        j["accessors"].push_back(a);
        return j["accessors"].size() - 1;
    }
    template <class T>
    std::size_t array(const std::vector<T>& v, int ctype, std::size_t count, const char* type,
                      bool normalized = false) {
        return accessor(view(v.data(), v.size() * sizeof(T)), 0, ctype, count, type, normalized);
    }
    void primitive(json p) { j["meshes"][0]["primitives"].push_back(std::move(p)); }
    std::vector<std::uint8_t> glb(bool through_draco) const {
        json out = j;
        if (through_draco)
            for (json& p : out["meshes"][0]["primitives"])
                p["extensions"]["EXT_meshpost_test_draco_path"] = json::object();
        const json buffers = {{{"byteLength", bin.size() + (4 - bin.size() % 4) % 4}}};
        out["buffers"] = buffers;
        return detail::build_glb(out.dump(), bin, true);
    }
};

// A wavy n x n grid whose vertices are split along the column x = 1/2 (a texture
// seam: same position, different u), with unit and non-unit normals, colours and
// texture coordinates; `extra` vertices no face uses.
struct Grid {
    std::vector<float> pos, nor, uv, col;
    std::vector<std::uint32_t> idx;
    std::size_t count = 0;
};
Grid seamed_grid(int n, int extra = 0) {
    Grid g;
    auto vertex = [&](int i, int j, float u) {
        const float x = static_cast<float>(i) / n, y = static_cast<float>(j) / n;
        g.pos.insert(g.pos.end(), {x, y, 0.1f * std::sin(3 * x) * std::cos(2 * y)});
        g.nor.insert(g.nor.end(), {0.1f * x, -0.2f * y, 1.0f + 2.5f * x});  // not unit length
        g.uv.insert(g.uv.end(), {u, 0.3f + 0.6f * y});
        g.col.insert(g.col.end(), {x, y, 0.5f, 1.0f});
        return static_cast<std::uint32_t>(g.count++);
    };
    std::vector<std::uint32_t> id((n + 1) * (n + 1)), seam((n + 1));
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            id[j * (n + 1) + i] = vertex(i, j, static_cast<float>(i) / n);
            if (2 * i == n) seam[j] = vertex(i, j, 1.0f);  // the seam copy
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            // Faces right of the seam use its copies.
            auto at = [&](int a, int b) {
                return (2 * a == n && i >= n / 2) ? seam[b] : id[b * (n + 1) + a];
            };
            const std::uint32_t v00 = at(i, j), v10 = at(i + 1, j), v01 = at(i, j + 1),
                                v11 = at(i + 1, j + 1);
            g.idx.insert(g.idx.end(), {v00, v10, v11, v00, v11, v01});
        }
    for (int e = 0; e < extra; ++e) vertex(n + 5 + e, n + 5, 0.0f);
    g.pos[0] = -0.0f;  // Draco's identity transform makes this +0.0
    g.pos[1] = -0.0f;
    return g;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

void expect_same_meshes(const Scene& direct, const Scene& draco) {
    ASSERT_EQ(direct.shapes.size(), draco.shapes.size());
    for (std::size_t s = 0; s < direct.shapes.size(); ++s) {
        SCOPED_TRACE("shape " + std::to_string(s));
        const Mesh& a = direct.shapes[s].mesh;
        const Mesh& b = draco.shapes[s].mesh;
        EXPECT_EQ(direct.shapes[s].material, draco.shapes[s].material);
        ASSERT_EQ(a.positions.size(), b.positions.size());
        EXPECT_EQ(0, std::memcmp(a.positions.data(), b.positions.data(),
                                 a.positions.size() * sizeof(Vec3f)));
        EXPECT_EQ(a.indices, b.indices);
        ASSERT_EQ(a.attributes.size(), b.attributes.size());
        for (std::size_t k = 0; k < a.attributes.size(); ++k) {
            SCOPED_TRACE(a.attributes[k].name);
            EXPECT_EQ(a.attributes[k].name, b.attributes[k].name);
            EXPECT_EQ(a.attributes[k].kind, b.attributes[k].kind);
            EXPECT_EQ(a.attributes[k].binding, b.attributes[k].binding);
            EXPECT_EQ(a.attributes[k].components, b.attributes[k].components);
            EXPECT_TRUE(same_bits(a.attributes[k].values, b.attributes[k].values));
            EXPECT_EQ(a.attributes[k].indices, b.attributes[k].indices);
        }
    }
    ASSERT_EQ(direct.nodes.size(), draco.nodes.size());
    for (std::size_t n = 0; n < direct.nodes.size(); ++n)
        EXPECT_EQ(direct.nodes[n].shapes, draco.nodes[n].shapes);
}

// How many primitives the direct path takes from the document.
std::size_t taken(const Doc& d) {
    json j = json::parse(d.j.dump());  // numbers as a file has them (unsigned)
    j["buffers"] = {{{"byteLength", d.bin.size()}}};
    std::vector<std::vector<std::uint8_t>> buffers{d.bin};
    Diagnostics diag;
    detail::ReadContext ctx;
    ctx.diagnostics = &diag;
    auto g = detail::take_plain_primitives(j, buffers, 1, ctx);
    EXPECT_TRUE(g) << g.error().to_string();
    return g ? g->meshes.size() : 0;
}

// Reads d both ways and compares; returns the direct path's scene.
Scene check_against_draco(const Doc& d, std::size_t expect_taken) {
    EXPECT_EQ(taken(d), expect_taken);
    auto direct = read_scene(d.glb(false), "direct.glb");
    auto draco = read_scene(d.glb(true), "draco.glb");
    EXPECT_TRUE(direct) << direct.error().to_string();
    EXPECT_TRUE(draco) << draco.error().to_string();
    if (!direct || !draco) return {};
    expect_same_meshes(direct->scene, draco->scene);
    return direct->scene;
}

}  // namespace

TEST(GltfDirect, FloatAttributesWithSeamsMatchDraco) {
    const Grid g = seamed_grid(8);
    Doc d;
    json attrs = {{"POSITION", d.array(g.pos, 5126, g.count, "VEC3")},
                  {"NORMAL", d.array(g.nor, 5126, g.count, "VEC3")},
                  {"TEXCOORD_0", d.array(g.uv, 5126, g.count, "VEC2")},
                  {"COLOR_0", d.array(g.col, 5126, g.count, "VEC4")}};
    d.primitive({{"attributes", attrs},
                 {"indices", d.array(g.idx, 5125, g.idx.size(), "SCALAR")},
                 {"material", 0}});
    const Scene s = check_against_draco(d, 1);
    ASSERT_EQ(s.shapes.size(), 1u);
    const Mesh& m = s.shapes[0].mesh;
    // Seam copies are welded for connectivity; texture coordinates stay per corner.
    EXPECT_EQ(m.vertex_count(), 81u);
    const AttributeChannel* uv = m.find(AttributeKind::TexCoord);
    ASSERT_NE(uv, nullptr);
    EXPECT_EQ(uv->binding, Binding::PerCorner);
    // v is flipped to Draco's convention, normals are unit length, -0.0 became +0.0.
    EXPECT_FLOAT_EQ(uv->value(uv->indices[0])[1], 1.0f - 0.3f);
    const AttributeChannel* nor = m.find(AttributeKind::Normal);
    ASSERT_NE(nor, nullptr);
    for (std::size_t v = 0; v < nor->value_count(); ++v) {
        const auto n = nor->value(v);
        EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-6);
    }
    EXPECT_EQ(std::bit_cast<std::uint32_t>(m.positions[0].x), 0u);
}

TEST(GltfDirect, InterleavedShortIndicesAndSecondTexCoordMatchDraco) {
    const Grid g = seamed_grid(6);
    Doc d;
    std::vector<float> inter;
    for (std::size_t v = 0; v < g.count; ++v) {
        inter.insert(inter.end(), g.pos.begin() + 3 * v, g.pos.begin() + 3 * v + 3);
        inter.insert(inter.end(), g.nor.begin() + 3 * v, g.nor.begin() + 3 * v + 3);
        inter.insert(inter.end(), g.uv.begin() + 2 * v, g.uv.begin() + 2 * v + 2);
    }
    const std::size_t view = d.view(inter.data(), inter.size() * 4, 32);
    const std::vector<std::uint16_t> idx(g.idx.begin(), g.idx.end());
    json attrs = {{"POSITION", d.accessor(view, 0, 5126, g.count, "VEC3")},
                  {"NORMAL", d.accessor(view, 12, 5126, g.count, "VEC3")},
                  {"TEXCOORD_1", d.accessor(view, 24, 5126, g.count, "VEC2")}};
    d.primitive({{"attributes", attrs}, {"indices", d.array(idx, 5123, idx.size(), "SCALAR")}});
    check_against_draco(d, 1);
}

TEST(GltfDirect, ByteIndicesImplicitIndicesAndUnusedVerticesMatchDraco) {
    const Grid g = seamed_grid(4, 3);  // 3 vertices no face uses
    Doc d;
    const std::vector<std::uint8_t> idx(g.idx.begin(), g.idx.end());
    const std::size_t pos = d.array(g.pos, 5126, g.count, "VEC3");
    d.primitive({{"attributes", {{"POSITION", pos}}},
                 {"indices", d.array(idx, 5121, idx.size(), "SCALAR")}});
    // Without indices: corners are the vertices in order, 3k+1 of them (one left over).
    Grid soup;
    for (const std::uint32_t v : g.idx) {
        soup.pos.insert(soup.pos.end(), g.pos.begin() + 3 * v, g.pos.begin() + 3 * v + 3);
        soup.uv.insert(soup.uv.end(), g.uv.begin() + 2 * v, g.uv.begin() + 2 * v + 2);
    }
    soup.pos.insert(soup.pos.end(), {9, 9, 9});
    soup.uv.insert(soup.uv.end(), {0, 0});
    const std::size_t n = soup.pos.size() / 3;
    d.primitive({{"attributes",
                  {{"POSITION", d.array(soup.pos, 5126, n, "VEC3")},
                   {"TEXCOORD_0", d.array(soup.uv, 5126, n, "VEC2")}}},
                 {"mode", 4},
                 {"material", 1}});
    const Scene s = check_against_draco(d, 2);
    ASSERT_EQ(s.shapes.size(), 2u);
    EXPECT_EQ(s.shapes[0].mesh.vertex_count(), 25u);  // the unused three are gone, as in Draco
    EXPECT_EQ(s.shapes[1].mesh.face_count(), g.idx.size() / 3);
}

TEST(GltfDirect, IntegerColoursSharedAccessorsAndFallbacksMatchDraco) {
    const Grid g = seamed_grid(6);
    // Draco 1.5.5 refuses a file whose primitives give COLOR_0 different
    // component types, so each colour type gets a file of its own.
    for (const int ctype : {5121, 5123}) {
        SCOPED_TRACE("componentType " + std::to_string(ctype));
        Doc d;
        std::vector<std::uint8_t> c8;
        std::vector<std::uint16_t> c16;
        for (std::size_t v = 0; v < g.count; ++v)
            for (int c = 0; c < 4; ++c) {
                c8.push_back(static_cast<std::uint8_t>(255 * g.col[4 * v + c]));
                c16.push_back(static_cast<std::uint16_t>(65535 * g.col[4 * v + c]));
            }
        const std::size_t colour = ctype == 5121 ? d.array(c8, 5121, g.count, "VEC4", true)
                                                 : d.array(c16, 5123, g.count, "VEC4", true);
        const std::size_t pos = d.array(g.pos, 5126, g.count, "VEC3");
        const std::size_t idx = d.array(g.idx, 5125, g.idx.size(), "SCALAR");
        // Two primitives with the same accessors and different materials: one Draco mesh.
        json a = {{"POSITION", pos}, {"COLOR_0", colour}};
        d.primitive({{"attributes", a}, {"indices", idx}, {"material", 0}});
        d.primitive({{"attributes", a}, {"indices", idx}, {"material", 1}});
        // Names Draco skips.
        json b = {{"POSITION", pos},
                  {"COLOR_0", colour},
                  {"COLOR_1", d.array(g.col, 5126, g.count, "VEC4")},
                  {"TEXCOORD_2", d.array(g.uv, 5126, g.count, "VEC2")}};
        d.primitive({{"attributes", b}, {"indices", idx}});
        // Tangents are left to Draco, in the same file.
        std::vector<float> tangents;
        for (std::size_t v = 0; v < g.count; ++v) tangents.insert(tangents.end(), {2, 0, 0, -1});
        json c = {{"POSITION", pos},
                  {"COLOR_0", colour},
                  {"TANGENT", d.array(tangents, 5126, g.count, "VEC4")}};
        d.primitive({{"attributes", c}, {"indices", idx}});
        const Scene s = check_against_draco(d, 2);
        ASSERT_EQ(s.shapes.size(), 4u);
        EXPECT_EQ(s.shapes[0].material, 0);
        EXPECT_EQ(s.shapes[1].material, 1);
        const AttributeChannel* col = s.shapes[0].mesh.find(AttributeKind::Color);
        ASSERT_NE(col, nullptr);
        EXPECT_EQ(col->components, 4);
        EXPECT_NEAR(col->value(0)[2], 0.5f, 0.01f);  // normalized to [0, 1]
        EXPECT_NE(s.shapes[3].mesh.find(AttributeKind::Tangent), nullptr);
        // The skipped names are reported, not dropped silently.
        auto r = read_scene(d.glb(false), "skipped.glb");
        ASSERT_TRUE(r) << r.error().to_string();
        EXPECT_TRUE(has_diagnostic(r->diagnostics, Diagnostic::Kind::Loss, "COLOR_1, TEXCOORD_2"));
    }
}

TEST(GltfDirect, PlaceholdersAreNotTakenForRealOneTriangleMeshes) {
    // A genuine one-triangle mesh read by Draco (it has a TANGENT) whose first
    // vertex is (0, y, z) must not be mistaken for a placeholder.
    Doc d;
    const std::vector<float> pos = {0, 5, 7, 1, 5, 7, 0, 6, 7};
    const std::vector<float> tan = {1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};
    d.primitive({{"attributes",
                  {{"POSITION", d.array(pos, 5126, 3, "VEC3")},
                   {"TANGENT", d.array(tan, 5126, 3, "VEC4")}}}});
    const Grid g = seamed_grid(2);
    d.primitive({{"attributes", {{"POSITION", d.array(g.pos, 5126, g.count, "VEC3")}}},
                 {"indices", d.array(g.idx, 5125, g.idx.size(), "SCALAR")}});
    const Scene s = check_against_draco(d, 1);
    ASSERT_EQ(s.shapes.size(), 2u);
    EXPECT_EQ(s.shapes[0].mesh.vertex_count(), 3u);
    EXPECT_FLOAT_EQ(s.shapes[0].mesh.positions[0].y, 5.0f);
}

TEST(GltfDirect, WhatDracoWouldNotReadIsNotReadEither) {
    const Grid g = seamed_grid(4);
    Doc d;
    const std::size_t pos = d.array(g.pos, 5126, g.count, "VEC3");
    const std::size_t idx = d.array(g.idx, 5125, g.idx.size(), "SCALAR");
    // "mode": 4 and no mode are the same primitive to tinygltf, and so one Draco mesh.
    d.primitive({{"attributes", {{"POSITION", pos}}}, {"indices", idx}, {"material", 0}});
    d.primitive(
        {{"attributes", {{"POSITION", pos}}}, {"indices", idx}, {"mode", 4}, {"material", 1}});
    // A MAT2 colour (column-padded, refused by Draco's decoder too) is left to Draco.
    const std::vector<std::uint8_t> mat2(8 * g.count, 200);
    d.primitive({{"attributes",
                  {{"POSITION", pos}, {"COLOR_0", d.array(mat2, 5121, g.count, "MAT2", true)}}},
                 {"indices", idx}});
    // A mesh no node uses is not read: Draco never decodes it.
    d.j["meshes"].push_back(
        {{"name", "unused"}, {"primitives", {{{"attributes", {{"POSITION", pos}}}}}}});
    EXPECT_EQ(taken(d), 1u);
}

TEST(GltfDirect, VertexLimitCountsWeldedVerticesAsDracosPathDoes) {
    // Unindexed, flat: 3 glTF vertices a face, a quarter as many distinct positions.
    const Grid g = seamed_grid(8);
    Grid soup;
    for (const std::uint32_t v : g.idx)
        soup.pos.insert(soup.pos.end(), g.pos.begin() + 3 * v, g.pos.begin() + 3 * v + 3);
    Doc d;
    const std::size_t n = soup.pos.size() / 3;
    d.primitive({{"attributes", {{"POSITION", d.array(soup.pos, 5126, n, "VEC3")}}}});
    EXPECT_EQ(taken(d), 1u);
    ReadOptions ro;
    ro.limits.max_vertices = 100;  // 81 distinct positions, 384 glTF vertices
    auto direct = read_scene(d.glb(false), "direct.glb", ro);
    auto draco = read_scene(d.glb(true), "draco.glb", ro);
    ASSERT_TRUE(draco) << draco.error().to_string();
    ASSERT_TRUE(direct) << direct.error().to_string();
    expect_same_meshes(direct->scene, draco->scene);
    ro.limits.max_vertices = 80;
    auto over = read_scene(d.glb(false), "over.glb", ro);
    ASSERT_FALSE(over);
    EXPECT_EQ(over.error().code, ErrorCode::LimitExceeded);
}

// ---------------------------------------------------------------------------
// The writer's side: meshes of float positions, normals, colours and texture
// coordinates get their accessors from fill_placeholders, not GltfEncoder. The
// oracle is the same scene with one more per-vertex channel (_FORCE, which
// GltfEncoder must write itself), whose shapes go all through GltfEncoder; read
// back, the two files must give the same meshes but for that channel.

namespace {

// A `rings` x `segments` sphere with a colour, a second per-corner texture set
// and everything uv_sphere has (a per-corner TEXCOORD_0 with a seam).
Mesh rich_sphere(int rings, int segments, int colour_components) {
    Mesh m = uv_sphere(rings, segments);
    AttributeChannel col{"COLOR_0",
                         AttributeKind::Color,
                         Binding::PerVertex,
                         static_cast<std::uint8_t>(colour_components),
                         {},
                         {}};
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
        for (int c = 0; c < colour_components; ++c)
            col.values.push_back(static_cast<float>((v * 7 + c * 3) % 11) / 10.0f);
    m.attributes.push_back(col);
    AttributeChannel uv1{"TEXCOORD_1", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    // By vertex, except the corners of the first face: three more glTF vertices.
    const auto n = static_cast<std::uint32_t>(m.vertex_count());
    for (std::uint32_t v = 0; v < n; ++v)
        uv1.values.insert(uv1.values.end(), {static_cast<float>(v % 5) / 4.0f, 0.25f});
    for (std::uint32_t k = 0; k < 3; ++k) uv1.values.insert(uv1.values.end(), {0.9f, 0.1f * k});
    for (std::size_t k = 0; k < m.indices.size(); ++k)
        uv1.indices.push_back(k < 3 ? n + static_cast<std::uint32_t>(k) : m.indices[k]);
    m.attributes.push_back(uv1);
    return m;
}

Scene scene_of(std::vector<Mesh> meshes, bool force_draco) {
    Scene s;
    Material m0;
    m0.name = "a";
    Material m1;
    m1.name = "b";
    m1.double_sided = true;
    s.materials = {m0, m1};
    Node root;
    root.name = "root";
    for (std::size_t i = 0; i < meshes.size(); ++i) {
        Shape sh;
        sh.name = "shape" + std::to_string(i);
        sh.mesh = std::move(meshes[i]);
        sh.material = static_cast<int>(i % 2);
        if (force_draco) {
            AttributeChannel f{"_FORCE", AttributeKind::Generic, Binding::PerVertex, 1, {}, {}};
            f.values.assign(sh.mesh.vertex_count(), 0.5f);
            sh.mesh.attributes.push_back(f);
        }
        s.shapes.push_back(std::move(sh));
        root.shapes.push_back(static_cast<std::uint32_t>(i));
    }
    Node twin;  // the same shapes again, elsewhere: GltfEncoder writes them once
    twin.name = "twin";
    twin.shapes = root.shapes;
    twin.transform.translation = {5, 0, 0};
    s.nodes = {root, twin};
    s.roots = {0, 1};
    return s;
}

std::size_t pa_count(const json& j, const json& prim) {
    return j["accessors"][prim["attributes"]["POSITION"].get<std::size_t>()]["count"];
}

void drop_channel(Scene& s, const std::string& name) {
    for (Shape& sh : s.shapes)
        std::erase_if(sh.mesh.attributes,
                      [&](const AttributeChannel& c) { return c.name == name; });
}

}  // namespace

TEST(GltfDirectWrite, AccessorsMatchGltfEncodersAndPassTheValidator) {
    // 98 vertices (byte indices), 1.2k (short) and 70k (int): GltfEncoder's rule.
    // One colour type for all: Draco 1.5.5 cannot read back the oracle's file if
    // its primitives' COLOR_0 types differ.
    std::vector<Mesh> meshes = {rich_sphere(8, 12, 4), rich_sphere(20, 60, 4),
                                rich_sphere(200, 350, 4)};
    for (const Format format : {Format::Glb, Format::Gltf}) {
        SCOPED_TRACE(format == Format::Glb ? "glb" : "gltf");
        WriteOptions wo;
        wo.format = format;
        const TempDir dir;
        const fs::path direct_file = dir.path / (format == Format::Glb ? "d.glb" : "d.gltf");
        const fs::path draco_file = dir.path / (format == Format::Glb ? "e.glb" : "e.gltf");
        ASSERT_TRUE(write_scene(scene_of(meshes, false), direct_file, wo));
        ASSERT_TRUE(write_scene(scene_of(meshes, true), draco_file, wo));
        auto direct = read_scene(direct_file);
        auto draco = read_scene(draco_file);
        ASSERT_TRUE(direct) << direct.error().to_string();
        ASSERT_TRUE(draco) << draco.error().to_string();
        drop_channel(draco->scene, "_FORCE");
        expect_same_meshes(direct->scene, draco->scene);
        ASSERT_EQ(direct->scene.shapes.size(), 3u);
        EXPECT_EQ(direct->scene.shapes[2].mesh.vertex_count(), meshes[2].vertex_count());

        // The file itself: index types by GltfEncoder's rule, min/max of POSITION
        // equal to its data.
        const std::vector<std::uint8_t> bytes = read_bytes(direct_file);
        json j;
        std::vector<std::uint8_t> bin;
        if (format == Format::Glb) {
            const detail::ReadContext ctx;
            auto parts = detail::parse_glb(bytes, ctx);
            ASSERT_TRUE(parts);
            j = json::parse(parts->json);
            bin.assign(parts->bin.begin(), parts->bin.end());
        } else {
            j = json::parse(std::string(bytes.begin(), bytes.end()));
            bin = read_bytes(dir.path / "d.bin");
        }
        const json& prims = j["meshes"][0]["primitives"];
        ASSERT_EQ(prims.size(), 3u);
        const int want[3] = {5121, 5123, 5125};
        for (std::size_t p = 0; p < 3; ++p) {
            const json& ia = j["accessors"][prims[p]["indices"].get<std::size_t>()];
            EXPECT_EQ(ia["componentType"].get<int>(), want[p])
                << pa_count(j, prims[p]) << " glTF vertices";
            EXPECT_EQ(ia["count"].get<std::size_t>(), 3 * meshes[p].face_count());
            const json& pa = j["accessors"][prims[p]["attributes"]["POSITION"].get<std::size_t>()];
            const json& pv = j["bufferViews"][pa["bufferView"].get<std::size_t>()];
            const std::size_t n = pa["count"].get<std::size_t>();
            ASSERT_LE(pv["byteOffset"].get<std::size_t>() + 12 * n, bin.size());
            std::vector<float> xyz(3 * n);
            std::memcpy(xyz.data(), bin.data() + pv["byteOffset"].get<std::size_t>(), 12 * n);
            for (int c = 0; c < 3; ++c) {
                float lo = xyz[c], hi = xyz[c];
                for (std::size_t v = 1; v < n; ++v) {
                    lo = std::min(lo, xyz[3 * v + c]);
                    hi = std::max(hi, xyz[3 * v + c]);
                }
                EXPECT_EQ(pa["min"][c].get<float>(), lo);
                EXPECT_EQ(pa["max"][c].get<float>(), hi);
            }
        }
        if (const std::string why = node_tools_missing("gltf-validator"); !why.empty()) {
            ADD_FAILURE() << why;
            continue;
        }
        const auto r = run_node("validate-gltf.mjs", quote(direct_file));
        ASSERT_EQ(r.status, 0) << r.out;
        const json summary = json::parse(r.out);
        EXPECT_EQ(summary["errors"].get<int>(), 0) << r.out;
        EXPECT_EQ(summary["warnings"].get<int>(), 0) << r.out;
    }
}

TEST(GltfDirectWrite, OutputIsTheSameFromRunToRun) {
    // Each run draws a new placeholder mark; none of it may reach the file.
    const Scene s = scene_of({rich_sphere(8, 12, 4), rich_sphere(20, 60, 4)}, false);
    WriteOptions wo;
    wo.format = Format::Glb;
    Diagnostics d1, d2;
    auto a = encode_scene(s, wo, d1);
    auto b = encode_scene(s, wo, d2);
    ASSERT_TRUE(a) << a.error().to_string();
    ASSERT_TRUE(b) << b.error().to_string();
    EXPECT_TRUE(*a == *b);
}
