// SPDX-License-Identifier: Apache-2.0
// No output replaces a file the run reads: a .gltf output's .bin and images
// beside it against an input's own buffers and images, single and batch; and
// the --out-dir inside an input directory is not walked as input.
#include "cli/read_files.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include "cli/in_process.h"
#include "io/bytes/gzip.h"
#include "io_helpers.h"
#include "meshpost/io.h"

namespace meshpost::test {
namespace {

const std::string kKnot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";

std::string str(const fs::path& p) { return p.string(); }

void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A textured triangle's glTF JSON: its buffer in `bin_uri` (written beside it in
// `dir`), and one image per `image_uris` (dummy PNG bytes), the first one the
// base colour texture.
std::string triangle_json(const fs::path& dir, const std::string& bin_uri,
                          const std::vector<std::string>& image_uris) {
    const float data[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1};
    write_bytes(dir / bin_uri, std::string(reinterpret_cast<const char*>(data), sizeof data));
    std::string images, textures;
    for (std::size_t i = 0; i < image_uris.size(); ++i) {
        // A 1x1 PNG (the readers decode it), its file name after IEND.
        static const unsigned char kPng[] = {
            0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
            0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00,
            0x00, 0x1F, 0x15, 0xC4, 0x89, 0x00, 0x00, 0x00, 0x0A, 0x49, 0x44, 0x41, 0x54, 0x78,
            0x9C, 0x63, 0x00, 0x01, 0x00, 0x00, 0x05, 0x00, 0x01, 0x0D, 0x0A, 0x2D, 0xB4, 0x00,
            0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};
        std::string file = image_uris[i];
        if (const auto at = file.find("%20"); at != std::string::npos) file.replace(at, 3, " ");
        write_bytes(dir / file,
                    std::string(reinterpret_cast<const char*>(kPng), sizeof kPng) + file);
        images += std::string(i ? "," : "") + "{\"uri\":\"" + image_uris[i] + "\"}";
        textures += std::string(i ? "," : "") + "{\"source\":" + std::to_string(i) + "}";
    }
    std::string j = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
                    R"("nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":)"
                    R"({"POSITION":0,"TEXCOORD_0":1})";
    j += image_uris.empty() ? "}]}]," : R"(,"material":0}]}],)";
    j += R"("buffers":[{"uri":")" + bin_uri +
         R"(","byteLength":60}],"bufferViews":[{"buffer":0,"byteLength":36},)"
         R"({"buffer":0,"byteOffset":36,"byteLength":24}],"accessors":[)"
         R"({"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",)"
         R"("min":[0,0,0],"max":[1,1,0]},{"bufferView":1,"componentType":5126,"count":3,)"
         R"("type":"VEC2"}])";
    if (!image_uris.empty())
        j += R"(,"materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],)"
             R"("images":[)" +
             images + "],\"textures\":[" + textures + "]";
    return j + "}";
}

// A GLB with only a JSON chunk (its buffer is an external file).
std::string glb(std::string json) {
    while (json.size() % 4) json += ' ';
    auto u32 = [](std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    return "glTF" + u32(2) + u32(static_cast<std::uint32_t>(20 + json.size())) +
           u32(static_cast<std::uint32_t>(json.size())) + "JSON" + json;
}

// The review's repro: the output's "<stem>.bin" is the input's own buffer.
TEST(CliReadFiles, GltfOutputsBinIsNotTheInputsBuffer) {
    const TempDir d;
    write_bytes(d.path / "truck.gltf", triangle_json(d.path, "truck_data.bin", {}));
    const std::string before = read_bytes(d.path / "truck_data.bin");
    for (const char* command : {"convert", "refine"}) {
        const CliResult r =
            run_cli({command, str(d.path / "truck.gltf"), "-o", str(d.path / "truck_data.gltf")});
        EXPECT_EQ(r.code, 2) << r.err;
        EXPECT_TRUE(contains(r.err, str(d.path / "truck_data.bin") + ", which the output " +
                                        str(d.path / "truck_data.gltf") +
                                        " writes beside it, is the buffer 'truck_data.bin' of "
                                        "the input " +
                                        str(d.path / "truck.gltf")))
            << r.err;
        EXPECT_TRUE(contains(r.err, "--overwrite")) << r.err;
        EXPECT_FALSE(fs::exists(d.path / "truck_data.gltf"));
        EXPECT_EQ(read_bytes(d.path / "truck_data.bin"), before);
    }
    // The main output over the buffer (with --format) is refused too.
    const CliResult m = run_cli({"convert", str(d.path / "truck.gltf"), "-o",
                                 str(d.path / "truck_data.bin"), "--format", "glb"});
    EXPECT_EQ(m.code, 2) << m.err;
    EXPECT_TRUE(contains(m.err, " is the buffer 'truck_data.bin' of the input")) << m.err;
    EXPECT_EQ(read_bytes(d.path / "truck_data.bin"), before);
    // --report over it as well.
    const CliResult rep =
        run_cli({"convert", str(d.path / "truck.gltf"), "-o", str(d.path / "t.glb"), "--report",
                 str(d.path / "truck_data.bin")});
    EXPECT_EQ(rep.code, 2) << rep.err;
    EXPECT_TRUE(contains(rep.err, "--report " + str(d.path / "truck_data.bin") + " is the buffer"))
        << rep.err;
    EXPECT_EQ(read_bytes(d.path / "truck_data.bin"), before);
    // --overwrite allows it: the input is read whole before anything is written.
    const CliResult o = run_cli({"convert", str(d.path / "truck.gltf"), "-o",
                                 str(d.path / "truck_data.gltf"), "--overwrite"});
    EXPECT_EQ(o.code, 0) << o.err;
    EXPECT_TRUE(fs::exists(d.path / "truck_data.gltf"));
}

// An image the output writes beside it ("x_tex.png" for the texture tex.png) is
// another image the input reads.
TEST(CliReadFiles, GltfOutputsImagesAreNotTheInputsImages) {
    const TempDir d;
    write_bytes(d.path / "in.gltf", triangle_json(d.path, "in.bin", {"tex.png", "x_tex.png"}));
    const std::string before = read_bytes(d.path / "x_tex.png");
    const CliResult r = run_cli({"convert", str(d.path / "in.gltf"), "-o", str(d.path / "x.gltf")});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, str(d.path / "x_tex.png") + ", which the output " +
                                    str(d.path / "x.gltf") +
                                    " writes beside it, is the image 'x_tex.png' of the input"))
        << r.err;
    EXPECT_FALSE(fs::exists(d.path / "x.gltf"));
    EXPECT_FALSE(fs::exists(d.path / "x.bin"));
    EXPECT_EQ(read_bytes(d.path / "x_tex.png"), before);
    // Elsewhere it is written, with its image.
    const CliResult ok =
        run_cli({"convert", str(d.path / "in.gltf"), "-o", str(d.path / "y.gltf")});
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_TRUE(fs::exists(d.path / "y_tex.png"));
}

// Numbered image names ("x_image0.png") only count when the writer needs one: an
// input that reads x_image0.png (its buffer, under that name) is no clash for an
// output whose images are plain. (An image named x_image0.png would be: the writer
// keeps a name that has the output's prefix already.)
TEST(CliReadFiles, NumberedImageNamesOnlyWhenNeeded) {
    const TempDir d;
    write_bytes(d.path / "in.gltf", triangle_json(d.path, "x_image0.png", {"tex.png"}));
    const std::string before = read_bytes(d.path / "x_image0.png");
    const CliResult r = run_cli({"convert", str(d.path / "in.gltf"), "-o", str(d.path / "x.gltf")});
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(d.path / "x_tex.png"));
    EXPECT_EQ(read_bytes(d.path / "x_image0.png"), before);
}

// Batch: one input's .gltf output writes the .bin another input (a GLB with an
// external buffer) reads.
TEST(CliReadFiles, BatchOutputsSideFilesAreNotAnotherInputsBuffer) {
    const TempDir d;
    fs::create_directories(d.path / "g");
    write_bytes(d.path / "g" / "t.glb", glb(triangle_json(d.path / "g", "knot.bin", {})));
    const std::string before = read_bytes(d.path / "g" / "knot.bin");
    const CliResult r = run_cli({"convert", str(d.path / "g" / "t.glb"), kKnot, "--out-dir",
                                 str(d.path / "g"), "--to", "gltf"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, str(d.path / "g" / "knot.bin") + ", which the output " +
                                    str(d.path / "g" / "knot.gltf") +
                                    " writes beside it, is the buffer 'knot.bin' of the input " +
                                    str(d.path / "g" / "t.glb")))
        << r.err;
    EXPECT_TRUE(contains(r.err, "another --out-dir")) << r.err;
    EXPECT_EQ(read_bytes(d.path / "g" / "knot.bin"), before);
    EXPECT_FALSE(fs::exists(d.path / "g" / "t.gltf"));
}

// side_files names every file the glTF writer puts beside a .gltf, also when
// image names clash or are not plain.
TEST(CliReadFiles, SideFilesCoverWhatTheGltfWriterWrites) {
    const TempDir d;
    fs::create_directories(d.path / "in");
    write_bytes(d.path / "in" / "in.gltf",
                triangle_json(d.path / "in", "in.bin", {"b%20c.png", "a.png", "a.png"}));
    auto read = read_scene(d.path / "in" / "in.gltf");
    ASSERT_TRUE(read) << read.error().to_string();
    const fs::path out = d.path / "out" / "o.gltf";
    fs::create_directories(out.parent_path());
    ASSERT_TRUE(write_scene(read->scene, out));
    const auto names = cli::side_files(str(out), Format::Gltf, &read->scene);
    const std::set<std::string> predicted(names.begin(), names.end());
    std::size_t side = 0;
    for (const auto& e : fs::directory_iterator(out.parent_path())) {
        if (e.path() == out) continue;
        ++side;
        EXPECT_TRUE(predicted.count(str(e.path()))) << e.path();
    }
    EXPECT_GE(side, 2u) << "the .bin and an image";
}

// The --out-dir inside the input directory: a second run does not refine the
// first run's outputs (md/out/knot.glb into md/out/out/knot.glb).
TEST(CliReadFiles, OutDirInsideTheInputDirectoryIsNotWalked) {
    const TempDir d;
    const fs::path md = d.path / "md";
    fs::create_directories(md);
    fs::copy_file(kKnot, md / "knot.obj");
    const std::vector<std::string> args = {"convert",       str(md), "--out-dir",
                                           str(md / "out"), "--to",  "glb"};
    ASSERT_EQ(run_cli(args).code, 0);
    const CliResult again = run_cli(args);
    EXPECT_EQ(again.code, 0) << again.err;
    EXPECT_FALSE(fs::exists(md / "out" / "out")) << again.err;
    EXPECT_TRUE(contains(again.err, "1 shape")) << again.err;
    EXPECT_FALSE(contains(again.err, "is not read")) << "a note for -v only: " << again.err;
    std::vector<std::string> verbose = args;
    verbose.push_back("-v");
    const CliResult v = run_cli(verbose);
    EXPECT_EQ(v.code, 0) << v.err;
    EXPECT_TRUE(contains(v.err, "note: " + str(md / "out") + " is not read: it is the --out-dir"))
        << v.err;
    // The input directory itself as --out-dir is walked (nothing would be left).
    const CliResult same =
        run_cli({"convert", str(md / "out"), "--out-dir", str(md / "out"), "--to", "off"});
    EXPECT_EQ(same.code, 0) << same.err;
    EXPECT_TRUE(fs::exists(md / "out" / "knot.off"));
}

TEST(CliReadFiles, EmptyDirectoryIsNamed) {
    const TempDir d;
    fs::create_directories(d.path / "empty");
    const CliResult r = run_cli({"convert", str(d.path / "empty"), "--out-dir", str(d.path / "o")});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "no input files: the directory " + str(d.path / "empty") +
                                    " has no file with a mesh extension"))
        << r.err;
}

// A gzipped .gltf's buffer is read too (its JSON inflated), and render's picture
// may not replace an input's image; a .gltf output through a symbolic link keeps its
// .bin beside the file the link names, so the URIs resolve.
TEST(CliReadFiles, GzippedGltfBuffersRenderAndLinkedGltfOutputs) {
    const TempDir d;
    const std::string json = triangle_json(d.path, "a.bin", {"tex.png"});
    const std::vector<std::uint8_t> packed = detail::gzip_bytes(
        std::span(reinterpret_cast<const std::uint8_t*>(json.data()), json.size()));
    write_bytes(d.path / "a.gltf.gz", std::string(packed.begin(), packed.end()));
    const std::string bin = read_bytes(d.path / "a.bin"), png = read_bytes(d.path / "tex.png");
    const CliResult r =
        run_cli({"refine", str(d.path / "a.gltf.gz"), "-o", str(d.path / "a.gltf")});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, "is the buffer 'a.bin' of the input")) << r.err;
    EXPECT_EQ(read_bytes(d.path / "a.bin"), bin);

    const CliResult pic =
        run_cli({"render", str(d.path / "a.gltf.gz"), "-o", str(d.path / "tex.png")});
    EXPECT_EQ(pic.code, 2) << pic.err;
    EXPECT_TRUE(contains(pic.err, "is the image 'tex.png' of the input")) << pic.err;
    EXPECT_EQ(read_bytes(d.path / "tex.png"), png);

    fs::create_directories(d.path / "a");
    fs::create_directories(d.path / "b");
    fs::create_symlink("../b/real.gltf", d.path / "a" / "link.gltf");
    const CliResult l = run_cli({"convert", kKnot, "-o", str(d.path / "a" / "link.gltf")});
    ASSERT_EQ(l.code, 0) << l.err;
    EXPECT_TRUE(fs::is_symlink(d.path / "a" / "link.gltf"));
    EXPECT_TRUE(fs::exists(d.path / "b" / "real.bin"));
    EXPECT_FALSE(fs::exists(d.path / "a" / "link.bin"));
    auto back = read_scene(d.path / "b" / "real.gltf");
    ASSERT_TRUE(back) << back.error().to_string();
    EXPECT_EQ(back->scene.shapes.size(), 1u);

    // A --report that is a link to the mesh output (not there yet) is refused.
    fs::create_symlink("out2.obj", d.path / "r2.json");
    const CliResult rl = run_cli(
        {"convert", kKnot, "-o", str(d.path / "out2.obj"), "--report", str(d.path / "r2.json")});
    EXPECT_EQ(rl.code, 2) << rl.err;
    EXPECT_TRUE(contains(rl.err, "is also a mesh output")) << rl.err;
    EXPECT_FALSE(fs::exists(d.path / "out2.obj"));
}

// A .gltf written over itself keeps its side files' names: "t_tex.png" stays
// "t_tex.png" (it had become t_t_tex.png, then t_t_t_tex.png, one more file a
// run), so the second run writes the files the first wrote and the folder does not grow.
TEST(CliReadFiles, GltfWrittenOverItselfKeepsItsSideFileNames) {
    const TempDir d;
    write_bytes(d.path / "t.gltf", triangle_json(d.path, "in.bin", {"tex.png"}));
    auto listing = [&] {
        std::set<std::string> names;
        for (const auto& e : fs::directory_iterator(d.path)) names.insert(e.path().filename());
        return names;
    };
    const std::string t = str(d.path / "t.gltf");
    std::set<std::string> first;
    for (int run = 0; run < 3; ++run) {
        SCOPED_TRACE("run " + std::to_string(run));
        const CliResult r = run_cli({"refine", t, "-o", t, "--overwrite", "-l", "1", "-q"});
        ASSERT_EQ(r.code, 0) << r.err;
        const std::string j = read_bytes(d.path / "t.gltf");
        EXPECT_TRUE(contains(j, "\"uri\": \"t_tex.png\"")) << j;
        EXPECT_FALSE(contains(j, "t_t_")) << j;
        if (run == 0) {
            first = listing();
            EXPECT_EQ(first,
                      (std::set<std::string>{"in.bin", "t.bin", "t.gltf", "t_tex.png", "tex.png"}));
        } else {
            EXPECT_EQ(listing(), first);
        }
    }
}

}  // namespace
}  // namespace meshpost::test
