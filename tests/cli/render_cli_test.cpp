// SPDX-License-Identifier: Apache-2.0
// `meshpost render` as the review (L9) asked: a key light offset from the view
// (three faces of a cube, three shades), the model filling the frame, base colour
// textures sampled with the texture coordinates, and .jpg written as JPEG (other
// extensions refused). The pictures are read back with libpng/libjpeg
// (decode_image), not with our own encoder's inverse.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <string>

#include "cli/in_process.h"
#include "io_helpers.h"
#include "meshpost/experiment/render.h"

namespace meshpost::test {
namespace {

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

Image picture(const fs::path& p) {
    auto im = decode_image(bytes_of(p));
    EXPECT_TRUE(im) << (im ? "" : im.error().to_string());
    return im ? std::move(im).value() : Image{};
}

bool background(const std::array<std::uint8_t, 3>& c) {
    return c[0] == 255 && c[1] == 255 && c[2] == 255;
}

TEST(RenderCli, CubeSeenFromACornerShowsThreeShadesAndFillsTheFrame) {
    if (!image_format_supported("png")) GTEST_SKIP() << "built without libpng";
    const TempDir d;
    write_text(d.path / "cube.obj", kCubeObj);
    const CliResult r = run_cli({"render", (d.path / "cube.obj").string(), "-o",
                                 (d.path / "c.png").string(), "--view", "1,1,1", "--flat"});
    ASSERT_EQ(r.code, 0) << r.err;
    const Image im = picture(d.path / "c.png");
    ASSERT_EQ(im.width, 800u);
    std::map<std::array<std::uint8_t, 3>, std::size_t> shades;
    std::uint32_t x0 = im.width, x1 = 0, y0 = im.height, y1 = 0;
    std::size_t model = 0;
    for (std::uint32_t y = 0; y < im.height; ++y)
        for (std::uint32_t x = 0; x < im.width; ++x) {
            const auto c = im.pixel(x, y);
            if (background(c)) continue;
            ++shades[c];
            ++model;
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    std::vector<int> big;  // the faces' shades, as the sum of the channels
    for (const auto& [c, n] : shades)
        if (n > model / 10) big.push_back(c[0] + c[1] + c[2]);
    ASSERT_EQ(big.size(), 3u) << "three faces, three shades (headlight: one)";
    // Told apart at a glance: each pair differs by over a tenth of the brightest
    // (the top and the left face once differed by 4 %).
    std::sort(big.begin(), big.end());
    EXPECT_GT(big[1] - big[0], big[2] / 10) << big[0] << " " << big[1] << " " << big[2];
    EXPECT_GT(big[2] - big[1], big[2] / 10) << big[0] << " " << big[1] << " " << big[2];
    // The hexagon is as high as the picture allows (5% margin each side).
    EXPECT_GE(y1 - y0 + 1, 0.88 * im.height) << y0 << ".." << y1;
    EXPECT_LT(y1 - y0 + 1, im.height);
}

// Panels share the first input's camera; an input far outside its frame is
// framed on its own, with a note, instead of giving a blank panel.
TEST(RenderCli, AnInputOutsideTheFirstsFrameGetsItsOwnAndANote) {
    if (!image_format_supported("png")) GTEST_SKIP() << "built without libpng";
    const TempDir d;
    write_text(d.path / "cube.obj", kCubeObj);
    write_text(d.path / "far.obj", "v 100 0 0\nv 101 0 0\nv 100 1 0\nf 1 2 3\n");
    const CliResult r = run_cli({"render", (d.path / "cube.obj").string(),
                                 (d.path / "far.obj").string(), (d.path / "cube.obj").string(),
                                 "-o", (d.path / "p.png").string(), "--size", "200x200", "--flat"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find((d.path / "far.obj").string() + ": note: framed on its own (outside"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("cube.obj: note"), std::string::npos) << r.err;
    const Image im = picture(d.path / "p.png");
    ASSERT_GE(im.width, 600u);
    const std::uint32_t gap = (im.width - 600) / 2;  // between the panels
    for (std::uint32_t panel = 0; panel < 3; ++panel) {
        std::size_t model = 0;
        const std::uint32_t x0 = panel * (200 + gap);
        for (std::uint32_t y = 0; y < im.height; ++y)
            for (std::uint32_t x = x0; x < x0 + 200; ++x) model += !background(im.pixel(x, y));
        EXPECT_GT(model, 200u * 200u / 4) << "panel " << panel;
    }
}

TEST(RenderCli, BaseColourTextureIsSampledWithTheTextureCoordinates) {
    if (!image_format_supported("png")) GTEST_SKIP() << "built without libpng";
    const TempDir d;
    // 2x2 texture: top row red, green; bottom row blue, yellow.
    Image tex;
    tex.width = tex.height = 2;
    tex.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 0};
    ASSERT_TRUE(write_png(tex, d.path / "checker.png"));
    write_text(d.path / "quad.wrl",
               "#VRML V2.0 utf8\n"
               "Shape {\n"
               "  appearance Appearance { texture ImageTexture { url \"checker.png\" } }\n"
               "  geometry IndexedFaceSet {\n"
               "    coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] }\n"
               "    texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] }\n"
               "    coordIndex [0 1 2 3 -1]\n"
               "  }\n"
               "}\n");
    const CliResult r = run_cli({"render", (d.path / "quad.wrl").string(), "-o",
                                 (d.path / "q.png").string(), "--size", "400x400", "--flat"});
    ASSERT_EQ(r.code, 0) << r.err;
    const Image im = picture(d.path / "q.png");
    ASSERT_EQ(im.width, 400u);
    auto dominant = [&](std::uint32_t x, std::uint32_t y) {
        const auto c = im.pixel(x, y);
        std::string s;
        if (c[0] > 150 && c[1] < 80 && c[2] < 80) s = "red";
        if (c[1] > 150 && c[0] < 80 && c[2] < 80) s = "green";
        if (c[2] > 150 && c[0] < 80 && c[1] < 80) s = "blue";
        if (c[0] > 150 && c[1] > 150 && c[2] < 80) s = "yellow";
        return s + " (" + std::to_string(c[0]) + "," + std::to_string(c[1]) + "," +
               std::to_string(c[2]) + ")";
    };
    // The quad fills the frame: quarter points of the picture are the four texels.
    EXPECT_EQ(dominant(100, 100).rfind("red", 0), 0u) << dominant(100, 100);
    EXPECT_EQ(dominant(300, 100).rfind("green", 0), 0u) << dominant(300, 100);
    EXPECT_EQ(dominant(100, 300).rfind("blue", 0), 0u) << dominant(100, 300);
    EXPECT_EQ(dominant(300, 300).rfind("yellow", 0), 0u) << dominant(300, 300);

    // A texture that is not there: drawn in the plain colour, with a warning.
    fs::remove(d.path / "checker.png");
    const CliResult missing = run_cli({"render", (d.path / "quad.wrl").string(), "-o",
                                       (d.path / "m.png").string(), "--size", "400x400"});
    EXPECT_EQ(missing.code, 0) << missing.err;
    EXPECT_TRUE(contains(missing.err, "checker.png not drawn")) << missing.err;
}

// A textured glTF quad, the 2x2 texture of the test above, with `transform` as the
// KHR_texture_transform of its base colour texture ("" for none). glTF's texture
// coordinates have v down from the image's top: the quad's top-left corner is (0, 0).
void write_gltf_quad(const fs::path& dir, const std::string& transform) {
    Image tex;
    tex.width = tex.height = 2;
    tex.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 0};
    ASSERT_TRUE(write_png(tex, dir / "checker.png"));
    const float pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const float uv[] = {0, 1, 1, 1, 1, 0, 0, 0};
    const float uv1[] = {0.5f, 1, 1, 1, 1, 0, 0.5f, 0};  // TEXCOORD_1: the right column
    const std::uint16_t idx[] = {0, 1, 2, 0, 2, 3};
    {
        std::ofstream bin(dir / "quad.bin", std::ios::binary);
        bin.write(reinterpret_cast<const char*>(pos), sizeof pos);
        bin.write(reinterpret_cast<const char*>(uv), sizeof uv);
        bin.write(reinterpret_cast<const char*>(uv1), sizeof uv1);
        bin.write(reinterpret_cast<const char*>(idx), sizeof idx);
    }
    const std::string ext = transform.empty()
                                ? std::string()
                                : R"(, "extensions": {"KHR_texture_transform": )" + transform + "}";
    write_text(dir / "quad.gltf",
               R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
 "nodes": [{"mesh": 0}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 2}, "indices": 3,
   "material": 0}]}],
 "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0)" +
                   ext + R"(}}}],
 "textures": [{"source": 0, "sampler": 0}], "samplers": [{"magFilter": 9728}],
 "images": [{"uri": "checker.png"}],
 "buffers": [{"uri": "quad.bin", "byteLength": 124}],
 "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                 {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                 {"buffer": 0, "byteOffset": 80, "byteLength": 32},
                 {"buffer": 0, "byteOffset": 112, "byteLength": 12}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                "min": [0, 0, 0], "max": [1, 1, 0]},
               {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
               {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
               {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}]
 )" + (transform.empty() ? std::string() : R"(, "extensionsUsed": ["KHR_texture_transform"])") +
                   "}\n");
}

// The colours at the quarter points of a 400x400 picture of the quad: top-left,
// top-right, bottom-left, bottom-right.
std::string quarters(const Image& im) {
    auto name = [&](std::uint32_t x, std::uint32_t y) {
        const auto c = im.pixel(x, y);
        if (c[0] > 150 && c[1] < 80 && c[2] < 80) return "red";
        if (c[1] > 150 && c[0] < 80 && c[2] < 80) return "green";
        if (c[2] > 150 && c[0] < 80 && c[1] < 80) return "blue";
        if (c[0] > 150 && c[1] > 150 && c[2] < 80) return "yellow";
        return "other";
    };
    return std::string(name(100, 100)) + " " + name(300, 100) + " " + name(100, 300) + " " +
           name(300, 300);
}

// KHR_texture_transform on the base colour texture: uv' = T * R * S * uv (the
// extension's GLSL: R = mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1)), in glTF's own
// coordinates. Before, render drew the texture untransformed.
TEST(RenderCli, KhrTextureTransformIsApplied) {
    if (!image_format_supported("png")) GTEST_SKIP() << "built without libpng";
    const std::pair<std::string, std::string> cases[] = {
        {"", "red green blue yellow"},
        // u' = u / 2 + 1/2: the right column only.
        {R"({"offset": [0.5, 0], "scale": [0.5, 1]})", "green green yellow yellow"},
        // v' = v / 2 + 1/2: the bottom row only.
        {R"({"offset": [0, 0.5], "scale": [1, 0.5]})", "blue yellow blue yellow"},
        // A quarter turn, then offset: u' = 1 - v, v' = u. Top-left (u, v) = (1/4,
        // 1/4) samples (3/4, 1/4): green; top-right (3/4, 1/4) -> (3/4, 3/4): yellow.
        {R"({"rotation": 1.5707963, "offset": [1, 0]})", "green yellow red blue"},
        // The extension's texCoord overrides the slot's: TEXCOORD_1, the right column.
        {R"({"texCoord": 1})", "green green yellow yellow"},
    };
    for (const auto& [transform, expected] : cases) {
        const TempDir d;
        write_gltf_quad(d.path, transform);
        const CliResult r = run_cli({"render", (d.path / "quad.gltf").string(), "-o",
                                     (d.path / "q.png").string(), "--size", "400x400", "--flat"});
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(quarters(picture(d.path / "q.png")), expected) << transform;
    }
}

// The reader itself takes the extension's texCoord as the material's UV set (render
// and the VRML writer read Material::base_color_texcoord).
TEST(RenderCli, TheReaderTakesKhrTextureTransformsTexCoord) {
    for (const auto& [transform, set] : {std::pair<std::string, std::uint32_t>{"", 0},
                                         {R"({"texCoord": 1})", 1},
                                         {R"({"offset": [0.5, 0]})", 0}}) {
        const TempDir d;
        write_gltf_quad(d.path, transform);
        auto decoded = read_scene(d.path / "quad.gltf");
        ASSERT_TRUE(decoded) << decoded.error().to_string();
        ASSERT_EQ(decoded->scene.materials.size(), 1u);
        EXPECT_EQ(decoded->scene.materials[0].base_color_texcoord, set) << transform;
    }
}

TEST(RenderCli, TexturedDuckIsDrawnInItsTextureColours) {
    const fs::path duck = kModels / "glTF-Sample-Assets/Duck/glTF-Draco/Duck.gltf";
    MESHPOST_SKIP_WITHOUT(duck);
    if (!image_format_supported("png")) GTEST_SKIP() << "built without libpng";
    const TempDir d;
    const CliResult r = run_cli(
        {"render", duck.string(), "-o", (d.path / "duck.png").string(), "--size", "300x300"});
    ASSERT_EQ(r.code, 0) << r.err;
    const Image im = picture(d.path / "duck.png");
    double sum[3] = {0, 0, 0};
    std::size_t n = 0;
    for (std::uint32_t y = 0; y < im.height; ++y)
        for (std::uint32_t x = 0; x < im.width; ++x)
            if (const auto c = im.pixel(x, y); !background(c)) {
                for (int k = 0; k < 3; ++k) sum[k] += c[k];
                ++n;
            }
    ASSERT_GT(n, 1000u);
    // DuckCM.png is yellow: red and green well above blue (the plain surface is bluish).
    EXPECT_GT(sum[0] / n, 1.5 * sum[2] / n);
    EXPECT_GT(sum[1] / n, 1.2 * sum[2] / n);
}

TEST(RenderCli, JpgIsWrittenAsJpegAndOtherExtensionsAreRefused) {
    const TempDir d;
    write_text(d.path / "cube.obj", kCubeObj);
    const std::string cube = (d.path / "cube.obj").string();
    const CliResult jpg = run_cli({"render", cube, "-o", (d.path / "c.jpg").string()});
    if (image_format_supported("jpeg")) {
        ASSERT_EQ(jpg.code, 0) << jpg.err;
        const auto b = bytes_of(d.path / "c.jpg");
        ASSERT_GE(b.size(), 3u);
        EXPECT_EQ(b[0], 0xff);
        EXPECT_EQ(b[1], 0xd8);
        const Image im = picture(d.path / "c.jpg");
        EXPECT_EQ(im.width, 800u);
        EXPECT_EQ(im.height, 600u);
    } else {
        EXPECT_EQ(jpg.code, 2);
        EXPECT_TRUE(contains(jpg.err, "no JPEG")) << jpg.err;
    }
    const CliResult bmp = run_cli({"render", cube, "-o", (d.path / "c.bmp").string()});
    EXPECT_EQ(bmp.code, 2);
    EXPECT_TRUE(contains(bmp.err, "known: .png, .jpg, .jpeg")) << bmp.err;
    EXPECT_FALSE(fs::exists(d.path / "c.bmp"));
}

}  // namespace
}  // namespace meshpost::test
