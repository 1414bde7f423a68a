// SPDX-License-Identifier: Apache-2.0
// open_input_file (src/core/atomic_file.h), the checks every input file gets, and
// its two users: read_file (whole files, e.g. glTF's external buffers) and
// file_source (the streaming readers) fail in the same words, and no descriptor is
// left open on an error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/atomic_file.h"
#include "io/bytes/byte_source.h"

namespace meshpost::detail {
namespace {

namespace fs = std::filesystem;

std::size_t open_fds() {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/self/fd")) ++n;
    return n;
}

class OpenInputFile : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("meshpost_input_file_" + std::to_string(::getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::create_directories(dir_);
        std::ofstream(dir_ / "ten.bin", std::ios::binary) << "0123456789";
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

// The message of both users for `path`, or "" when both succeed.
std::string both_fail_alike(const fs::path& path, std::uint64_t max_bytes, ErrorCode code) {
    auto whole = read_file(path, max_bytes);
    auto stream = file_source(path, max_bytes);
    EXPECT_FALSE(whole);
    EXPECT_FALSE(stream);
    if (whole || stream) return "";
    EXPECT_EQ(whole.error().code, code);
    EXPECT_EQ(whole.error().to_string(), stream.error().to_string());
    return whole.error().to_string();
}

TEST_F(OpenInputFile, ARegularFileOpensWithItsSize) {
    auto in = open_input_file(dir_ / "ten.bin", 10);
    ASSERT_TRUE(in) << in.error().to_string();
    EXPECT_TRUE(in->regular);
    EXPECT_EQ(in->size, 10u);
    EXPECT_EQ(::close(in->fd), 0);
    auto data = read_file(dir_ / "ten.bin", 10);
    ASSERT_TRUE(data);
    EXPECT_EQ(std::string(data->begin(), data->end()), "0123456789");
}

TEST_F(OpenInputFile, MissingDirectoryAndTooLargeFailTheSameWayInBothUsersWithoutLeaks) {
    const std::size_t before = open_fds();
    const std::string missing = both_fail_alike(dir_ / "none.obj", 100, ErrorCode::Io);
    EXPECT_NE(missing.find("none.obj: error[IO]: cannot open: No such file"), std::string::npos)
        << missing;
    const std::string directory = both_fail_alike(dir_, 100, ErrorCode::Io);
    EXPECT_NE(directory.find("error[IO]: is a directory"), std::string::npos) << directory;
    const std::string large = both_fail_alike(dir_ / "ten.bin", 9, ErrorCode::LimitExceeded);
    EXPECT_NE(large.find("input is 10 bytes, over the limit of 9 (raise it with "
                         "--max-input-bytes)"),
              std::string::npos)
        << large;
    EXPECT_EQ(open_fds(), before);
}

}  // namespace
}  // namespace meshpost::detail
