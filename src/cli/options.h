// SPDX-License-Identifier: Apache-2.0
// Option groups shared by the subcommands: every command that reads a mesh takes
// the limit options its limit messages name (--max-input-bytes, ...).
#pragma once

#include "meshpost/io.h"

namespace CLI {
class App;
}

namespace meshpost::cli {

/// --max-input-bytes, --max-inflated-bytes, --max-faces, --max-vertices, --max-depth,
/// --max-decode-memory, --max-decode-seconds, --no-decode-isolation.
void add_limit_options(CLI::App& cmd, Limits& limits);

}  // namespace meshpost::cli
