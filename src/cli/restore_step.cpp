// SPDX-License-Identifier: Apache-2.0
#include "cli/restore_step.h"

#include <algorithm>
#include <cstdio>

namespace meshpost::cli {

RestoreSummary restore_scene(Scene& scene, const RestoreJob& job, const std::string& input,
                             Diagnostics& diagnostics) {
    RestoreSummary sum;
    if (job.mode == RestoreJob::Mode::Off) return sum;
    // Off unless asked for (docs/restore.md): on the quality suite restoring a Draco
    // file's own grid raised the Hausdorff distance of the full-resolution files at
    // qp 8 (bunny 1.29x, fandisk 1.36x) and the RMS of decimated meshes (horse 10:1
    // 1.04x, camelhead 5:1 1.07x).
    if (job.mode == RestoreJob::Mode::Auto && job.bits == 0 && !(job.cell > 0)) return sum;
    double moved_total = 0;
    for (Shape& s : scene.shapes) {
        if (s.mode != PrimitiveMode::Triangles || s.mesh.face_count() == 0) continue;
        if (job.bits > 0) {
            s.mesh.quantization = grid_from_bounds(s.mesh, job.bits);
        } else if (job.cell > 0) {
            s.mesh.quantization = Quantization{};
            s.mesh.quantization.step = job.cell;
        }
        if (!s.mesh.quantization.is_set()) continue;
        const double step = s.mesh.quantization.step;
        Restored r = restore(s.mesh, job.options);
        s.mesh = std::move(r.mesh);
        // The moved positions are off the grid, but still within a step of the
        // original's on each axis: refine's offset bound reads the step.
        s.mesh.quantization = Quantization{};
        s.mesh.quantization.step = step;
        sum.applied = true;
        ++sum.shapes;
        sum.vertices += r.stats.vertices;
        sum.moved += r.stats.moved;
        moved_total += r.stats.mean_move * double(r.stats.moved);
        sum.max_move = std::max(sum.max_move, r.stats.max_move);
        sum.seconds += r.stats.seconds;
        if (r.stats.too_fine) {
            ++sum.too_fine;
            char ratio[32];
            std::snprintf(ratio, sizeof ratio, "%.3g", r.stats.step_to_edge);
            diagnostics.push_back(
                {Diagnostic::Kind::Note,
                 "restore: shape \"" + s.name + "\": the quantization step is " + ratio +
                     " of the mean edge length, too fine to restore; left as decoded",
                 SourceLocation{input}});
        }
    }
    sum.mean_move = sum.moved ? moved_total / double(sum.moved) : 0;
    if (!sum.applied && job.mode == RestoreJob::Mode::On)
        diagnostics.push_back({Diagnostic::Kind::Warning,
                               "--restore: the input does not say how its positions were "
                               "quantized (give --quantization BITS or --cell SIZE); nothing "
                               "restored",
                               SourceLocation{input}});
    return sum;
}

void print_restore_stats(const RestoreSummary& s, std::ostream& os) {
    if (!s.applied) return;
    char line[200];
    std::snprintf(line, sizeof line,
                  "restore: %zu of %zu vertices moved in %zu %s (%zu too finely "
                  "quantized to restore), mean %.3f max %.3f of the cell, %.1f ms\n",
                  s.moved, s.vertices, s.shapes, s.shapes == 1 ? "shape" : "shapes", s.too_fine,
                  s.mean_move, s.max_move, s.seconds * 1e3);
    os << line;
}

}  // namespace meshpost::cli
