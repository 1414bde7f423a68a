// SPDX-License-Identifier: Apache-2.0
// Issue 19's "no harm" on a small part of the quality suite: refined with the
// defaults, a decoded mesh is at most 1.05x (Hausdorff) and 1.02x (RMS) as far
// from the original as the decoded mesh itself; hard-surface content refined as
// it is stays within 0.2 % of its diagonal. Skips without ../shared/models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/experiment/simplify.h"
#include "meshpost/io.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"
#include "quality/bvh.h"

namespace meshpost {
namespace {

Mesh read_flat(const std::filesystem::path& file) {
    auto d = read_scene(file);
    EXPECT_TRUE(d) << (d ? "" : d.error().to_string());
    if (!d) return {};
    auto m = flatten(d->scene, {.keep_attributes = false});
    EXPECT_TRUE(m);
    return m ? std::move(m).value() : Mesh{};
}

// The one shape of a file as the reader gives it (with its quantization step, which
// flatten() does not carry).
Mesh read_single(const std::filesystem::path& file) {
    auto d = read_scene(file);
    EXPECT_TRUE(d) << (d ? "" : d.error().to_string());
    if (!d || d->scene.shapes.size() != 1) return {};
    return d->scene.shapes[0].mesh;
}

// Draco at qp bits, decoded again (as meshpost roundtrip does).
Mesh draco(const Mesh& m, int qp) {
    WriteOptions wo;
    wo.format = Format::Drc;
    wo.draco_position_bits = qp;
    auto d = test::encode_and_read(Scene::from_mesh(m), wo, "decoded.drc");
    EXPECT_TRUE(d) << d.error().to_string();
    if (!d || d->scene.shapes.size() != 1) return {};
    Mesh out = d->scene.shapes[0].mesh;  // with its quantization step
    EXPECT_TRUE(out.quantization.is_set());
    return out;
}

// The distance from p to the closest point of m's surface (brute force over its faces).
double surface_distance(const Mesh& m, const Vec3f& p) {
    auto d3 = [](const Vec3f& q) { return detail::Vec3d{q.x, q.y, q.z}; };
    double best = 1e300;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto t = m.face(f);
        const detail::Vec3d c = detail::closest_point_on_triangle(
            d3(p), d3(m.positions[t[0]]), d3(m.positions[t[1]]), d3(m.positions[t[2]]));
        const double dx = c.x - p.x, dy = c.y - p.y, dz = c.z - p.z;
        best = std::min(best, std::sqrt(dx * dx + dy * dy + dz * dz));
    }
    return best;
}

// Simplified at ratio:1 with its error recorded, as meshpost roundtrip does
// (Mesh::source_error: the RMS distance to the original).
Mesh simplified(const Mesh& original, double ratio) {
    SimplifyOptions so;
    so.target_faces = std::size_t(std::llround(double(original.face_count()) / ratio));
    auto s = simplify(original, so);
    EXPECT_TRUE(s);
    if (!s) return {};
    QualityOptions qo;
    qo.samples = 100'000;
    auto e = compare(original, s->mesh, qo);
    EXPECT_TRUE(e);
    if (e) s->mesh.source_error = e->rms;
    return std::move(s->mesh);
}

void expect_no_harm(const Mesh& original, const Mesh& decoded, const std::string& what) {
    SCOPED_TRACE(what);
    QualityOptions qo;
    qo.samples = 50000;
    auto refined = refine(decoded, RefineOptions{});
    ASSERT_TRUE(refined) << refined.error().to_string();
    auto before = compare(original, decoded, qo);
    auto after = compare(original, refined->mesh, qo);
    ASSERT_TRUE(before && after);
    EXPECT_LE(after->hausdorff, 1.05 * before->hausdorff)
        << "Hausdorff " << before->rel(before->hausdorff) * 100 << " % -> "
        << after->rel(after->hausdorff) * 100 << " %";
    EXPECT_LE(after->rms, 1.02 * before->rms) << "RMS " << before->rel(before->rms) * 100
                                              << " % -> " << after->rel(after->rms) * 100 << " %";
}

TEST(NoHarm, DecodedDracoFilesAsTheyAre) {
    const auto fandisk = test::shared_model("common-3d-test-models/fandisk.obj");
    MESHPOST_SKIP_WITHOUT(fandisk);
    const Mesh original = read_flat(fandisk);
    // qp 14: the decoded mesh is 0.003 % of the diagonal from the original; before the
    // offset bound knew the quantization step, refining made that 7.3x (fandisk) and
    // 16.9x (bunny) in Hausdorff distance.
    for (const char* drc : {"draco-encoded/fandisk_qp8.drc", "draco-encoded/fandisk_qp11.drc",
                            "draco-encoded/fandisk_qp14.drc"}) {
        const auto file = test::shared_model(drc);
        MESHPOST_SKIP_WITHOUT(file);
        expect_no_harm(original, read_single(file), drc);
    }
    const auto bunny = test::shared_model("draco-testdata/bun_zipper.ply");
    const auto bunny14 = test::shared_model("draco-encoded/bunny_qp14.drc");
    MESHPOST_SKIP_WITHOUT(bunny);
    MESHPOST_SKIP_WITHOUT(bunny14);
    expect_no_harm(read_flat(bunny), read_single(bunny14), "bunny_qp14.drc");
}

// Ratio 1: a low-polygon model Draco-coded as it is. Its original is the faceted
// mesh itself, so smoothing it is harm (RMS 6.4x and Hausdorff 15.8x at qp 11 before
// the offset bound knew the quantization step).
TEST(NoHarm, AFacetedModelCodedAsItIs) {
    const auto file = test::shared_model("libigl-tutorial-data/decimated-knight.off");
    MESHPOST_SKIP_WITHOUT(file);
    const Mesh original = read_flat(file);
    for (const int qp : {8, 11})
        expect_no_harm(original, draco(original, qp), "qp " + std::to_string(qp));
}

// The bound itself: with a known quantization step, every new point of one level lies
// within error_slack steps of the decoded surface (its edge's midpoint is on it).
TEST(NoHarm, NewPointsStayWithinTheQuantizationStepOfTheDecodedSurface) {
    auto d = read_scene(std::filesystem::path(MESHPOST_FIXTURES_DIR) / "examples/knot.obj");
    ASSERT_TRUE(d);
    auto flat = flatten(d->scene, {.keep_attributes = false});
    ASSERT_TRUE(flat);
    Mesh m = std::move(flat).value();
    const Bounds b = bounds(m.positions);
    const double diag = std::sqrt(double(b.max.x - b.min.x) * (b.max.x - b.min.x) +
                                  double(b.max.y - b.min.y) * (b.max.y - b.min.y) +
                                  double(b.max.z - b.min.z) * (b.max.z - b.min.z));
    RefineOptions o;
    o.levels = 1;
    // Without a step the sagitta bound alone lets points go further than 1e-4 diag.
    auto free = refine(m, o);
    ASSERT_TRUE(free);
    m.quantization.step = 1e-3 * diag;
    auto bound = refine(m, o);
    ASSERT_TRUE(bound);
    ASSERT_EQ(bound->mesh.positions.size(), free->mesh.positions.size());
    double worst_free = 0, worst_bound = 0;
    for (std::size_t v = m.vertex_count(); v < bound->mesh.positions.size(); ++v) {
        worst_free = std::max(worst_free, surface_distance(m, free->mesh.positions[v]));
        worst_bound = std::max(worst_bound, surface_distance(m, bound->mesh.positions[v]));
    }
    EXPECT_GT(worst_free, 1e-4 * diag);
    EXPECT_LE(worst_bound, o.error_slack * m.quantization.step * (1 + 1e-5) + 1e-6 * diag);
}

TEST(NoHarm, SimplifiedAndDracoCodedSmoothAndSharpModels) {
    struct Case {
        const char* model;
        double ratio;
        int qp;
    };
    for (const Case& k : {Case{"common-3d-test-models/spot.obj", 10, 8},
                          Case{"libigl-tutorial-data/fandisk.off", 10, 11},
                          Case{"libigl-tutorial-data/decimated-knight.off", 3, 11},
                          Case{"libigl-tutorial-data/fandisk.off", 4, 11}}) {
        const auto file = test::shared_model(k.model);
        MESHPOST_SKIP_WITHOUT(file);
        const Mesh original = read_flat(file);
        const Mesh decoded = draco(simplified(original, k.ratio), k.qp);
        EXPECT_GT(decoded.source_error, 0);  // through the Draco file's metadata
        expect_no_harm(
            original, decoded,
            std::string(k.model) + " " + std::to_string(k.ratio) + ":1 qp " + std::to_string(k.qp));
    }
}

// Issue 19's criteria 2 and 3 on simplified smooth models, which the decimated
// schedule (docs/algorithm.md §3c) is for: the default's mean normal deviation from
// the original is below the decoded mesh's, and its RMS gain over the decoded mesh is
// at least 90 % of uniform MBS's with at most 60 % of its faces. Before the schedule
// the default kept 0.2-3 % of uniform's gain on these (the decoded-error bound).
TEST(NoHarm, SimplifiedSmoothModelsGetUniformsGainWithFewerFaces) {
    struct Case {
        const char* model;
        double ratio;
        int qp;
    };
    for (const Case& k : {Case{"common-3d-test-models/spot.obj", 10, 8},
                          Case{"libigl-tutorial-data/camelhead.off", 20, 11}}) {
        const auto file = test::shared_model(k.model);
        MESHPOST_SKIP_WITHOUT(file);
        SCOPED_TRACE(std::string(k.model) + " " + std::to_string(k.ratio) + ":1 qp " +
                     std::to_string(k.qp));
        const Mesh original = read_flat(file);
        const Mesh decoded = draco(simplified(original, k.ratio), k.qp);
        RefineOptions uniform_options;
        uniform_options.uniform = true;
        uniform_options.tension = Tension::off();
        auto uniform = refine(decoded, uniform_options);
        auto standard = refine(decoded, RefineOptions{});
        ASSERT_TRUE(uniform && standard);
        QualityOptions qo;
        qo.samples = 50000;
        auto q_dec = compare(original, decoded, qo);
        auto q_uni = compare(original, uniform->mesh, qo);
        auto q_def = compare(original, standard->mesh, qo);
        ASSERT_TRUE(q_dec && q_uni && q_def);
        ASSERT_LT(q_uni->rms, q_dec->rms);  // uniform MBS improves on these
        EXPECT_LT(q_def->normal_mean_deg, q_dec->normal_mean_deg);
        EXPECT_GE(q_dec->rms - q_def->rms, 0.9 * (q_dec->rms - q_uni->rms))
            << "RMS decoded " << q_dec->rel(q_dec->rms) * 100 << " %, uniform "
            << q_uni->rel(q_uni->rms) * 100 << " %, default " << q_def->rel(q_def->rms) * 100
            << " %";
        EXPECT_LE(double(standard->mesh.face_count()), 0.6 * double(uniform->mesh.face_count()));
    }
}

// The decimated schedule's mechanics on a closed smooth mesh: a source error turns it
// on (level 1 splits every edge, which the flatness test leaves whole otherwise), caps
// every new point at source_slack source errors from its edge (here from the input
// surface, on which the midpoint lies), and does nothing when the quantization step
// explains it (under source_min_steps steps) or the caller sets the thresholds.
TEST(NoHarm, TheDecimatedScheduleSplitsEveryEdgeWithinItsCap) {
    Mesh m = test::icosphere(2);
    RefineOptions o;
    o.levels = 1;
    auto plain = refine(m, o);
    ASSERT_TRUE(plain);
    ASSERT_LT(plain->mesh.face_count(), 4 * m.face_count());  // flat edges left whole

    auto worst_offset = [&](const Mesh& refined) {
        double worst = 0;
        for (std::size_t v = m.vertex_count(); v < refined.positions.size(); ++v)
            worst = std::max(worst, surface_distance(m, refined.positions[v]));
        return worst;
    };
    const double small = 1e-3;  // the unit sphere's new points move about 0.02 freely
    m.source_error = 1.0;
    auto free = refine(m, o);
    m.source_error = small;
    auto capped = refine(m, o);
    ASSERT_TRUE(free && capped);
    EXPECT_EQ(free->mesh.face_count(), 4 * m.face_count());
    EXPECT_EQ(capped->mesh.face_count(), 4 * m.face_count());
    EXPECT_GT(worst_offset(free->mesh), 5 * small);
    EXPECT_LE(worst_offset(capped->mesh), o.source_slack * small * (1 + 1e-5));

    // Explained by the quantization step: the ordinary rules, point for point.
    m.quantization.step = small / (0.5 * o.source_min_steps);
    auto explained = refine(m, o);
    m.source_error = 0;
    auto unknown = refine(m, o);
    ASSERT_TRUE(explained && unknown);
    EXPECT_EQ(explained->mesh.positions, unknown->mesh.positions);
    EXPECT_EQ(explained->mesh.indices, unknown->mesh.indices);

    // Without a step, a source error far below a 14-bit grid's step says the mesh is
    // its original: the ordinary rules (a tiny cap made it worse, review of §3c).
    m.quantization = {};
    m.source_error = 1e-9;
    auto tiny = refine(m, o);
    ASSERT_TRUE(tiny);
    EXPECT_EQ(tiny->mesh.positions, plain->mesh.positions);

    // Thresholds the caller sets are kept.
    m.source_error = small;
    RefineOptions fixed = o;
    fixed.thresholds_from_source = false;
    auto kept = refine(m, fixed);
    ASSERT_TRUE(kept);
    EXPECT_EQ(kept->mesh.face_count(), plain->mesh.face_count());
}

// The decimated schedule's soft creases: an interior edge whose dihedral angle lies
// between the ordinary feature angle (50 degrees) and the schedule's (70) is smoothed
// across, but its own new point stays within §3a's bound of its midpoint (spot 10:1
// qp 11 had a Hausdorff distance 1.077x the decoded mesh's without it).
TEST(NoHarm, TheDecimatedScheduleKeepsSoftCreasesWithinTheStepBound) {
    Mesh m = test::bumpy_sphere(1, 7);
    m.quantization.step = 1e-4;
    m.source_error = 0.05;
    RefineOptions o;
    o.levels = 1;
    auto r = refine(m, o);
    ASSERT_TRUE(r);
    ASSERT_EQ(r->mesh.face_count(), 4 * m.face_count());
    auto unit_normal = [&](std::size_t f) {
        const auto n = test::face_normal(m, f);
        const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        return std::array<double, 3>{n[0] / l, n[1] / l, n[2] / l};
    };
    // Edge -> its two faces.
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::size_t>> faces;
    for (std::size_t f = 0; f < m.face_count(); ++f) {
        const auto t = m.face(f);
        for (int k = 0; k < 3; ++k) faces[std::minmax(t[k], t[(k + 1) % 3])].push_back(f);
    }
    const double cos50 = std::cos(50 * M_PI / 180), cos70 = std::cos(70 * M_PI / 180);
    std::size_t soft = 0;
    double worst_soft = 0, worst_smooth = 0;
    for (const auto& [e, fs] : faces) {
        ASSERT_EQ(fs.size(), 2u);
        const auto n1 = unit_normal(fs[0]), n2 = unit_normal(fs[1]);
        const double c = n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2];
        const Vec3f& pa = m.positions[e.first];
        const Vec3f& pb = m.positions[e.second];
        const double mx = 0.5 * (pa.x + pb.x), my = 0.5 * (pa.y + pb.y), mz = 0.5 * (pa.z + pb.z);
        double nearest =
            1e300;  // the new point of this edge is the new vertex nearest its midpoint
        for (std::size_t v = m.vertex_count(); v < r->mesh.positions.size(); ++v) {
            const Vec3f& q = r->mesh.positions[v];
            nearest =
                std::min(nearest, std::sqrt((q.x - mx) * (q.x - mx) + (q.y - my) * (q.y - my) +
                                            (q.z - mz) * (q.z - mz)));
        }
        if (c < cos50 && c > cos70) {
            ++soft;
            worst_soft = std::max(worst_soft, nearest);
        } else if (c > cos50) {
            worst_smooth = std::max(worst_smooth, nearest);
        }
    }
    ASSERT_GT(soft, 0u);
    EXPECT_LE(worst_soft, o.error_slack * m.quantization.step * (1 + 1e-4) + 1e-7);
    EXPECT_GT(worst_smooth, 100 * o.error_slack * m.quantization.step);
}

TEST(NoHarm, HardSurfaceContentIsRefinedAsItIs) {
    for (const char* model : {"draco-testdata/Box_Draco.glb", "draco-testdata/cube_att.drc",
                              "draco-testdata/car.drc"}) {
        SCOPED_TRACE(model);
        const auto file = test::shared_model(model);
        MESHPOST_SKIP_WITHOUT(file);
        // The scene, as meshpost refine reads it: its normal seams are creases.
        auto d = read_scene(file);
        ASSERT_TRUE(d);
        auto refined_scene = refine(d->scene, RefineOptions{});
        ASSERT_TRUE(refined_scene);
        auto input = flatten(d->scene, {.keep_attributes = false});
        auto refined = flatten(refined_scene->scene, {.keep_attributes = false});
        ASSERT_TRUE(input && refined);
        QualityOptions qo;
        qo.samples = 50000;
        auto q = compare(*input, *refined, qo);
        ASSERT_TRUE(q);
        EXPECT_LE(q->rel(q->hausdorff), 0.002);
        EXPECT_LE(q->normal_mean_deg, 2.0);
    }
}

// Criterion 5: a flat face keeps its new vertices on its plane. A flat 4 x 4 square
// in a dish whose rim rises at 45 degrees: the stencils of the square's edges reach
// the rim, and the paper's rules lift the square's new points off its plane.
TEST(NoHarm, AFlatFaceInADishStaysFlat) {
    Mesh m = test::grid(6);
    for (Vec3f& p : m.positions) {
        const float d = std::max(std::abs(p.x - 0.5f), std::abs(p.y - 0.5f));
        if (d > 0.34f) p.z = d - 0.34f;  // the outer ring rises at 45 degrees
    }
    const Scene in = Scene::from_mesh(m);
    HardSurfaceOptions ho;
    ho.distance.samples = 20000;
    ho.uv_samples = 1000;
    auto flat_deviation = [&](const RefineOptions& o) {
        auto r = refine(in, o);
        EXPECT_TRUE(r);
        if (!r) return 1.0;
        auto h = check_hard_surface(in, r->scene, ho);
        EXPECT_TRUE(h);
        if (!h) return 1.0;
        EXPECT_GT(h->flat_vertices, 0u);
        return h->flat_max_rel;
    };
    EXPECT_GT(flat_deviation(RefineOptions::paper()), 1e-4);
    EXPECT_LE(flat_deviation(RefineOptions{}), 1e-6);
}

// Criterion 5 on real hard-surface content refined as it is: the worst new vertex of
// a flat face was 4.5e-4 (car.drc), 7.7e-4 (CesiumMilkTruck) and 1.25e-4
// (2CylinderEngine) of the diagonal off its plane before the flat-face rules
// (docs/algorithm.md §3b); the truck's worst part grew by 0.507 % of its size.
TEST(NoHarm, FlatFacesOfHardSurfaceContentStayFlat) {
    for (const char* model :
         {"draco-testdata/car.drc",
          "glTF-Sample-Assets/CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf",
          "gltf-test-draco2017/2CylinderEngine/glTF-Draco/2CylinderEngine.gltf"}) {
        SCOPED_TRACE(model);
        const auto file = test::shared_model(model);
        MESHPOST_SKIP_WITHOUT(file);
        auto d = read_scene(file);
        ASSERT_TRUE(d);
        auto r = refine(d->scene, RefineOptions{});
        ASSERT_TRUE(r);
        HardSurfaceOptions ho;
        ho.distance.samples = 20000;
        ho.uv_samples = 20000;
        auto h = check_hard_surface(d->scene, r->scene, ho);
        ASSERT_TRUE(h);
        EXPECT_GT(h->flat_vertices, 0u);
        EXPECT_LE(h->flat_max_rel, 1e-6);
        EXPECT_LE(h->max_part_growth, 0.005);
    }
}

}  // namespace
}  // namespace meshpost
