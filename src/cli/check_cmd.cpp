// SPDX-License-Identifier: Apache-2.0
// `meshpost quality-check INPUT REFINED`: how refinement treated a scene given as
// is (quality.h, check_hard_surface; issue 19 criteria 4 and 5), as text or JSON.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"

namespace meshpost::cli {

int run_quality_check(const CheckArgs& args) {
    Scene scene[2];
    const std::string* names[2] = {&args.input, &args.refined};
    for (int i = 0; i < 2; ++i) {
        auto d = read_scene(std::filesystem::path(*names[i]), args.read);
        if (!d) {
            std::cerr << "meshpost: " << d.error().to_string() << "\n";
            return exit_code_for(d.error(), false);
        }
        scene[i] = std::move(d->scene);
    }
    auto r = check_hard_surface(scene[0], scene[1], args.options);
    if (!r) {
        Error e = std::move(r).error();
        e.message += " (checking " + args.refined + " against " + args.input + ")";
        std::cerr << "meshpost: " << e.to_string() << "\n";
        return exit_code_for(e, false);
    }
    const HardSurfaceReport& h = *r;
    const QualityReport& q = h.distance;
    const double kept = h.input_hard_length > 0 ? h.kept_hard_length / h.input_hard_length : 1;
    if (args.json) {
        nlohmann::ordered_json j;
        j["input"] = {{"file", args.input}, {"faces", q.faces_a}, {"vertices", q.vertices_a}};
        j["refined"] = {{"file", args.refined}, {"faces", q.faces_b}, {"vertices", q.vertices_b}};
        j["bbox_diagonal"] = q.diagonal;
        j["hausdorff_rel"] = q.rel(q.hausdorff);
        j["refined_to_input_max_rel"] = q.rel(q.b_to_a.max);
        j["rms_rel"] = q.rel(q.rms);
        j["normal_mean_deg"] = q.normal_mean_deg;
        j["parts"] = h.parts;
        j["max_part_growth"] = h.max_part_growth;
        j["worst_part"] = h.worst_part;
        j["input_hard_edges"] = h.input_hard_edges;
        j["output_hard_edges"] = h.output_hard_edges;
        j["input_hard_length"] = h.input_hard_length;
        j["hard_length_kept"] = kept;
        j["uv_samples"] = h.uv_samples_used;
        if (h.uv_samples_used) {
            j["uv_mean"] = h.uv_mean;
            j["uv_p95"] = h.uv_p95;
            j["uv_max"] = h.uv_max;
        }
        j["flat_vertices"] = h.flat_vertices;
        j["flat_max_rel"] = h.flat_max_rel;
        j["flat_above_1e-6"] = h.flat_above_1e6;
        std::cout << j.dump(2) << "\n";
        return kExitOk;
    }
    std::printf("input:   %s  %zu faces, %zu parts\nrefined: %s  %zu faces\n", args.input.c_str(),
                q.faces_a, h.parts, args.refined.c_str(), q.faces_b);
    std::printf("distance, refined to input, max:  %.5f %% of the diagonal (Hausdorff %.5f %%)\n",
                100 * q.rel(q.b_to_a.max), 100 * q.rel(q.hausdorff));
    std::printf("mean normal deviation:            %.3f deg\n", q.normal_mean_deg);
    std::printf("largest part box growth:          %.4f %% of the part's size (%s)\n",
                100 * h.max_part_growth, h.worst_part.empty() ? "-" : h.worst_part.c_str());
    std::printf(
        "hard edges kept:                  %.1f %% of %zu input hard edges' length "
        "(%zu hard edges in the output)\n",
        100 * kept, h.input_hard_edges, h.output_hard_edges);
    if (h.uv_samples_used)
        std::printf(
            "texture sliding (UV units):       mean %.5f, p95 %.5f, max %.5f (%zu samples)\n",
            h.uv_mean, h.uv_p95, h.uv_max, h.uv_samples_used);
    else
        std::printf("texture sliding:                  no texture coordinates\n");
    std::printf(
        "flat faces, new vertices:         %zu measured, max %.3g of the diagonal from "
        "the plane, %zu above 1e-6\n",
        h.flat_vertices, h.flat_max_rel, h.flat_above_1e6);
    return kExitOk;
}

}  // namespace meshpost::cli
