// SPDX-License-Identifier: Apache-2.0
// The README's example commands, run as written on the bundled example, so that the
// README cannot drift from the tool: every ```sh block that follows the line
// "<!-- run by tests/cli/readme_test.cpp -->" runs in a fresh directory holding
// fixtures/examples/knot.obj, with `meshpost` on PATH, and must exit 0.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io_helpers.h"

namespace meshpost::test {
namespace {

std::vector<std::string> readme_blocks() {
    std::ifstream in(std::string(MESHPOST_SOURCE_DIR) + "/README.md");
    std::vector<std::string> blocks;
    std::string line;
    bool marked = false, inside = false;
    std::string block;
    while (std::getline(in, line)) {
        if (inside) {
            if (line == "```") {
                blocks.push_back(block);
                inside = false;
                block.clear();
            } else {
                block += line + "\n";
            }
            continue;
        }
        if (line == "<!-- run by tests/cli/readme_test.cpp -->") {
            marked = true;
            continue;
        }
        if (marked && line == "```sh") inside = true;
        marked = false;
    }
    return blocks;
}

TEST(Readme, ExampleCommandsRunOnTheBundledExample) {
    const std::vector<std::string> blocks = readme_blocks();
    ASSERT_GE(blocks.size(), 3u) << "the README's marked example blocks";
    const TempDir d;
    fs::create_directories(d.path / "fixtures" / "examples");
    fs::create_directories(d.path / "bin");
    fs::copy_file(fs::path(MESHPOST_FIXTURES_DIR) / "examples" / "knot.obj",
                  d.path / "fixtures" / "examples" / "knot.obj");
    fs::create_symlink(MESHPOST_CLI, d.path / "bin" / "meshpost");
    std::size_t commands = 0;
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        const fs::path script = d.path / ("block" + std::to_string(b) + ".sh");
        std::ofstream(script) << "set -e\n" << blocks[b];
        for (const char c : blocks[b]) commands += c == '\n';
        const std::string cmd = "cd '" + d.path.string() + "' && PATH='" +
                                (d.path / "bin").string() + ":'\"$PATH\" sh '" + script.string() +
                                "' >'" + (d.path / "out.txt").string() + "' 2>&1";
        const int st = std::system(cmd.c_str());
        const std::ifstream o(d.path / "out.txt");
        std::stringstream out;
        out << o.rdbuf();
        EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "README block " << b << ":\n"
                                                           << blocks[b] << "output:\n"
                                                           << out.str();
    }
    EXPECT_GE(commands, 8u);
    // What the commands say they make.
    for (const char* f : {"knot.glb", "knot.obj", "knot.wrz", "refined/sub/knot.glb", "report.json",
                          "knot-draco.glb", "knot-sharp.x3d"})
        EXPECT_TRUE(fs::exists(d.path / f)) << f;
}

// The summary line the README quotes is the one `refine knot.obj -o knot.glb`
// prints (but for the seconds).
TEST(Readme, QuotedSummaryLineIsTheToolsOwn) {
    const std::ifstream in(std::string(MESHPOST_SOURCE_DIR) + "/README.md");
    std::stringstream text;
    text << in.rdbuf();
    const std::string readme = text.str();
    const std::string start = "`fixtures/examples/knot.obj (";
    const auto a = readme.find(start);
    ASSERT_NE(a, std::string::npos) << "the README quotes a summary line";
    const auto b = readme.find('`', a + 1);
    ASSERT_NE(b, std::string::npos);
    const std::string quoted = readme.substr(a + 1, b - a - 1);
    const TempDir d;
    fs::create_directories(d.path / "fixtures" / "examples");
    fs::copy_file(fs::path(MESHPOST_FIXTURES_DIR) / "examples" / "knot.obj",
                  d.path / "fixtures" / "examples" / "knot.obj");
    const std::string cmd = "cd '" + d.path.string() +
                            "' && LC_ALL=C.UTF-8 " MESHPOST_CLI
                            " refine fixtures/examples/knot.obj -o knot.glb 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    ASSERT_NE(p, nullptr);
    std::string out;
    char buf[512];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    ASSERT_EQ(::pclose(p), 0) << out;
    // Up to " in <seconds> s".
    auto upto_time = [](const std::string& s) { return s.substr(0, s.rfind(" in ")); };
    EXPECT_EQ(upto_time(out.substr(0, out.find('\n'))), upto_time(quoted)) << out;
}

}  // namespace
}  // namespace meshpost::test
