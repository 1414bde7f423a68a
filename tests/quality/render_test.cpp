// SPDX-License-Identifier: Apache-2.0
// render() and the PNG encoder: right size, decodable, not all background.
#include "meshpost/experiment/render.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>

#include "helpers.h"
#include "io_helpers.h"

namespace meshpost {
namespace {

std::uint32_t be32(const std::uint8_t* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           p[3];
}

/// Decodes what encode_png writes (one IDAT, filter 0 rows), checking every CRC.
Image decode_own_png(const std::vector<std::uint8_t>& png) {
    Image img;
    static const std::uint8_t kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    EXPECT_GE(png.size(), 8u);
    EXPECT_EQ(std::memcmp(png.data(), kSig, 8), 0);
    std::vector<std::uint8_t> idat;
    for (std::size_t at = 8; at + 12 <= png.size();) {
        const std::uint32_t len = be32(&png[at]);
        const std::string type(reinterpret_cast<const char*>(&png[at + 4]), 4);
        EXPECT_LE(at + 12 + len, png.size());
        const auto crc = crc32(0L, &png[at + 4], len + 4);
        EXPECT_EQ(crc, be32(&png[at + 8 + len])) << type;
        if (type == "IHDR") {
            img.width = be32(&png[at + 8]);
            img.height = be32(&png[at + 12]);
            EXPECT_EQ(png[at + 16], 8);  // bit depth
            EXPECT_EQ(png[at + 17], 2);  // RGB
        } else if (type == "IDAT") {
            idat.insert(idat.end(), png.begin() + static_cast<std::ptrdiff_t>(at + 8),
                        png.begin() + static_cast<std::ptrdiff_t>(at + 8 + len));
        }
        at += 12 + len;
    }
    const std::size_t row = std::size_t{img.width} * 3 + 1;
    std::vector<std::uint8_t> raw(row * img.height);
    uLongf n = static_cast<uLongf>(raw.size());
    EXPECT_EQ(uncompress(raw.data(), &n, idat.data(), static_cast<uLong>(idat.size())), Z_OK);
    EXPECT_EQ(n, raw.size());
    for (std::uint32_t y = 0; y < img.height; ++y) {
        EXPECT_EQ(raw[y * row], 0);
        img.rgb.insert(img.rgb.end(), raw.begin() + static_cast<std::ptrdiff_t>(y * row + 1),
                       raw.begin() + static_cast<std::ptrdiff_t>((y + 1) * row));
    }
    return img;
}

std::size_t count_not(const Image& img, std::array<std::uint8_t, 3> c) {
    std::size_t n = 0;
    for (std::uint32_t y = 0; y < img.height; ++y)
        for (std::uint32_t x = 0; x < img.width; ++x) n += img.pixel(x, y) != c;
    return n;
}

TEST(Render, PngHasTheRightSizeAndIsNotAllBackground) {
    RenderOptions o;
    o.width = 160;
    o.height = 120;
    o.view = {1, 0.5, 2};
    const Image img = render(test::torus(24, 12), o).value();
    ASSERT_EQ(img.rgb.size(), 160u * 120u * 3u);
    const auto png = encode_png(img).value();
    const Image back = decode_own_png(png);
    EXPECT_EQ(back.width, 160u);
    EXPECT_EQ(back.height, 120u);
    EXPECT_EQ(back.rgb, img.rgb);
    const std::size_t covered = count_not(back, o.background);
    EXPECT_GT(covered, 160u * 120u / 10);  // the torus fills a good part
    EXPECT_LT(covered, 160u * 120u);       // but not all of it
    EXPECT_EQ(back.pixel(0, 0), o.background);
    std::size_t middle_row = 0;
    for (std::uint32_t x = 0; x < 160; ++x) middle_row += back.pixel(x, 60) != o.background;
    EXPECT_GT(middle_row, 20u);
}

TEST(Render, WireframeDrawsEdges) {
    RenderOptions o;
    o.width = o.height = 100;
    const Mesh m = test::icosphere(1);
    const Image plain = render(m, o).value();
    o.wireframe = true;
    const Image wired = render(m, o).value();
    EXPECT_EQ(count_not(plain, o.wire), plain.width * plain.height);  // no wire colour without it
    EXPECT_GT(count_not(wired, o.background) - count_not(wired, o.wire), 0u);
    EXPECT_GT(plain.width * plain.height - count_not(wired, o.wire), 200u);
}

TEST(Render, HiddenSurfacesAreHidden) {
    // A small quad in front of a big one: the front one's shade wins where both are.
    Mesh m;
    m.positions = {{-1, -1, 0},        {1, -1, 0},           {1, 1, 0},
                   {-1, 1, 0},         {-0.2f, -0.2f, 0.5f}, {0.2f, -0.2f, 0.5f},
                   {0.2f, 0.2f, 0.5f}, {-0.2f, 0.2f, 0.5f}};
    // The front quad tilted so that it shades differently.
    m.positions[6].z = m.positions[7].z = 0.9f;
    m.indices = {4, 5, 6, 4, 6, 7, 0, 1, 2, 0, 2, 3};
    RenderOptions o;
    o.width = o.height = 64;
    const Image img = render(m, o).value();
    const Image back_only = render(Mesh{m.positions, {0, 1, 2, 0, 2, 3}, {}, {}}, o).value();
    EXPECT_NE(img.pixel(32, 32), back_only.pixel(32, 32));
    EXPECT_EQ(img.pixel(4, 32), back_only.pixel(4, 32));
}

TEST(Render, RejectsBadOptions) {
    RenderOptions o;
    o.width = 0;
    EXPECT_EQ(render(test::cube(), o).error().code, ErrorCode::Usage);
    o.width = 10;
    o.view = {0, 1, 0};
    EXPECT_EQ(render(test::cube(), o).error().code, ErrorCode::Usage);
}

TEST(Render, SideBySideAndWritePng) {
    RenderOptions o;
    o.width = 30;
    o.height = 20;
    const Image a = render(test::cube(), o).value();
    const Image b = render(test::tetrahedron(), o).value();
    const Image both = side_by_side(std::vector<Image>{a, b}, 4);
    EXPECT_EQ(both.width, 64u);
    EXPECT_EQ(both.height, 20u);
    const test::TempDir dir;
    ASSERT_TRUE(write_png(both, dir.path / "x.png").has_value());
    const Image back = decode_own_png(test::read_bytes(dir.path / "x.png"));
    EXPECT_EQ(back.rgb, both.rgb);
}

TEST(RenderCli, WritesThePng) {
    const test::TempDir dir;
    ASSERT_TRUE(write_scene(Scene::from_mesh(test::torus(16, 8)), dir.path / "t.off").has_value());
    const auto r = test::run(
        std::string(MESHPOST_CLI) + " render " + test::quote(dir.path / "t.off") + " -o " +
        test::quote(dir.path / "t.png") + " --wireframe --view 0,1,1 --size 90x70");
    ASSERT_EQ(r.status, 0);
    const Image back = decode_own_png(test::read_bytes(dir.path / "t.png"));
    EXPECT_EQ(back.width, 90u);
    EXPECT_EQ(back.height, 70u);
    EXPECT_GT(count_not(back, {255, 255, 255}), 500u);
}

}  // namespace
}  // namespace meshpost
