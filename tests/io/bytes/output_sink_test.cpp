// SPDX-License-Identifier: Apache-2.0
// io/bytes/output_sink.h: the fixed-buffer sink gives the same bytes as building
// the whole text in one string, whatever the buffer size and however the pieces
// fall on its boundaries; a failed write is reported, never silently dropped. The
// streaming VRML/X3D writers give the same bytes into a file, into memory and
// through a tiny buffer, on every fixture and the shared VRML/X3D models.
#include "io/bytes/output_sink.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "io/formats.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

using detail::FdSink;
using detail::OutputSink;
using detail::VectorSink;

// The same random sequence of pieces into a std::string (the old way) and into sink.
std::string feed(OutputSink& sink, unsigned seed) {
    std::mt19937 rng(seed);
    std::string ref;
    char buf[64];
    for (int i = 0; i < 20000; ++i) {
        switch (rng() % 6) {
            case 0: {
                const float v = std::uniform_real_distribution<float>(-1e6f, 1e6f)(rng);
                ref.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
                sink.number(v);
                break;
            }
            case 1: {
                const double v = std::uniform_real_distribution<double>(-1, 1)(rng) * 1e-7;
                ref.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
                sink.number(v);
                break;
            }
            case 2: {
                const auto v = static_cast<std::int64_t>(rng()) - (1ll << 31);
                ref.append(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
                sink.number(v);
                break;
            }
            case 3: {
                const std::string piece(rng() % 300, static_cast<char>('a' + rng() % 26));
                ref += piece;
                sink.append(piece);
                break;
            }
            case 4: {
                const std::size_t n = rng() % 90;
                ref.append(n, ' ');
                sink.append(n, ' ');
                break;
            }
            default:
                ref.push_back('\n');
                sink.push_back('\n');
        }
    }
    return ref;
}

TEST(OutputSink, SameBytesAsOneStringForAnyBufferSize) {
    for (const std::size_t buffer : {64u, 100u, 4096u, 1u << 20}) {
        std::vector<std::uint8_t> out;
        VectorSink sink(out, buffer);
        const std::string ref = feed(sink, 7);
        EXPECT_EQ(sink.size(), ref.size());
        ASSERT_TRUE(sink.flush());
        EXPECT_EQ(std::string(out.begin(), out.end()), ref) << "buffer " << buffer;
    }
}

TEST(OutputSink, FdSinkWritesEverythingToTheFile) {
    const TempDir d;
    const fs::path p = d.path / "out.txt";
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    std::string ref;
    {
        FdSink sink(fd);
        ref = feed(sink, 11);
        ASSERT_TRUE(sink.flush());
    }
    ::close(fd);
    std::ifstream in(p, std::ios::binary);
    const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(got, ref);
}

TEST(OutputSink, RejectsAFailedWriteAndKeepsTheError) {
    const TempDir d;
    const fs::path p = d.path / "out.txt";
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ::setenv("MESHPOST_FAIL_WRITE_AFTER", "5000", 1);
    {
        FdSink sink(fd);
        ::unsetenv("MESHPOST_FAIL_WRITE_AFTER");
        feed(sink, 3);
        errno = 0;
        EXPECT_FALSE(sink.flush());
        EXPECT_FALSE(sink.ok());
    }
    ::close(fd);
    EXPECT_EQ(fs::file_size(p), 5000u);
    // A closed descriptor fails too.
    FdSink bad(-1);
    bad.append(std::string(10, 'x'));
    EXPECT_FALSE(bad.flush());
}

// Every VRML/X3D input we have: our fixtures and the shared corpus.
std::vector<fs::path> vrml_inputs() {
    std::vector<fs::path> out;
    const fs::path fixtures = MESHPOST_FIXTURES_DIR;
    for (const char* dir : {"wrl", "x3d", "examples"})
        for (const auto& e : fs::directory_iterator(fixtures / dir))
            if (e.is_regular_file()) out.push_back(e.path());
    if (fs::exists(kModels / "vrml-x3d-corpus"))
        for (const auto& e : fs::recursive_directory_iterator(kModels / "vrml-x3d-corpus")) {
            const std::string ext = e.path().extension().string();
            if (e.is_regular_file() && (ext == ".wrl" || ext == ".x3d" || ext == ".x3dv"))
                out.push_back(e.path());
        }
    return out;
}

TEST(OutputSink, VrmlWritersGiveTheSameBytesStreamedAndInMemory) {
    std::size_t compared = 0;
    for (const fs::path& in : vrml_inputs()) {
        auto decoded = read_scene(in);
        if (!decoded) continue;  // the corpus holds files we reject on purpose
        for (const Format f : {Format::Vrml, Format::X3dv, Format::X3d}) {
            WriteOptions wo;
            wo.format = f;
            Diagnostics diags;
            auto memory = encode_scene(decoded->scene, wo, diags);
            ASSERT_TRUE(memory) << in;
            std::vector<std::uint8_t> tiny;
            {
                VectorSink sink(tiny, 64);
                Diagnostics d2;
                ASSERT_TRUE(detail::write_vrml_to(decoded->scene, f, wo, d2, sink)) << in;
                ASSERT_TRUE(sink.flush());
            }
            EXPECT_EQ(tiny, *memory) << in << " format " << int(f);
            const TempDir d;
            const fs::path out = d.path / (std::string("out.") + (f == Format::Vrml   ? "wrl"
                                                                  : f == Format::X3dv ? "x3dv"
                                                                                      : "x3d"));
            ASSERT_TRUE(write_scene(decoded->scene, out, wo)) << in;
            std::ifstream file(out, std::ios::binary);
            const std::vector<std::uint8_t> streamed((std::istreambuf_iterator<char>(file)),
                                                     std::istreambuf_iterator<char>());
            EXPECT_EQ(streamed, *memory) << in << " format " << int(f);
            ++compared;
        }
    }
    EXPECT_GT(compared, 30u);
}

}  // namespace
}  // namespace meshpost::test
