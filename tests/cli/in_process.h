// SPDX-License-Identifier: Apache-2.0
// Runs the meshpost command line in this process, through the CLI library's entry
// point cli::run, and captures what it prints. For options and error messages;
// what needs a process boundary (signals, pipes, fork) stays in cli_test.cpp.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli.h"

namespace meshpost::test {

struct CliResult {
    int code = -1;
    std::string out, err;
};

inline CliResult run_cli(std::vector<std::string> args) {
    args.insert(args.begin(), "meshpost");
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    CliResult r;
    r.code = cli::run(static_cast<int>(args.size()), argv.data());
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
    r.err = testing::internal::GetCapturedStderr();
    r.out = testing::internal::GetCapturedStdout();
    return r;
}

inline bool contains(const std::string& haystack, const std::string& needle) {
    return haystack.find(needle) != std::string::npos;
}

}  // namespace meshpost::test
