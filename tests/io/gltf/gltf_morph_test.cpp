// SPDX-License-Identifier: Apache-2.0
// glTF morph targets through refinement (issue #21 item 2): a target's deltas are an
// AttributeKind::MorphDelta channel that the refiner gives the positions' butterfly
// stencil weights, on the position connectivity, under every rule set.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "io/gltf/gltf_test_helpers.h"
#include "io_helpers.h"
#include "meshpost/refine.h"

using namespace meshpost;
using namespace meshpost::test;
using namespace meshpost::test::gltf;
using json = nlohmann::json;

namespace {

// A coarse UV sphere (valence-4..6 vertices and two high-valence poles: regular and
// irregular stencils), squashed so that its curvature varies.
Mesh bumpy_solid() {
    Mesh m = uv_sphere(6, 8, 1.0f);
    for (Vec3f& p : m.positions) p.z *= 0.6f;
    return m;
}

AttributeChannel delta(const std::string& name, std::vector<float> values) {
    AttributeChannel ch;
    ch.name = name;
    ch.kind = AttributeKind::MorphDelta;
    ch.binding = Binding::PerVertex;
    ch.components = 3;
    ch.values = std::move(values);
    return ch;
}

const AttributeChannel* find(const Mesh& m, const std::string& name) {
    for (const AttributeChannel& a : m.attributes)
        if (a.name == name) return &a;
    return nullptr;
}

std::vector<RefineOptions> rule_sets() {
    std::vector<RefineOptions> out;
    RefineOptions adaptive;
    adaptive.levels = 3;
    out.push_back(adaptive);
    RefineOptions uniform;
    uniform.uniform = true;
    uniform.levels = 2;
    out.push_back(uniform);
    RefineOptions paper = RefineOptions::paper();  // linear attributes, but not deltas
    paper.levels = 3;
    out.push_back(paper);
    return out;
}

}  // namespace

// Stencil weights sum to 1: a constant delta d is exactly d at every vertex, new or old.
TEST(GltfMorph, ConstantDeltaStaysExact) {
    const float d[3] = {0.25f, -1.5f, 0.125f};
    for (const RefineOptions& o : rule_sets()) {
        Mesh m = bumpy_solid();
        std::vector<float> v;
        for (std::size_t i = 0; i < m.vertex_count(); ++i) v.insert(v.end(), {d[0], d[1], d[2]});
        m.attributes.push_back(delta("TARGET_0_POSITION", v));
        auto r = refine(m, o);
        ASSERT_TRUE(r) << r.error().to_string();
        ASSERT_GT(r->mesh.vertex_count(), m.vertex_count());
        const AttributeChannel* ch = find(r->mesh, "TARGET_0_POSITION");
        ASSERT_NE(ch, nullptr);
        EXPECT_EQ(ch->kind, AttributeKind::MorphDelta);
        ASSERT_EQ(ch->binding, Binding::PerVertex);
        ASSERT_EQ(ch->value_count(), r->mesh.vertex_count());
        for (std::size_t i = 0; i < ch->value_count(); ++i)
            for (int k = 0; k < 3; ++k) ASSERT_EQ(ch->values[3 * i + k], d[k]) << "vertex " << i;
    }
}

// Same stencil as the positions: a target k * (p - c) scales the solid about c, which
// keeps every angle (so the same edges are split), and the refined deltas are then
// k * (refined p - c) at every vertex, up to float rounding.
TEST(GltfMorph, ScalingTargetFollowsThePositionStencil) {
    const float k = 0.5f;
    const float c[3] = {0.1f, 0.2f, -0.05f};
    for (const RefineOptions& o : rule_sets()) {
        Mesh m = bumpy_solid();
        std::vector<float> v;
        for (const Vec3f& p : m.positions)
            v.insert(v.end(), {k * (p.x - c[0]), k * (p.y - c[1]), k * (p.z - c[2])});
        m.attributes.push_back(delta("TARGET_1_POSITION", v));
        auto r = refine(m, o);
        ASSERT_TRUE(r) << r.error().to_string();
        const AttributeChannel* ch = find(r->mesh, "TARGET_1_POSITION");
        ASSERT_NE(ch, nullptr);
        ASSERT_EQ(ch->value_count(), r->mesh.vertex_count());
        std::size_t new_vertices = 0;
        for (std::size_t i = 0; i < r->mesh.vertex_count(); ++i) {
            const Vec3f& p = r->mesh.positions[i];
            const float want[3] = {k * (p.x - c[0]), k * (p.y - c[1]), k * (p.z - c[2])};
            for (int a = 0; a < 3; ++a)
                ASSERT_NEAR(ch->values[3 * i + a], want[a], 1e-5f) << "vertex " << i;
            if (i >= m.vertex_count()) ++new_vertices;
        }
        EXPECT_GT(new_vertices, 0u);
    }
}

// MorphPrimitivesTest (glTF-Draco): each primitive's POSITION target comes through the
// Draco-compressed input as a MorphDelta channel, is refined, and is written back as
// the target of the refined primitive with the mesh's weights; the output validates
// and reads back with its targets (a plain glTF input now).
TEST(GltfMorph, MorphPrimitivesTestKeepsItsTargetsThroughRefinement) {
    const fs::path in =
        kModels / "glTF-Sample-Assets/MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf";
    MESHPOST_SKIP_WITHOUT(in);
    auto d = read_scene(in);
    ASSERT_TRUE(d) << d.error().to_string();
    EXPECT_FALSE(has_diagnostic(d->diagnostics, Diagnostic::Kind::Loss, "morph"));
    ASSERT_EQ(d->scene.shapes.size(), 2u);
    for (const Shape& s : d->scene.shapes) {
        const AttributeChannel* t = s.mesh.find(std::string_view("TARGET_0_POSITION"));
        ASSERT_NE(t, nullptr);
        EXPECT_EQ(t->kind, AttributeKind::MorphDelta);
        ASSERT_EQ(t->value_count(), s.mesh.vertex_count());
        // The sample's targets move vertices along +y only, some of them.
        bool moved = false;
        for (std::size_t v = 0; v < t->value_count(); ++v) {
            EXPECT_EQ(t->values[3 * v], 0.0f);
            EXPECT_EQ(t->values[3 * v + 2], 0.0f);
            moved = moved || t->values[3 * v + 1] > 0.0f;
        }
        EXPECT_TRUE(moved);
    }
    RefineOptions ro;
    ro.levels = 2;
    auto r = refine(d->scene, ro);
    ASSERT_TRUE(r) << r.error().to_string();
    const TempDir tmp;
    const fs::path glb = tmp.path / "morph.glb";
    auto w = write_scene(r->scene, glb, WriteOptions{});
    ASSERT_TRUE(w) << w.error().to_string();
    EXPECT_FALSE(has_diagnostic(*w, Diagnostic::Kind::Loss, "morph"));
    const json j = document_json(read_bytes(glb));
    ASSERT_EQ(j["meshes"].size(), 1u);
    EXPECT_EQ(j["meshes"][0]["weights"], json::array({0.5}));
    std::size_t refined_vertices = 0;
    for (const json& p : j["meshes"][0]["primitives"]) {
        ASSERT_TRUE(p.contains("targets")) << p.dump();
        ASSERT_EQ(p["targets"].size(), 1u);
        EXPECT_FALSE(p["attributes"].contains("_TARGET_0_POSITION"));
        const json& a = j["accessors"][p["targets"][0]["POSITION"].get<std::size_t>()];
        EXPECT_EQ(a["count"],
                  j["accessors"][p["attributes"]["POSITION"].get<std::size_t>()]["count"]);
        ASSERT_TRUE(a.contains("min") && a.contains("max")) << a.dump();
        // Zero x and z deltas stay exactly zero (weights times 0), y stays >= 0 here.
        EXPECT_EQ(a["min"][0], 0.0);
        EXPECT_EQ(a["max"][0], 0.0);
        EXPECT_EQ(a["min"][2], 0.0);
        EXPECT_EQ(a["max"][2], 0.0);
        EXPECT_GT(a["max"][1].get<double>(), 0.0);
        refined_vertices += a["count"].get<std::size_t>();
    }
    EXPECT_GT(refined_vertices, 21u + 9u);
    if (node_tools_missing("gltf-validator").empty()) {
        const auto v = run_node("validate-gltf.mjs", quote(glb));
        const json vj = json::parse(v.out);
        EXPECT_EQ(vj["errors"], 0) << v.out;
        EXPECT_EQ(vj["warnings"], 0) << v.out;
    }
    auto back = read_scene(glb);
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_FALSE(has_diagnostic(back->diagnostics, Diagnostic::Kind::Loss, "morph"));
    for (const Shape& s : back->scene.shapes) {
        const AttributeChannel* t = s.mesh.find(std::string_view("TARGET_0_POSITION"));
        ASSERT_NE(t, nullptr) << "targets lost reading the output back";
        EXPECT_EQ(t->kind, AttributeKind::MorphDelta);
    }
    // --draco output: not written yet, and said so.
    const fs::path dglb = tmp.path / "morph_draco.glb";
    WriteOptions dw;
    dw.draco = true;
    auto wd = write_scene(r->scene, dglb, dw);
    ASSERT_TRUE(wd) << wd.error().to_string();
    EXPECT_TRUE(has_diagnostic(*wd, Diagnostic::Kind::Loss, "morph targets"));
}
