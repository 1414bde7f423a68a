// SPDX-License-Identifier: Apache-2.0
// One file's job: read -> (weld) -> refine -> write, and what came of it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/pipeline.h"

namespace meshpost::cli {

class Progress;
class ReadFiles;

struct FileResult {
    std::string input, output;
    bool ok = false;
    int exit_code = kExitOk;
    std::optional<Error> error;
    /// The error is --strict refusing a repair, loss or warning: labelled
    /// error[STRICT] (error_label), exit code kExitStrict.
    bool strict_refusal = false;
    std::uint64_t input_bytes = 0, output_bytes = 0;
    std::size_t shapes = 0, faces_in = 0, faces_out = 0, vertices_in = 0, vertices_out = 0;
    double seconds = 0, read_seconds = 0, refine_seconds = 0, write_seconds = 0;
    std::vector<ShapeRefineReport> shape_reports;
    RestoreSummary restore;
    std::vector<std::string> shape_names;
    Diagnostics diagnostics;
    std::vector<std::uint8_t> stdout_bytes;  ///< for "-o -": written by the main thread
};

/// The label of a failed job's error: "STRICT" for a --strict refusal, else its
/// ErrorCode's name ("PARSE", "IO", ...).
std::string error_label(const FileResult& r);

/// A failed job's error as one line, "file:line: error[LABEL]: message".
std::string error_text(const FileResult& r);

/// Runs one file's job; errors are returned in the result, not thrown. With
/// `read_files`, an output that would write one of them beside it (a .gltf's
/// image) is refused before anything is written.
FileResult process(const JobOptions& o, const std::string& input, const std::string& output,
                   unsigned shape_threads, Progress* level_progress,
                   const ReadFiles* read_files = nullptr);

}  // namespace meshpost::cli
