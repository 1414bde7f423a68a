// SPDX-License-Identifier: Apache-2.0
// `meshpost quality-check INPUT REFINED`: how refinement treated a scene given as
// is (quality.h, check_hard_surface; issue 19 criteria 4 and 5), as text or JSON.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "cli/inputs.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "cli/report.h"

namespace meshpost::cli {

int run_quality_check(const CheckArgs& args) {
    Scene scene[2];
    const std::string* names[2] = {&args.input, &args.refined};
    for (int i = 0; i < 2; ++i) {
        auto d = read_input(*names[i], args.read);
        if (!d) {
            Error e = std::move(d).error();
            reword_for_command(e, "quality-check");
            return report_error(std::move(e));
        }
        scene[i] = std::move(d->scene);
    }
    auto r = check_hard_surface(scene[0], scene[1], args.options);
    if (!r)
        return report_error(std::move(r).error(),
                            " (checking " + args.refined + " against " + args.input + ")");
    const HardSurfaceReport& h = *r;
    const QualityReport& q = h.distance;
    const double kept = h.input_hard_length > 0 ? h.kept_hard_length / h.input_hard_length : 1;
    if (args.json) {
        std::cout << hard_surface_json(h, args.input, args.refined).dump(2) << "\n";
        return kExitOk;
    }
    std::printf("input:   %s  %zu %s, %zu %s\nrefined: %s  %zu %s\n", args.input.c_str(), q.faces_a,
                q.faces_a == 1 ? "face" : "faces", h.parts, h.parts == 1 ? "part" : "parts",
                args.refined.c_str(), q.faces_b, q.faces_b == 1 ? "face" : "faces");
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
