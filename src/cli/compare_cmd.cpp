// SPDX-License-Identifier: Apache-2.0
// `meshpost compare A B`: surface distance between two files of any readable
// format (quality.h), as a text summary or JSON.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/cli.h"
#include "cli/inputs.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "cli/report.h"

namespace meshpost::cli {
Result<Mesh> read_flat_mesh(const std::string& file, const ReadOptions& read,
                            const std::string& command) {
    Result<Decoded> decoded = read_input(file, read);
    if (!decoded) {
        Error e = std::move(decoded).error();
        reword_for_command(e, command);
        return e;
    }
    const Decoded& d = *decoded;
    auto flat = flatten(d.scene, {.keep_attributes = false});
    if (!flat) {
        Error e = std::move(flat).error();
        e.where.file = file;
        return e;
    }
    Mesh m = std::move(flat).value();
    if (m.face_count() == 0)
        return make_error(ErrorCode::Unsupported,
                          "no triangles in the file (" + command + " needs a surface)",
                          SourceLocation{.file = file});
    return m;
}

int run_compare(const CompareArgs& args) {
    Mesh mesh[2];
    const std::string* names[2] = {&args.a, &args.b};
    for (int i = 0; i < 2; ++i) {
        auto m = read_flat_mesh(*names[i], args.read, "compare");
        if (!m) return report_error(std::move(m).error());
        mesh[i] = std::move(m).value();
    }
    auto r = compare(mesh[0], mesh[1], args.quality);
    if (!r)
        return report_error(std::move(r).error(),
                            " (comparing " + args.a + " with " + args.b + ")");
    const QualityReport& q = *r;
    if (args.json) {
        std::cout << quality_json(q, args.a, args.b, QualityJson::Compare).dump(2) << "\n";
        return kExitOk;
    }
    std::printf("A: %s  %zu vertices, %zu faces\n", args.a.c_str(), q.vertices_a, q.faces_a);
    std::printf("B: %s  %zu vertices, %zu faces\n", args.b.c_str(), q.vertices_b, q.faces_b);
    std::printf("bounding-box diagonal of A: %.6g (unit of the %% columns)\n\n", q.diagonal);
    std::printf("%-12s %12s %12s %12s   %12s %12s %12s\n", "", "max", "mean", "rms", "max %diag",
                "mean %diag", "rms %diag");
    auto row = [&](const char* name, double mx, double mean, double rms) {
        std::printf("%-12s %12.6g %12.6g %12.6g   %11.5f%% %11.5f%% %11.5f%%\n", name, mx, mean,
                    rms, 100 * q.rel(mx), 100 * q.rel(mean), 100 * q.rel(rms));
    };
    row("A -> B", q.a_to_b.max, q.a_to_b.mean, q.a_to_b.rms);
    row("B -> A", q.b_to_a.max, q.b_to_a.mean, q.b_to_a.rms);
    row("symmetric", q.hausdorff, q.mean, q.rms);
    std::printf("\nHausdorff distance: %.6g (%.5f%% of the diagonal)\n", q.hausdorff,
                100 * q.rel(q.hausdorff));
    std::printf("normal deviation:   mean %.3f deg, max %.3f deg\n", q.normal_mean_deg,
                q.normal_max_deg);
    std::printf(
        "samples:            A: %zu area + %zu edge + %zu vertex; B: %zu + %zu + %zu (%.2f s)\n",
        q.a_to_b.area_samples, q.a_to_b.edge_samples, q.a_to_b.vertex_samples,
        q.b_to_a.area_samples, q.b_to_a.edge_samples, q.b_to_a.vertex_samples, q.seconds);
    return kExitOk;
}

}  // namespace meshpost::cli
