// SPDX-License-Identifier: Apache-2.0
// Option helpers shared by the subcommands: every command that reads a mesh takes
// the limit options its limit messages name (--max-input-bytes, ...), and the CLI's
// one number-list parser (issue 23: there were two copies, both on the
// locale-dependent std::stod).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "meshpost/io.h"

namespace CLI {  // NOLINT(readability-identifier-naming): CLI11's namespace
class App;
}

namespace meshpost::cli {

/// --max-input-bytes, --max-inflated-bytes, --max-faces, --max-vertices, --max-depth,
/// --max-decode-memory, --max-decode-seconds, --no-decode-isolation.
void add_limit_options(CLI::App& cmd, Limits& limits);

/// "0.5,1,2" (items split at `sep`, blanks around an item allowed, a leading '+'
/// accepted) as numbers, read with std::from_chars: locale-free, exact round trip.
/// \throw CLI::ValidationError naming `option` and the item that is not a number.
std::vector<double> parse_number_list(std::string_view text, char sep, const char* option);

/// Flatness thresholds compare with n1.n2, which lies in [-1, 1]: a value below -1
/// (no edge would ever be split) or not finite is an error, returned as its message;
/// above 1 every edge of that level is split (SPEC: t > 1 is uniform): allowed, with
/// a warning on stderr saying so (unless `verbosity` < 0).
std::optional<std::string> check_thresholds(const std::vector<double>& t, int verbosity);

}  // namespace meshpost::cli
