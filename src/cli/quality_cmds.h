// SPDX-License-Identifier: Apache-2.0
// The quality subcommands of the meshpost tool: compare, render, roundtrip,
// quality-check.
// cli.cpp registers them with add_quality_commands() and, after parsing, hands
// over to run_quality_commands(); the work is in compare_cmd.cpp, render_cmd.cpp
// and roundtrip_cmd.cpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "meshpost/experiment/render.h"
#include "meshpost/io.h"
#include "meshpost/quality.h"
#include "meshpost/refine.h"
#include "meshpost/result.h"

namespace CLI {  // NOLINT(readability-identifier-naming): CLI11's namespace
class App;
}

namespace meshpost::cli {

struct CompareArgs {
    std::string a, b;
    QualityOptions quality;
    bool json = false;
    ReadOptions read;
};

struct RenderArgs {
    /// One panel per input, left to right, all with the camera of the first (its
    /// bounding sphere), so that they can be compared.
    std::vector<std::string> inputs;
    std::string output;
    /// --label per panel (shown above it; "\n" or a newline starts a line).
    std::vector<std::string> labels;
    std::string title;  ///< --title: a line above all panels
    RenderOptions render;
    ReadOptions read;
};

struct RoundtripArgs {
    std::string original;
    double ratio = 0;       ///< --ratio: faces(original) / faces(simplified)
    std::size_t faces = 0;  ///< --faces: target face count (overrides ratio)
    int qp = 11;            ///< --qp: Draco position bits (0 = skip Draco)
    std::vector<double> thresholds{0.75, 0.85, 0.90};
    int levels = 2;
    /// --max-output-faces: the refiners' limit on faces a level may produce.
    std::uint64_t max_output_faces = RefineOptions{}.max_output_faces;
    std::string markdown, json;  ///< output files ("" = none)
    bool sweep = false;
    std::string plot;                      ///< --plot FILE.svg
    std::string images;                    ///< --images DIR
    std::size_t samples = 0;               ///< compare samples (0 = automatic)
    double max_normal_deviation_deg = 60;  ///< --max-normal-deviation (simplify)
    double min_aspect_ratio = 0;           ///< --aspect (simplify), 0 = off
    std::array<double, 3> view{0, 0, 1};   ///< --view for --images
    /// --decoded FILE: write the mesh the refiners get (simplified, Draco-coded and
    /// decoded). A .drc file gets the Draco bytes themselves, so that refining the
    /// file is exactly what a user of the compressed mesh does.
    std::string decoded;
    /// --decode-only: stop after the Draco step, with no refinement and no
    /// comparison (the first step of tools/bench/quality_suite.sh).
    bool decode_only = false;
    ReadOptions read;
};

struct CheckArgs {
    std::string input, refined;
    HardSurfaceOptions options;
    bool json = false;
    ReadOptions read;
};

struct QualityCommands;

/// Adds `compare`, `render`, `roundtrip` and `quality-check` to the app; keep the returned object
/// alive until run_quality_commands().
std::shared_ptr<QualityCommands> add_quality_commands(CLI::App& app);

/// If one of the quality subcommands was given, runs it and returns its exit code.
std::optional<int> run_quality_commands(const QualityCommands& commands);

int run_compare(const CompareArgs& args);
int run_render(const RenderArgs& args);
int run_roundtrip(const RoundtripArgs& args);
int run_quality_check(const CheckArgs& args);

/// Reads a file and flattens its triangle shapes (node transforms applied).
/// `command` names the subcommand in the messages about files without triangles.
Result<Mesh> read_flat_mesh(const std::string& file, const ReadOptions& read,
                            const std::string& command);

}  // namespace meshpost::cli
