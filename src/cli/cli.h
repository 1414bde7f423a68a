// SPDX-License-Identifier: Apache-2.0
// The command-line tool's core, callable from tests: parses arguments, runs the
// subcommand and returns the process exit code.
#pragma once

namespace meshpost::cli {

/// Exit codes (documented in README and the man page): 0 done, 1 input could not be
/// read or decoded, 2 usage, 3 unsupported content, 4 output could not be written,
/// 5 a limit was hit, 6 --strict refused a repair, loss or warning (error[STRICT]),
/// 70 internal error.
enum ExitCode : int {
    kExitOk = 0,
    kExitInput = 1,
    kExitUsage = 2,
    kExitUnsupported = 3,
    kExitOutput = 4,
    kExitLimit = 5,
    kExitStrict = 6,
    kExitInternal = 70,
};

int run(int argc, char** argv);

}  // namespace meshpost::cli
