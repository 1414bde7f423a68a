// SPDX-License-Identifier: Apache-2.0
// What a run tells the user: the summary line, the per-level table, the JSON report.
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "cli/job.h"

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

}  // namespace meshpost::cli
