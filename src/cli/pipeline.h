// SPDX-License-Identifier: Apache-2.0
// The CLI's work, independent of argument parsing: expand inputs, run
// read -> refine -> write per file (files in parallel), summarise and report.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/restore_step.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

namespace meshpost::cli {

struct JobOptions {
    bool refine = true;               ///< false: convert only
    std::vector<std::string> inputs;  ///< files, directories, @lists, or "-"
    std::string output;               ///< -o (single input), "-" = stdout
    std::string out_dir;              ///< --out-dir (batch)
    std::string to;                   ///< --to: output format for --out-dir
    std::string format;               ///< --format: output format override
    std::string input_format;         ///< --input-format override
    RefineOptions refine_options;
    RestoreJob restore;  ///< --restore/--no-restore, --quantization, --cell (refine only)
    ReadOptions read_options;
    WriteOptions write_options;
    unsigned jobs = 0;  ///< -j, 0 = cores
    unsigned shard_index = 0, shard_count = 1;
    int verbosity = 0;   ///< -1 quiet, 0 summary, 1 -v, 2 -vv
    bool stats = false;  ///< --stats: per-level table
    bool strict = false;
    std::optional<double> weld;  ///< --weld EPS: merge vertices before refining
    std::string report;          ///< --report FILE.json
    std::string command_line;
    bool overwrite = false;   ///< --overwrite: an output may be one of the inputs
    bool shard_auto = false;  ///< --shard auto[/N]: index (and count) from the job array
    std::optional<unsigned> shard_auto_count;
    std::vector<std::string> quantization_given;  ///< --qp, --qn, ... given explicitly
};

/// Runs the jobs and returns the exit code.
int run_jobs(const JobOptions& options);

/// `meshpost info`: what is in a file.
int run_info(const std::string& input, const ReadOptions& read, bool json, double threshold);

/// The Draco reader refuses a point cloud (or a mesh without faces) with "...:
/// nothing to refine"; this says instead what `command` ("convert", "render",
/// "compare", ...) cannot do with it. Other errors are left as they are.
void reword_for_command(Error& e, const std::string& command);

/// Maps an error to its exit code (reading vs writing decides Io's code).
int exit_code_for(const Error& e, bool writing);

}  // namespace meshpost::cli
