// SPDX-License-Identifier: Apache-2.0
// Issue 19's "no harm" on a small part of the quality suite: refined with the
// defaults, a decoded mesh is at most 1.05x (Hausdorff) and 1.02x (RMS) as far
// from the original as the decoded mesh itself; hard-surface content refined as
// it is stays within 0.2 % of its diagonal. Skips without ../shared/models.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "helpers.h"
#include "io_helpers.h"
#include "meshpost/experiment/simplify.h"
#include "meshpost/io.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"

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

// Draco at qp bits, decoded again (as meshpost roundtrip does).
Mesh draco(const Mesh& m, int qp) {
    WriteOptions wo;
    wo.format = Format::Drc;
    wo.draco_position_bits = qp;
    Diagnostics diags;
    auto bytes = encode_scene(Scene::from_mesh(m), wo, diags);
    EXPECT_TRUE(bytes);
    if (!bytes) return {};
    auto d = read_scene(std::span<const std::uint8_t>(*bytes), "decoded.drc");
    EXPECT_TRUE(d);
    if (!d) return {};
    auto f = flatten(d->scene, {.keep_attributes = false});
    return f ? std::move(f).value() : Mesh{};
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
    for (const char* drc : {"draco-encoded/fandisk_qp8.drc", "draco-encoded/fandisk_qp11.drc"}) {
        const auto file = test::shared_model(drc);
        MESHPOST_SKIP_WITHOUT(file);
        expect_no_harm(original, read_flat(file), drc);
    }
}

TEST(NoHarm, SimplifiedAndDracoCodedSmoothAndSharpModels) {
    struct Case {
        const char* model;
        double ratio;
        int qp;
    };
    for (const Case& k : {Case{"common-3d-test-models/spot.obj", 10, 8},
                          Case{"libigl-tutorial-data/fandisk.off", 10, 11},
                          Case{"libigl-tutorial-data/decimated-knight.off", 3, 11}}) {
        const auto file = test::shared_model(k.model);
        MESHPOST_SKIP_WITHOUT(file);
        const Mesh original = read_flat(file);
        SimplifyOptions so;
        so.target_faces = std::size_t(std::llround(double(original.face_count()) / k.ratio));
        auto s = simplify(original, so);
        ASSERT_TRUE(s);
        expect_no_harm(
            original, draco(s->mesh, k.qp),
            std::string(k.model) + " " + std::to_string(k.ratio) + ":1 qp " + std::to_string(k.qp));
    }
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

}  // namespace
}  // namespace meshpost
