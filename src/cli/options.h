// SPDX-License-Identifier: Apache-2.0
// Option helpers shared by the subcommands: every command that reads a mesh takes
// the limit options its limit messages name (--max-input-bytes, ...), and the CLI's
// one number-list parser (issue 23: there were two copies, both on the
// locale-dependent std::stod).
#pragma once

#include <string_view>
#include <vector>

#include "meshpost/io.h"

namespace CLI {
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

}  // namespace meshpost::cli
