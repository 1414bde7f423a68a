// SPDX-License-Identifier: Apache-2.0
// What a run tells the user: the summary line, the per-level table, the JSON report;
// the JSON of a quality measure (compare, quality-check) and a failed command's error.
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "cli/job.h"
#include "meshpost/quality.h"
#include "meshpost/result.h"

namespace meshpost::cli {

std::string human_bytes(std::uint64_t b);
std::string human_count(std::size_t n);
const char* kind_name(Diagnostic::Kind k);
/// Whether the locale (LC_ALL, LC_CTYPE, LANG) is UTF-8: the summary's arrow is
/// U+2192 then, else ASCII "->".
bool utf8_locale();
std::string summary_line(const FileResult& r);
void print_stats_table(const FileResult& r, std::ostream& os);
/// The --report document (schema: docs/report-schema.json).
nlohmann::ordered_json report_json(const JobOptions& o, const std::vector<FileResult>& results);

/// Which command's fields quality_json() writes (tools/bench/quality_*.jq read both).
enum class QualityJson {
    /// `compare --json`: "a" and "b" ({"file", "vertices", "faces"}), "bbox_diagonal_a",
    /// the symmetric "hausdorff", "mean", "rms" (and each `_rel`), "normal_mean_deg",
    /// "normal_max_deg", "a_to_b" and "b_to_a" in full, "seconds".
    Compare,
    /// `quality-check --json` (B refined from A): "input" and "refined" ({"file", "faces",
    /// "vertices"}), "bbox_diagonal", "hausdorff_rel", "refined_to_input_max_rel" (of
    /// b_to_a), "rms_rel", "normal_mean_deg"; hard_surface_json() adds the rest.
    Check,
};

/// A QualityReport of mesh A, read from `file_a`, against B, from `file_b`, as JSON.
nlohmann::ordered_json quality_json(const QualityReport& q, const std::string& file_a,
                                    const std::string& file_b, QualityJson fields);

/// `quality-check --json`: quality_json(h.distance, ..., QualityJson::Check), then "parts",
/// "max_part_growth", "worst_part", the hard edges, "uv_*" (when measured), "flat_*".
nlohmann::ordered_json hard_surface_json(const HardSurfaceReport& h, const std::string& input,
                                         const std::string& refined);

/// A command's failure on stderr: "meshpost: " + e.to_string() with `context` (such as
/// " (comparing A with B)") after its message. \return exit_code_for(e, false).
int report_error(Error e, const std::string& context = {});

}  // namespace meshpost::cli
