// SPDX-License-Identifier: Apache-2.0
// The inputs of a run: files, directories, @lists, and the shard this process takes.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "meshpost/io.h"
#include "meshpost/result.h"

namespace meshpost::cli {

struct InputFile {
    std::string path;
    /// Where its batch output goes below --out-dir (without the new extension's
    /// change): the path below the directory argument it was found in, or the
    /// file name for a file named on the command line or in an @list.
    std::string relative;
    /// For a file named in an @list: "list.txt:LINE", so that an error about it
    /// says where it was named.
    std::string listed_at;
};

/// Files, directories (recursively, known extensions, sorted), @list files, "-".
/// A directory walk skips `skip_dir` (the --out-dir) and all below it when it lies
/// inside the directory (the outputs of a previous run are not inputs), and adds a
/// note to `notes` saying so.
Result<std::vector<InputFile>> expand_inputs(const std::vector<std::string>& args,
                                             const std::string& skip_dir = {},
                                             std::vector<std::string>* notes = nullptr);

/// read_scene for a command's input, "-" being standard input, with the number of
/// bytes read in `*bytes` when given (a file's size; for standard input what came
/// through it, counted on the way: a pipe has no size). Standard input that is a
/// terminal is refused (a Usage error with the hint to pipe or redirect a file):
/// a mesh is not typed, and a command waiting on it would look hung.
Result<Decoded> read_input(const std::string& input, const ReadOptions& options,
                           std::uint64_t* bytes = nullptr);

/// The inputs at positions k with k % count == index.
std::vector<InputFile> shard(const std::vector<InputFile>& all, unsigned index, unsigned count);

struct ShardSpec {
    unsigned index = 0, count = 1;
};

/// `--shard auto[/N]`: the index (and count) from the job array that runs this
/// process: Slurm (SLURM_ARRAY_TASK_ID minus SLURM_ARRAY_TASK_MIN, divided by
/// SLURM_ARRAY_TASK_STEP, and SLURM_ARRAY_TASK_COUNT, which an N given must
/// equal), Kubernetes Indexed Jobs (JOB_COMPLETION_INDEX) or AWS
/// Batch array jobs (AWS_BATCH_JOB_ARRAY_INDEX); the last two need the count as N.
Result<ShardSpec> shard_from_environment(std::optional<unsigned> count,
                                         const std::function<const char*(const char*)>& getenv);

}  // namespace meshpost::cli
