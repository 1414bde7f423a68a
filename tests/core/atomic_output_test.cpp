// SPDX-License-Identifier: Apache-2.0
// Where atomic writes go (src/core/atomic_file.h): a regular file is replaced by a
// renamed temporary; a symbolic link is followed and stays a link; a FIFO or a
// character device is written in place (renaming over /dev/null would replace the
// device); a socket is refused with nothing written. Both writers are checked:
// write_files_atomically (whole buffers) and AtomicOutput (streams).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "io_helpers.h"

namespace meshpost::detail {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

const std::vector<std::uint8_t> kBytes = {'m', 'e', 's', 'h', '\n'};

Status write_buffer(const fs::path& target) {
    const PendingFile f{target, kBytes};
    return write_files_atomically(std::span(&f, 1));
}

Status write_stream(const fs::path& target) {
    auto out = AtomicOutput::open(target);
    if (!out) return std::move(out).error();
    if (::write(out->fd(), kBytes.data(), kBytes.size()) != ssize_t(kBytes.size()))
        return make_error(ErrorCode::Io, "short write");
    return out->commit();
}

using Writer = Status (*)(const fs::path&);

class AtomicOutputTarget : public ::testing::TestWithParam<Writer> {};

TEST_P(AtomicOutputTarget, ASymbolicLinkIsFollowedAndStaysALink) {
    const TempDir dir;
    const fs::path target = dir.path / "target.glb", link = dir.path / "link.glb";
    std::ofstream(target) << "old";
    fs::create_symlink("target.glb", link);
    ASSERT_TRUE(GetParam()(link));
    EXPECT_TRUE(fs::is_symlink(link));
    EXPECT_EQ(slurp(target), "mesh\n");
    // A link to nothing makes the file it names, as `> link` would.
    const fs::path dangling = dir.path / "dangling.glb";
    fs::create_symlink("sub/../made.glb", dangling);
    fs::create_directory(dir.path / "sub");
    ASSERT_TRUE(GetParam()(dangling));
    EXPECT_TRUE(fs::is_symlink(dangling));
    EXPECT_EQ(slurp(dir.path / "made.glb"), "mesh\n");
    // Only the two files and the links: no temporary left behind.
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path)) ++n;
    EXPECT_EQ(n, 5u);
}

TEST_P(AtomicOutputTarget, AFifoIsWrittenInPlace) {
    const TempDir dir;
    const fs::path fifo = dir.path / "out.fifo";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    // The read end is opened first (non-blocking, then blocking), so the writer's
    // open does not wait and a writer that replaced the FIFO leaves an empty read.
    const int rd = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
    ASSERT_GE(rd, 0);
    ::fcntl(rd, F_SETFL, ::fcntl(rd, F_GETFL) & ~O_NONBLOCK);
    const Status st = GetParam()(fifo);
    std::string got;
    char buf[64];
    for (ssize_t n; (n = ::read(rd, buf, sizeof buf)) > 0;) got.append(buf, std::size_t(n));
    ::close(rd);
    ASSERT_TRUE(st) << st.error().to_string();
    EXPECT_EQ(got, "mesh\n");
    struct stat s {};
    ASSERT_EQ(::lstat(fifo.c_str(), &s), 0);
    EXPECT_TRUE(S_ISFIFO(s.st_mode)) << "the FIFO was replaced";
}

// A character device like /dev/null, made in a temporary folder (never the real
// /dev/null: a writer that replaced it would break every process on the machine).
TEST_P(AtomicOutputTarget, ACharacterDeviceStaysADevice) {
    const TempDir dir;
    const fs::path dev = dir.path / "null";
    if (::mknod(dev.c_str(), S_IFCHR | 0666, ::makedev(1, 3)) != 0)
        GTEST_SKIP() << "cannot make a device node here (needs root): " << std::strerror(errno);
    ASSERT_TRUE(GetParam()(dev));
    struct stat s {};
    ASSERT_EQ(::lstat(dev.c_str(), &s), 0);
    EXPECT_TRUE(S_ISCHR(s.st_mode)) << "the device was replaced by a file";
}

TEST_P(AtomicOutputTarget, ASocketIsRefusedNamingIt) {
    const TempDir dir;
    const fs::path sock = dir.path / "out.sock";
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    ASSERT_LT(sock.string().size(), sizeof addr.sun_path);
    std::strcpy(addr.sun_path, sock.c_str());
    ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
    const Status st = GetParam()(sock);
    ::close(fd);
    ASSERT_FALSE(st);
    EXPECT_NE(st.error().to_string().find(sock.string()), std::string::npos);
    EXPECT_NE(st.error().message.find("not a file"), std::string::npos) << st.error().message;
    struct stat s {};
    ASSERT_EQ(::lstat(sock.c_str(), &s), 0);
    EXPECT_TRUE(S_ISSOCK(s.st_mode));
}

// A replaced file keeps its permission bits (a private file stays private), a new
// one gets 0666 less the umask, and a name of up to 255 bytes can be written (the
// temporary's name is cut to fit).
TEST_P(AtomicOutputTarget, ModesAndLongNames) {
    const TempDir dir;
    const fs::path priv = dir.path / "priv.obj";
    std::ofstream(priv) << "old";
    fs::permissions(priv, fs::perms::owner_read | fs::perms::owner_write);
    ASSERT_TRUE(GetParam()(priv));
    EXPECT_EQ(fs::status(priv).permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write);
    const mode_t old_mask = ::umask(077);
    const Status st = GetParam()(dir.path / "new.obj");
    ::umask(old_mask);
    ASSERT_TRUE(st);
    EXPECT_EQ(fs::status(dir.path / "new.obj").permissions() & fs::perms::all,
              fs::perms::owner_read | fs::perms::owner_write);
    const fs::path long_name = dir.path / (std::string(251, 'a') + ".obj");
    const Status lst = GetParam()(long_name);
    ASSERT_TRUE(lst) << lst.error().to_string();
    EXPECT_EQ(slurp(long_name), "mesh\n");
}

INSTANTIATE_TEST_SUITE_P(Writers, AtomicOutputTarget,
                         ::testing::Values(&write_buffer, &write_stream),
                         [](const auto& param) { return param.index == 0 ? "Buffer" : "Stream"; });

}  // namespace
}  // namespace meshpost::detail
