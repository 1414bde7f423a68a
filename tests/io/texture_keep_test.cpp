// SPDX-License-Identifier: Apache-2.0
// Issue #7: refining a textured glTF sample keeps its texture mapping. Every
// output triangle's texture coordinates must come from one input face: an old
// corner keeps that face's UV, a new corner has the midpoint of two of its UVs
// (linear mode, on that face's side of any seam). The output passes the Khronos
// validator and keeps the materials and textures.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "corner_values.h"
#include "io_helpers.h"
#include "meshpost/meshpost.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

bool same(std::span<const float> a, std::span<const float> b) {
    return a[0] == b[0] && a[1] == b[1];
}

// Whether output face g is, in UV, a child of input face f.
bool uv_child_of(const Mesh& in, const AttributeChannel& uin, std::size_t f, const Mesh& out,
                 const AttributeChannel& uout, std::size_t g) {
    for (int j = 0; j < 3; ++j) {
        const std::size_t oc = 3 * g + j;
        const std::uint32_t v = out.indices[oc];
        const auto uv = corner_value(out, uout, oc);
        bool ok = false;
        for (int k = 0; k < 3 && !ok; ++k) {
            if (v < in.vertex_count()) {
                ok = in.indices[3 * f + k] == v && same(uv, corner_value(in, uin, 3 * f + k));
            } else {
                const auto a = corner_value(in, uin, 3 * f + k);
                const auto b = corner_value(in, uin, 3 * f + (k + 1) % 3);
                const float mid[2] = {0.5f * (a[0] + b[0]), 0.5f * (a[1] + b[1])};
                ok = same(uv, mid);
            }
        }
        if (!ok) return false;
    }
    return true;
}

void check_texture_kept(const fs::path& file, std::size_t expect_textured_shapes) {
    SCOPED_TRACE(file.string());
    auto read = read_scene(file);
    ASSERT_TRUE(read) << read.error().to_string();
    const Scene& in = read->scene;
    ASSERT_FALSE(in.textures.empty());
    RefineOptions o;
    o.levels = 1;
    // Linear texture coordinates: each child face's UVs are then an interpolation
    // inside its parent's, which is what this checks (the default butterfly rule
    // moves them with the surface point, off the parent's UV triangle's plane).
    o.attribute_interpolation = AttributeInterpolation::Linear;
    auto refined = refine(in, o);
    ASSERT_TRUE(refined) << refined.error().to_string();
    const Scene& out = refined->scene;
    ASSERT_EQ(out.shapes.size(), in.shapes.size());
    EXPECT_EQ(out.materials.size(), in.materials.size());
    EXPECT_EQ(out.textures.size(), in.textures.size());

    std::size_t textured = 0, split = 0;
    for (std::size_t s = 0; s < in.shapes.size(); ++s) {
        const Mesh& mi = in.shapes[s].mesh;
        const Mesh& mo = out.shapes[s].mesh;
        EXPECT_EQ(out.shapes[s].material, in.shapes[s].material);
        const AttributeChannel* ui = mi.find(AttributeKind::TexCoord);
        if (!ui) continue;
        ++textured;
        const AttributeChannel* uo = mo.find(AttributeKind::TexCoord);
        ASSERT_NE(uo, nullptr) << "shape " << s << " lost its texture coordinates";
        ASSERT_GE(mo.vertex_count(), mi.vertex_count());
        split += mo.face_count() > mi.face_count();
        for (std::size_t v = 0; v < mi.vertex_count(); ++v)
            ASSERT_EQ(mo.positions[v], mi.positions[v]) << "old vertex " << v << " moved";
        // Candidate parents of an output face: input faces at the old vertices that
        // share an output face with any of its vertices.
        std::vector<std::vector<std::uint32_t>> faces_at(mi.vertex_count());
        for (std::size_t c = 0; c < mi.indices.size(); ++c)
            faces_at[mi.indices[c]].push_back(std::uint32_t(c / 3));
        std::vector<std::vector<std::uint32_t>> old_near(mo.vertex_count());
        for (std::size_t g = 0; g < mo.face_count(); ++g)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) {
                    const std::uint32_t w = mo.indices[3 * g + k];
                    if (w < mi.vertex_count()) old_near[mo.indices[3 * g + j]].push_back(w);
                }
        std::size_t orphans = 0;
        for (std::size_t g = 0; g < mo.face_count(); ++g) {
            std::set<std::uint32_t> candidates;
            for (int j = 0; j < 3; ++j)
                for (const std::uint32_t w : old_near[mo.indices[3 * g + j]])
                    candidates.insert(faces_at[w].begin(), faces_at[w].end());
            bool found = false;
            for (const std::uint32_t f : candidates) {
                found = uv_child_of(mi, *ui, f, mo, *uo, g);
                if (found) break;
            }
            if (!found && orphans++ < 3)
                ADD_FAILURE() << "shape " << s << " face " << g
                              << ": its UVs are no interpolation within one input face";
        }
        EXPECT_EQ(orphans, 0u) << "shape " << s;
    }
    EXPECT_EQ(textured, expect_textured_shapes);
    EXPECT_GT(split, 0u) << "nothing was refined: the test shows nothing";

    if (const std::string missing = node_tools_missing("gltf-validator"); !missing.empty())
        GTEST_SKIP() << missing;
    const TempDir tmp;
    const fs::path glb = tmp.path / "refined.glb";
    auto w = write_scene(out, glb);
    ASSERT_TRUE(w) << w.error().to_string();
    const auto v = run_node("validate-gltf.mjs", quote(glb));
    EXPECT_EQ(v.status, 0) << v.out;
    EXPECT_NE(v.out.find("\"errors\":0,"), std::string::npos) << v.out;
    auto back = read_scene(glb);
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->scene.materials.size(), in.materials.size());
    EXPECT_EQ(back->scene.textures.size(), in.textures.size());
    std::size_t back_textured = 0;
    for (const Shape& sh : back->scene.shapes)
        back_textured += sh.mesh.find(AttributeKind::TexCoord) != nullptr;
    EXPECT_EQ(back_textured, expect_textured_shapes);
}

}  // namespace

TEST(TextureKeep, DuckRefinedKeepsItsTextureMapping) {
    const fs::path p = kModels / "glTF-Sample-Assets/Duck/glTF-Draco/Duck.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    check_texture_kept(p, 1);
}

TEST(TextureKeep, CesiumMilkTruckRefinedKeepsItsTextureMapping) {
    const fs::path p =
        kModels / "glTF-Sample-Assets/CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf";
    MESHPOST_SKIP_WITHOUT(p);
    check_texture_kept(p, 4);
}
