// SPDX-License-Identifier: Apache-2.0
// The progress line's printer (cli/progress.h) in process, into a file instead of
// the terminal: each phase's text, the bytes written during the write phase, the
// line cleared at the end, and nothing at all when it is disabled (not a TTY).
#include "cli/progress.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace meshpost::cli {
namespace {

std::string contents(std::FILE* f) {
    std::fflush(f);
    std::rewind(f);
    std::string s;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) s.append(buf, n);
    return s;
}

void wait_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

TEST(Progress, ShowsEachPhaseAndClearsTheLineAtTheEnd) {
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    {
        Progress p(0, /*enabled=*/true, "levels", f);
        p.phase("reading big.ply", 8'300'000);  // large: printed at once
        EXPECT_NE(contents(f).find("reading big.ply (8.3 MB)"), std::string::npos);
        std::fseek(f, 0, SEEK_END);
        p.add_total(3);
        p.phase("", 0);
        p.tick();
        wait_ms(1400);  // the line first shows after a second
        p.tick();
        wait_ms(400);
        p.phase("writing out.glb", 0);
        // 2 MB through write(2) while the write phase is on.
        std::FILE* sink = std::fopen("/dev/null", "w");
        ASSERT_NE(sink, nullptr);
        std::setvbuf(sink, nullptr, _IONBF, 0);
        const std::vector<char> block(1 << 20, 'x');
        for (int i = 0; i < 2; ++i) std::fwrite(block.data(), 1, block.size(), sink);
        std::fclose(sink);
        wait_ms(500);
    }
    const std::string s = contents(f);
    std::fclose(f);
    // The level in progress, after the bar of those done (one, then two of three).
    EXPECT_NE(s.find("refining [##########                    ] level 2/3"), std::string::npos)
        << s;
    EXPECT_NE(s.find("refining [####################          ] level 3/3"), std::string::npos)
        << s;
    EXPECT_EQ(s.find("level 1/3"), std::string::npos) << "level 1 was done before the line showed";
    const auto w = s.find("writing out.glb: ");
    ASSERT_NE(w, std::string::npos) << s;
    if (Progress::bytes_written()) {
        double mb = 0;
        ASSERT_EQ(std::sscanf(s.c_str() + s.rfind("writing out.glb: ") + 17, "%lf MB written", &mb),
                  1)
            << s;
        EXPECT_GE(mb, 2.0) << s;
    }
    EXPECT_EQ(s.substr(s.size() - 4), "\r\033[K") << "cleared at the end";
}

// GLB and Draco are encoded in memory and written at the end: until bytes flow the
// write phase says "encoding" and how long it has taken, not a frozen "0.0 MB
// written" (review of issue 25).
TEST(Progress, WritePhaseSaysEncodingUntilTheBytesFlow) {
    if (!Progress::bytes_written()) GTEST_SKIP() << "no /proc/self/io here";
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    {
        Progress p(0, /*enabled=*/true, "levels", f);
        p.phase("writing out.glb", 0);
        wait_ms(2300);  // shown after a second, then every 200 ms: nothing written yet
        const std::string s = contents(f);
        std::fseek(f, 0, SEEK_END);
        EXPECT_NE(s.find("writing out.glb: encoding (1s)"), std::string::npos) << s;
        EXPECT_EQ(s.find("MB written"), std::string::npos) << s;
        std::FILE* sink = std::fopen("/dev/null", "w");
        ASSERT_NE(sink, nullptr);
        std::setvbuf(sink, nullptr, _IONBF, 0);
        const std::vector<char> block(1 << 20, 'x');
        std::fwrite(block.data(), 1, block.size(), sink);
        std::fclose(sink);
        wait_ms(500);
    }
    const std::string s = contents(f);
    std::fclose(f);
    double mb = 0;
    const auto at = s.rfind("writing out.glb: ");
    ASSERT_NE(at, std::string::npos) << s;
    ASSERT_EQ(std::sscanf(s.c_str() + at + 17, "%lf MB written", &mb), 1) << s;
    EXPECT_GE(mb, 1.0) << s;
    EXPECT_LT(mb, 1.1) << "the line's own bytes are not counted: " << s;
}

// Standard output is counted by the caller: once it starts, the bytes show (a
// slow reader of the pipe keeps them at 0.0 MB, which is then true).
TEST(Progress, CountedWritesShowTheirBytesAtOnce) {
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    {
        Progress p(0, /*enabled=*/true, "levels", f);
        p.phase("writing -", 0);
        p.wrote(0);
        wait_ms(1400);
    }
    const std::string s = contents(f);
    std::fclose(f);
    EXPECT_NE(s.find("writing -: 0.0 MB written"), std::string::npos) << s;
    EXPECT_EQ(s.find("encoding"), std::string::npos) << s;
}

TEST(Progress, DisabledPrintsNothing) {
    std::FILE* f = std::tmpfile();
    ASSERT_NE(f, nullptr);
    {
        Progress p(2, /*enabled=*/false, "files", f);
        p.phase("reading big.ply", 100'000'000);
        p.start();
        p.tick();
        wait_ms(1300);
        p.phase("writing x", 0);
        wait_ms(300);
    }
    EXPECT_EQ(contents(f), "");
    std::fclose(f);
}

TEST(Progress, BytesWrittenGrowsWithWrites) {
    const auto before = Progress::bytes_written();
    if (!before) GTEST_SKIP() << "no /proc/self/io here";
    std::FILE* sink = std::fopen("/dev/null", "w");
    ASSERT_NE(sink, nullptr);
    std::setvbuf(sink, nullptr, _IONBF, 0);
    const std::vector<char> block(1 << 20, 'x');
    std::fwrite(block.data(), 1, block.size(), sink);
    std::fclose(sink);
    const auto after = Progress::bytes_written();
    ASSERT_TRUE(after);
    EXPECT_GE(*after - *before, block.size());
}

}  // namespace
}  // namespace meshpost::cli
