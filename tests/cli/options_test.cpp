// SPDX-License-Identifier: Apache-2.0
// The command line's options and error messages, run in process (cli::run).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "cli/in_process.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

const std::string kKnot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";

TEST(CliOptions, VersionNamesTheTool) {
    const CliResult r = run_cli({"--version"});
    EXPECT_EQ(r.code, 0);
    EXPECT_TRUE(contains(r.out, "meshpost 0.")) << r.out;
}

TEST(CliOptions, UnknownOptionIsAUsageError) {
    const TempDir d;
    const CliResult r =
        run_cli({"refine", kKnot, "-o", (d.path / "k.obj").string(), "--no-such-option"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "--no-such-option")) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d.path / "k.obj"));
}

TEST(CliOptions, OutOfRangeLevelsNameTheOption) {
    const TempDir d;
    const CliResult r = run_cli({"refine", kKnot, "-o", (d.path / "k.obj").string(), "-l", "9"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "--levels")) << r.err;
}

TEST(CliOptions, OutputAndOutDirTogetherAreRefused) {
    const TempDir d;
    const CliResult r = run_cli({"convert", kKnot, "-o", (d.path / "k.obj").string(), "--out-dir",
                                 (d.path / "b").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "give -o or --out-dir, not both")) << r.err;
}

TEST(CliOptions, ConvertWritesTheFileAndASummary) {
    const TempDir d;
    const std::string out = (d.path / "k.ply").string();
    const CliResult r = run_cli({"convert", kKnot, "-o", out});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(out));
    EXPECT_TRUE(contains(r.err, "knot.obj")) << r.err;
    EXPECT_TRUE(r.out.empty()) << "stdout stays clean: " << r.out;
}

}  // namespace
}  // namespace meshpost::test
