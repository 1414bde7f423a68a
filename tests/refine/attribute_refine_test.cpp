// SPDX-License-Identifier: Apache-2.0
// Issue #7: butterfly-weighted texture coordinates and colours inside a chart,
// linear at seams; tangents regenerated from the refined geometry.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <map>
#include <random>
#include <string>

#include "corner_values.h"
#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/refine.h"
#include "refine/connectivity.h"
#include "refine/stencil.h"

using namespace meshpost;
using namespace meshpost::test;

namespace {

// grid(n) with interior vertices moved within the plane: a mesh on which the
// butterfly point of an edge is not its midpoint.
Mesh jittered_grid(int n, unsigned seed = 3) {
    Mesh m = grid(n);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> d(-0.2f / n, 0.2f / n);
    for (Vec3f& p : m.positions)
        if (p.x > 0 && p.x < 1 && p.y > 0 && p.y < 1) p.x += d(rng), p.y += d(rng);
    return m;
}

AttributeChannel per_vertex(const char* name, AttributeKind kind, std::uint8_t components) {
    return AttributeChannel{name, kind, Binding::PerVertex, components, {}, {}};
}

// A per-corner copy of a per-vertex channel (one value per vertex, no seam).
AttributeChannel as_per_corner(const Mesh& m, AttributeChannel ch) {
    ch.binding = Binding::PerCorner;
    ch.indices = m.indices;
    return ch;
}

RefineOptions uniform_levels(int levels, AttributeInterpolation interp) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = true;
    o.attribute_interpolation = interp;
    return o;
}

}  // namespace

// The stencil terms are the position rule itself: on every edge of every shape,
// with and without tension, w != 0 and crease cuts, sum(w_i p_i) = edge_point.
TEST(EdgeStencil, TermsReproduceTheEdgePoint) {
    const std::vector<std::pair<const char*, Mesh>> shapes = {
        {"tetrahedron", tetrahedron()}, {"icosphere2", icosphere(2)},
        {"torus", torus(12, 8)},        {"cube", cube()},
        {"bipyramid7", bipyramid(7)},   {"bipyramid4", bipyramid(4)},
        {"bumpy", bumpy_sphere(2, 7)},  {"open_cylinder", open_cylinder(12, 4)},
        {"grid", jittered_grid(6)},     {"folded_grid", folded_grid(8)},
    };
    std::vector<std::pair<const char*, RefineOptions>> settings;
    settings.emplace_back("plain", RefineOptions{});
    settings.back().second.tension = Tension::off();
    settings.emplace_back("tension", RefineOptions{});
    settings.emplace_back("sharp", RefineOptions{});
    settings.back().second.tension = Tension::sharp();
    settings.emplace_back("w", RefineOptions{});
    settings.back().second.w = -1.0 / 48;
    settings.back().second.tension = Tension::off();
    settings.emplace_back("creases", RefineOptions{});
    settings.back().second.keep_creases = true;
    settings.back().second.crease_angle = 0.5f;
    // The feature rules (default; their crease cuts, corners and offset bound).
    settings.emplace_back("features", RefineOptions{});
    settings.back().second.feature_angle = 0.5f;
    std::size_t checked = 0, tension_edges = 0;
    for (const auto& [name, m] : shapes)
        for (const auto& setting : settings) {
            // Not a structured binding: the crease lambda captures the options
            // (clang 14, which clang-tidy runs on, rejects capturing a binding).
            const auto& sname = setting.first;
            const RefineOptions& o = setting.second;
            SCOPED_TRACE(std::string(name) + " / " + sname);
            std::vector<detail::D3> fn(m.face_count());
            for (std::size_t f = 0; f < m.face_count(); ++f) {
                const auto n = face_normal(m, f);
                const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                fn[f] = l > 0 ? detail::D3{n[0] / l, n[1] / l, n[2] / l} : detail::D3{};
            }
            const bool features = std::string(sname) == "features";
            detail::CreaseTest crease;
            if (o.keep_creases || features)
                crease = [&](std::uint32_t h, std::uint32_t t) {
                    const detail::D3 a = fn[h / 3], b = fn[t / 3];
                    const float angle = features ? o.feature_angle : o.crease_angle;
                    return a.x * b.x + a.y * b.y + a.z * b.z < std::cos(double(angle));
                };
            const detail::Connectivity c = detail::build_connectivity(m, crease);
            const detail::StencilEvaluator eval(m, c, o, fn, features);
            std::vector<detail::StencilTerm> terms;
            for (std::uint32_t e = 0; e < c.edge_count; ++e) {
                detail::StencilRule rule;
                bool tension = false;
                const detail::D3 q = eval.edge_point(e, rule, tension);
                tension_edges += tension;
                terms.clear();
                eval.edge_stencil(e, terms);
                detail::D3 s;
                double sum = 0;
                for (const auto& t : terms) {
                    ASSERT_LT(t.vertex, m.vertex_count());
                    const Vec3f& p = m.positions[t.vertex];
                    s.x += t.weight * p.x;
                    s.y += t.weight * p.y;
                    s.z += t.weight * p.z;
                    sum += t.weight;
                }
                EXPECT_NEAR(sum, 1.0, 1e-12) << "edge " << e;
                EXPECT_NEAR(s.x, q.x, 1e-12) << "edge " << e;
                EXPECT_NEAR(s.y, q.y, 1e-12) << "edge " << e;
                EXPECT_NEAR(s.z, q.z, 1e-12) << "edge " << e;
                ++checked;
            }
        }
    EXPECT_GT(checked, 1000u);
    EXPECT_GT(tension_edges, 0u) << "no edge exercised the tension weights";
}

// On a seam-free mesh whose UV field is a copy of two position coordinates, the
// butterfly UV of every new vertex is those coordinates of its position: the
// position's stencil, tension included. Linear mode gives the edge midpoint.
TEST(AttributeButterfly, SeamFreeUvFollowsThePositionStencil) {
    struct Case {
        const char* name;
        Mesh mesh;
        RefineOptions options;
    };
    std::vector<Case> cases;
    cases.push_back(
        {"planar grid", jittered_grid(8), uniform_levels(2, AttributeInterpolation::Butterfly)});
    cases.push_back({"bumpy sphere, adaptive with tension", bumpy_sphere(2, 11), RefineOptions{}});
    cases.back().options.attribute_interpolation = AttributeInterpolation::Butterfly;
    for (const Case& k : cases)
        for (const bool corner : {false, true}) {
            SCOPED_TRACE(std::string(k.name) + (corner ? ", per corner" : ", per vertex"));
            Mesh m = k.mesh;
            AttributeChannel uv = per_vertex("TEXCOORD_0", AttributeKind::TexCoord, 2);
            for (const Vec3f& p : m.positions) uv.values.insert(uv.values.end(), {p.x, p.z});
            m.attributes.push_back(corner ? as_per_corner(m, uv) : uv);
            auto r = refine(m, k.options);
            ASSERT_TRUE(r) << r.error().to_string();
            const Mesh& out = r->mesh;
            ASSERT_GT(out.vertex_count(), m.vertex_count());
            const AttributeChannel& ch = *out.find(AttributeKind::TexCoord);
            double worst = 0;
            for (std::size_t c = 0; c < out.indices.size(); ++c) {
                const Vec3f& p = out.positions[out.indices[c]];
                const auto v = corner_value(out, ch, c);
                worst =
                    std::max({worst, std::fabs(double(v[0]) - p.x), std::fabs(double(v[1]) - p.z)});
            }
            EXPECT_LT(worst, 1e-5);

            RefineOptions linear = k.options;
            linear.attribute_interpolation = AttributeInterpolation::Linear;
            auto l = refine(m, linear);
            ASSERT_TRUE(l);
            ASSERT_EQ(l->mesh.positions, out.positions);
            const AttributeChannel& lch = *l->mesh.find(AttributeKind::TexCoord);
            double differs = 0;
            for (std::size_t c = 0; c < out.indices.size(); ++c) {
                const Vec3f& p = out.positions[out.indices[c]];
                differs =
                    std::max(differs, std::fabs(double(corner_value(l->mesh, lch, c)[0]) - p.x));
            }
            EXPECT_GT(differs, 1e-3)
                << "linear UVs equal the butterfly ones: the test shows nothing";
        }
}

// A per-corner UV seam along x = 0.5 (the right half is shifted by +0.25 in u):
// edges that touch the seam column get the linear per-side values, two per new
// vertex; all other new values are the chart's affine map of the new position.
TEST(AttributeButterfly, SeamsFallBackToLinearPerSide) {
    constexpr int kN = 8;
    Mesh m = jittered_grid(kN, 5);
    for (Vec3f& p : m.positions)
        if (std::fabs(p.x - 0.5f) < 0.3f / kN) p.x = 0.5f;  // a straight seam column
    auto on_seam = [&](std::uint32_t v) { return m.positions[v].x == 0.5f; };
    auto chart_of = [&](std::size_t f) {
        float cx = 0;
        for (int k = 0; k < 3; ++k) cx += m.positions[m.indices[3 * f + k]].x / 3;
        return cx > 0.5f ? 1 : 0;
    };
    auto uv_map = [](const Vec3f& p, int chart) {
        return std::array<float, 2>{0.5f * p.x + 0.25f * float(chart), 0.75f * p.y};
    };
    AttributeChannel uv{"TEXCOORD_0", AttributeKind::TexCoord, Binding::PerCorner, 2, {}, {}};
    std::map<std::pair<std::uint32_t, int>, std::uint32_t> slot;
    for (std::size_t f = 0; f < m.face_count(); ++f)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = m.indices[3 * f + k];
            const auto [it, fresh] =
                slot.try_emplace({v, chart_of(f)}, std::uint32_t(uv.value_count()));
            if (fresh) {
                const auto t = uv_map(m.positions[v], chart_of(f));
                uv.values.insert(uv.values.end(), t.begin(), t.end());
            }
            uv.indices.push_back(it->second);
        }
    m.attributes.push_back(uv);
    auto r = refine(m, uniform_levels(1, AttributeInterpolation::Butterfly));
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->mesh;
    ASSERT_EQ(out.face_count(), 4 * m.face_count());
    const AttributeChannel& ch = *out.find(AttributeKind::TexCoord);
    // Uniform 1→4: children of face f are 4f..4f+3 with corners (0,3,5) (3,1,4)
    // (5,4,2) (3,4,5); code 3+k is the new vertex on the face's half-edge k.
    constexpr int kChild[4][3] = {{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}};
    std::size_t linear_sides = 0, butterfly_sides = 0;
    std::map<std::uint32_t, std::vector<float>> seam_u;  // new vertices on the seam
    for (std::size_t f = 0; f < m.face_count(); ++f)
        for (int child = 0; child < 4; ++child)
            for (int j = 0; j < 3; ++j) {
                const int code = kChild[child][j];
                const std::size_t oc = 3 * (4 * f + child) + j;
                const auto got = corner_value(out, ch, oc);
                if (code < 3) {
                    const auto want = uv.value(uv.indices[3 * f + code]);
                    EXPECT_EQ(got[0], want[0]);
                    EXPECT_EQ(got[1], want[1]);
                    continue;
                }
                const std::size_t h = 3 * f + (code - 3);
                const std::size_t hn = 3 * f + (code - 2) % 3;
                const std::uint32_t a = m.indices[h], b = m.indices[hn];
                if (on_seam(a) || on_seam(b)) {
                    const auto ua = uv.value(uv.indices[h]), ub = uv.value(uv.indices[hn]);
                    EXPECT_FLOAT_EQ(got[0], 0.5f * (ua[0] + ub[0])) << "face " << f;
                    EXPECT_FLOAT_EQ(got[1], 0.5f * (ua[1] + ub[1])) << "face " << f;
                    ++linear_sides;
                    if (on_seam(a) && on_seam(b)) seam_u[out.indices[oc]].push_back(got[0]);
                } else {
                    const auto want = uv_map(out.positions[out.indices[oc]], chart_of(f));
                    EXPECT_NEAR(got[0], want[0], 1e-6) << "face " << f;
                    EXPECT_NEAR(got[1], want[1], 1e-6) << "face " << f;
                    ++butterfly_sides;
                }
            }
    EXPECT_GT(linear_sides, 0u);
    EXPECT_GT(butterfly_sides, linear_sides);
    // Each new vertex on the seam carries one value per chart.
    EXPECT_EQ(seam_u.size(), std::size_t(kN));
    for (auto& [v, u] : seam_u) {
        const auto [lo, hi] = std::minmax_element(u.begin(), u.end());
        EXPECT_NEAR(*hi - *lo, 0.25f, 1e-6f) << "vertex " << v;
    }
}

// A colour step overshoots under butterfly weights: the texture coordinate copy
// of the same field leaves [0, 1], the colour is clamped to it.
TEST(AttributeButterfly, ColoursAreClampedToTheUnitRange) {
    Mesh m = jittered_grid(8, 9);
    AttributeChannel col = per_vertex("COLOR_0", AttributeKind::Color, 3);
    AttributeChannel uv = per_vertex("TEXCOORD_1", AttributeKind::TexCoord, 2);
    for (const Vec3f& p : m.positions) {
        const float step = p.x > 0.5f ? 1.0f : 0.0f;
        col.values.insert(col.values.end(), {step, p.y, 1.0f - step});
        uv.values.insert(uv.values.end(), {step, p.y});
    }
    m.attributes = {col, as_per_corner(m, col), uv};
    m.attributes[1].name = "COLOR_1";
    // One level: a second would start from clamped colours but unclamped UVs.
    auto r = refine(m, uniform_levels(1, AttributeInterpolation::Butterfly));
    ASSERT_TRUE(r) << r.error().to_string();
    const Mesh& out = r->mesh;
    const AttributeChannel& u = *out.find("TEXCOORD_1");
    std::size_t overshoots = 0;
    for (const char* name : {"COLOR_0", "COLOR_1"}) {
        const AttributeChannel& c = *out.find(name);
        for (const float x : c.values) {
            EXPECT_GE(x, 0.0f) << name;
            EXPECT_LE(x, 1.0f) << name;
        }
    }
    const AttributeChannel& c0 = *out.find("COLOR_0");
    for (std::size_t v = m.vertex_count(); v < out.vertex_count(); ++v) {
        const float raw = u.values[2 * v];
        if (raw < 0 || raw > 1) {
            ++overshoots;
            EXPECT_EQ(c0.values[3 * v], std::clamp(raw, 0.0f, 1.0f));
            EXPECT_EQ(c0.values[3 * v + 2], std::clamp(1.0f - raw, 0.0f, 1.0f));
        }
    }
    EXPECT_GT(overshoots, 0u) << "no overshoot: the clamp is not exercised";
}

namespace {

// Planar grid with unit normals +z, UV (0.5 x + 0.1, -y) and stale tangents.
// Refined with butterfly UVs, so that the UVs stay this affine map of the refined
// positions (linear UVs would not, where the new point is not the edge midpoint).
Mesh tangent_grid(int n, Binding tangent_binding) {
    Mesh m = jittered_grid(n, 13);
    AttributeChannel nrm = per_vertex("NORMAL", AttributeKind::Normal, 3);
    AttributeChannel uv = per_vertex("TEXCOORD_0", AttributeKind::TexCoord, 2);
    AttributeChannel tan = per_vertex("TANGENT", AttributeKind::Tangent, 4);
    for (const Vec3f& p : m.positions) {
        nrm.values.insert(nrm.values.end(), {0, 0, 1});
        uv.values.insert(uv.values.end(), {0.5f * p.x + 0.1f, -p.y});
        tan.values.insert(tan.values.end(), {0.6f, 0.8f, 0, 1});  // wrong on purpose
    }
    m.attributes = {nrm, uv, tangent_binding == Binding::PerCorner ? as_per_corner(m, tan) : tan};
    return m;
}

}  // namespace

// On a planar UV-mapped grid the tangent is dP/du (+x) and w follows dP/dv = -y:
// with n = +z, cross(n, t) = +y, so w = -1.
TEST(Tangents, PlanarGridTangentIsDPositionDu) {
    for (const Binding b : {Binding::PerVertex, Binding::PerCorner}) {
        SCOPED_TRACE(b == Binding::PerVertex ? "per vertex" : "per corner");
        const Mesh m = tangent_grid(6, b);
        auto r = refine(m, uniform_levels(2, AttributeInterpolation::Butterfly));
        ASSERT_TRUE(r) << r.error().to_string();
        const AttributeChannel& t = *r->mesh.find(AttributeKind::Tangent);
        ASSERT_EQ(t.components, 4);
        ASSERT_GT(t.value_count(), m.vertex_count());
        for (std::size_t i = 0; i < t.value_count(); ++i) {
            const auto v = t.value(i);
            EXPECT_NEAR(v[0], 1.0f, 1e-6f) << i;
            EXPECT_NEAR(v[1], 0.0f, 1e-6f) << i;
            EXPECT_NEAR(v[2], 0.0f, 1e-6f) << i;
            EXPECT_EQ(v[3], -1.0f) << i;
        }
        // Opting out keeps the interpolated (stale) direction.
        RefineOptions keep = uniform_levels(2, AttributeInterpolation::Butterfly);
        keep.regenerate_tangents = false;
        auto k = refine(m, keep);
        ASSERT_TRUE(k);
        EXPECT_NEAR(k->mesh.find(AttributeKind::Tangent)->values[1], 0.8f, 1e-6f);
    }
}

// On a curved, seamed mesh: unit tangents orthogonal to the refined normals, w ±1,
// and the written GLB passes the Khronos validator.
TEST(Tangents, RegeneratedTangentsAreUnitOrthogonalAndValid) {
    Mesh m = uv_sphere(6, 8);  // coarse enough for adaptive refinement to split
    AttributeChannel tan{"TANGENT", AttributeKind::Tangent, Binding::PerVertex, 4, {}, {}};
    for (std::size_t v = 0; v < m.vertex_count(); ++v)
        tan.values.insert(tan.values.end(), {1, 0, 0, v % 2 ? 1.0f : -1.0f});
    m.attributes.push_back(tan);
    for (const bool uniform : {true, false}) {
        SCOPED_TRACE(uniform ? "uniform" : "adaptive");
        auto r = refine(m, refine_options(2, uniform));
        ASSERT_TRUE(r) << r.error().to_string();
        const Mesh& out = r->mesh;
        ASSERT_GT(out.vertex_count(), m.vertex_count());
        const AttributeChannel& t = *out.find(AttributeKind::Tangent);
        const AttributeChannel& n = *out.find(AttributeKind::Normal);
        for (std::size_t c = 0; c < out.indices.size(); ++c) {
            const auto tv = corner_value(out, t, c);
            const auto nv = corner_value(out, n, c);
            const double len = std::sqrt(tv[0] * tv[0] + tv[1] * tv[1] + tv[2] * tv[2]);
            ASSERT_NEAR(len, 1.0, 1e-5) << "corner " << c;
            const double d = tv[0] * nv[0] + tv[1] * nv[1] + tv[2] * nv[2];
            ASSERT_LT(std::fabs(d), 1e-4) << "corner " << c;
            ASSERT_TRUE(tv[3] == 1.0f || tv[3] == -1.0f) << "corner " << c;
        }
        if (!node_tools_missing("gltf-validator").empty()) continue;
        const TempDir tmp;
        const fs::path file = tmp.path / "tangents.glb";
        auto w = write_scene(Scene::from_mesh(out, "sphere"), file);
        ASSERT_TRUE(w) << w.error().to_string();
        const auto v = run_node("validate-gltf.mjs", quote(file));
        EXPECT_EQ(v.status, 0) << v.out;
        EXPECT_NE(v.out.find("\"errors\":0"), std::string::npos) << v.out;
    }
    if (const std::string missing = node_tools_missing("gltf-validator"); !missing.empty())
        GTEST_SKIP() << "validator not run: " << missing;
}

// The CLI flag reaches the refiner: butterfly UVs follow the refined positions on a
// seam-free jittered grid, linear ones do not; an unknown mode is a usage error.
TEST(AttributeButterfly, CliFlagSelectsTheInterpolation) {
    const TempDir tmp;
    Mesh m = jittered_grid(6, 21);
    AttributeChannel uv = per_vertex("TEXCOORD_0", AttributeKind::TexCoord, 2);
    for (const Vec3f& p : m.positions) uv.values.insert(uv.values.end(), {p.x, p.y});
    m.attributes.push_back(uv);
    const fs::path in = tmp.path / "grid.glb";
    ASSERT_TRUE(write_scene(Scene::from_mesh(m, "grid"), in));
    auto cli = [&](const std::string& args) {
        return run(std::string(MESHPOST_CLI) + " refine " + quote(in) + " --uniform -l 1 -q " +
                   args + " 2>&1")
            .status;
    };
    auto exit_code = [](int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; };
    auto worst_uv_error = [&](const fs::path& file) {
        auto r = read_scene(file);
        EXPECT_TRUE(r) << r.error().to_string();
        if (!r) return 1e9;
        const Mesh& o = r->scene.shapes.at(0).mesh;
        EXPECT_EQ(o.face_count(), 4 * m.face_count());
        const AttributeChannel* ch = o.find(AttributeKind::TexCoord);
        EXPECT_NE(ch, nullptr);
        if (!ch) return 1e9;
        double worst = 0;
        for (std::size_t c = 0; c < o.indices.size(); ++c) {
            const Vec3f& p = o.positions[o.indices[c]];
            const auto v = corner_value(o, *ch, c);
            worst = std::max({worst, std::fabs(double(v[0]) - p.x), std::fabs(double(v[1]) - p.y)});
        }
        return worst;
    };
    EXPECT_EQ(exit_code(cli("--attr-interp butterfly -o " + quote(tmp.path / "b.glb"))), 0);
    EXPECT_EQ(exit_code(cli("--attr-interp linear --interpolate-tangents -o " +
                            quote(tmp.path / "l.glb"))),
              0);
    EXPECT_LT(worst_uv_error(tmp.path / "b.glb"), 1e-5);
    EXPECT_GT(worst_uv_error(tmp.path / "l.glb"), 1e-3);
    EXPECT_EQ(exit_code(cli("--attr-interp cubic -o " + quote(tmp.path / "x.glb"))), 2);
    EXPECT_FALSE(fs::exists(tmp.path / "x.glb"));
}
