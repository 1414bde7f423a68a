// SPDX-License-Identifier: Apache-2.0
// The command-line tool's core, callable from tests: parses arguments, runs the
// subcommand and returns the process exit code.
#pragma once

namespace meshpost::cli {

/// Exit codes (documented in README): 0 done, 1 input could not be read or
/// decoded, 2 usage, 3 unsupported content, 4 output could not be written,
/// 5 a limit was hit, 70 internal error.
enum ExitCode : int {
    kExitOk = 0,
    kExitInput = 1,
    kExitUsage = 2,
    kExitUnsupported = 3,
    kExitOutput = 4,
    kExitLimit = 5,
    kExitInternal = 70,
};

int run(int argc, char** argv);

}  // namespace meshpost::cli
