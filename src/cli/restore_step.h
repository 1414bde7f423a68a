// SPDX-License-Identifier: Apache-2.0
// The CLI's restore step (issue 24): undo position quantization before refinement,
// per triangle shape, from what the input says (Draco) or --quantization / --cell.
#pragma once

#include <cstddef>
#include <cstdint>
#include <ostream>
#include <string>

#include "meshpost/restore.h"
#include "meshpost/scene.h"

namespace meshpost::cli {

struct RestoreJob {
    /// Auto: only when --quantization or --cell say how the input was quantized.
    /// On (--restore): also from what the input says (Draco), with a note when there
    /// is nothing to restore.
    /// Off (--no-restore): never.
    enum class Mode : std::uint8_t { Auto, On, Off };
    Mode mode = Mode::Auto;
    int bits = 0;     ///< --quantization BITS: a grid over each shape's bounding box
    double cell = 0;  ///< --cell SIZE: cells of this size centred on the positions
    RestoreOptions options;
};

/// Totals over a file's shapes (trivially copyable: it travels from batch workers).
struct RestoreSummary {
    bool applied = false;
    std::size_t shapes = 0, vertices = 0, moved = 0;
    std::size_t too_fine = 0;            ///< shapes left as decoded (RestoreStats::too_fine)
    double mean_move = 0, max_move = 0;  ///< fractions of the step (mean over moved)
    double seconds = 0;
};

/// Restores every triangle shape of `scene` that has (or is given) quantization
/// information; notes what was done, or that there was nothing to restore.
RestoreSummary restore_scene(Scene& scene, const RestoreJob& job, const std::string& input,
                             Diagnostics& diagnostics);

/// One line for --stats.
void print_restore_stats(const RestoreSummary& s, std::ostream& os);

}  // namespace meshpost::cli
