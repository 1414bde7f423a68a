// SPDX-License-Identifier: Apache-2.0
// Issue 25's last review: option combinations that did nothing silently now warn,
// naming the option and why; messages say what the input is (point clouds, @list
// lines, a VRML scene of Box primitives written to glTF). Run in process (cli::run).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/in_process.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

const std::string kKnot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";

std::string str(const fs::path& p) { return p.string(); }

TEST(CliSilentOptions, KeepCreasesAtTheDefaultCreaseAngleSaysItDoesNothing) {
    const TempDir d;
    write_text(d.path / "cube.obj", kCubeObj);
    const std::string cube = str(d.path / "cube.obj");
    for (const char* rules : {"--uniform", "--paper"}) {
        const CliResult r = run_cli(
            {"refine", cube, "-o", str(d.path / "a.obj"), rules, "--keep-creases", "-l", "1"});
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_TRUE(contains(r.err, cube + ": warning: --keep-creases does nothing here"))
            << rules << ": " << r.err;
        EXPECT_TRUE(contains(r.err, "180 degrees")) << r.err;
        EXPECT_TRUE(contains(r.err, std::string("with ") + rules)) << r.err;
    }
    // With an angle below 180 it cuts the cube's creases: no warning, other output.
    const CliResult cut = run_cli({"refine", cube, "-o", str(d.path / "b.obj"), "--uniform",
                                   "--keep-creases", "--crease-angle", "40", "-l", "1"});
    ASSERT_EQ(cut.code, 0) << cut.err;
    EXPECT_FALSE(contains(cut.err, "--keep-creases does nothing")) << cut.err;
    // The default rules (no --uniform, no --paper) are not warned about.
    const CliResult plain =
        run_cli({"refine", cube, "-o", str(d.path / "c.obj"), "--keep-creases", "-l", "1"});
    ASSERT_EQ(plain.code, 0) << plain.err;
    EXPECT_FALSE(contains(plain.err, "--keep-creases does nothing")) << plain.err;
    // And the warning is true: at 180 degrees the output is that of --uniform alone.
    const CliResult without =
        run_cli({"refine", cube, "-o", str(d.path / "u.obj"), "--uniform", "-l", "1"});
    ASSERT_EQ(without.code, 0) << without.err;
    const CliResult with = run_cli(
        {"refine", cube, "-o", str(d.path / "k.obj"), "--uniform", "--keep-creases", "-l", "1"});
    ASSERT_EQ(with.code, 0) << with.err;
    EXPECT_EQ(read_bytes(d.path / "u.obj"), read_bytes(d.path / "k.obj"));
    EXPECT_NE(read_bytes(d.path / "u.obj"), read_bytes(d.path / "b.obj"));
}

TEST(CliSilentOptions, NoNormalsWarnsForOutputsThatNeverAddNormals) {
    const TempDir d;
    for (const char* ext : {"ply", "obj", "wrl", "x3d", "drc", "stl", "off"}) {
        const std::string out = str(d.path / (std::string("k.") + ext));
        const CliResult r = run_cli({"convert", kKnot, "-o", out, "--no-normals"});
        ASSERT_EQ(r.code, 0) << ext << ": " << r.err;
        EXPECT_TRUE(contains(r.err, out + ": warning: --no-normals has no effect on ")) << r.err;
    }
    for (const char* ext : {"glb", "gltf"}) {
        const CliResult r = run_cli(
            {"convert", kKnot, "-o", str(d.path / (std::string("n.") + ext)), "--no-normals"});
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_FALSE(contains(r.err, "--no-normals")) << ext << ": " << r.err;
    }
}

TEST(CliSilentOptions, MoreThresholdsThanLevelsWarnsOfTheUnusedOnes) {
    const TempDir d;
    const CliResult r =
        run_cli({"refine", kKnot, "-o", str(d.path / "k.obj"), "-l", "1", "-t", "0.5,0.8,0.9"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(contains(r.err,
                         "warning: --thresholds has 3 values for 1 level (--levels 1): "
                         "the last 2 values (0.8,0.9) are not used"))
        << r.err;
    const CliResult one =
        run_cli({"refine", kKnot, "-o", str(d.path / "k2.obj"), "-l", "2", "-t", "0.5,0.8,0.9"});
    ASSERT_EQ(one.code, 0) << one.err;
    EXPECT_TRUE(contains(one.err, "the last 1 value (0.9) is not used")) << one.err;
    for (const char* t : {"0.5,0.8", "0.5"}) {
        const CliResult ok =
            run_cli({"refine", kKnot, "-o", str(d.path / "k3.obj"), "-l", "2", "-t", t});
        ASSERT_EQ(ok.code, 0) << ok.err;
        EXPECT_FALSE(contains(ok.err, "not used")) << t << ": " << ok.err;
    }
    const CliResult quiet =
        run_cli({"refine", kKnot, "-o", str(d.path / "k4.obj"), "-l", "1", "-t", "0.5,0.8", "-q"});
    ASSERT_EQ(quiet.code, 0) << quiet.err;
    EXPECT_FALSE(contains(quiet.err, "not used")) << quiet.err;
}

// --cl is a compression level, not a quantization; several options "have".
TEST(CliSilentOptions, DracoOptionWarningsSayWhatTheOptionIs) {
    const TempDir d;
    const CliResult cl = run_cli({"convert", kKnot, "-o", str(d.path / "k.ply"), "--cl", "3"});
    ASSERT_EQ(cl.code, 0) << cl.err;
    EXPECT_TRUE(contains(cl.err,
                         "--cl has no effect on ply output (only drc, and glb/gltf with "
                         "--draco, are Draco-encoded; --cl is the Draco encoder's compression "
                         "level)"))
        << cl.err;
    const CliResult two =
        run_cli({"convert", kKnot, "-o", str(d.path / "k2.ply"), "--qp", "8", "--qn", "6"});
    ASSERT_EQ(two.code, 0) << two.err;
    EXPECT_TRUE(contains(two.err, "--qp, --qn have no effect on ply output")) << two.err;
    EXPECT_FALSE(contains(two.err, "compression level")) << two.err;
}

// Review: "Draco point cloud (...): nothing to refine" from quality-check.
TEST(CliSilentOptions, QualityCheckOnAPointCloudSaysWhatItIsAndWhatItNeeds) {
    const fs::path pc = kModels / "draco-testdata" / "pc_color.drc";
    MESHPOST_SKIP_WITHOUT(pc);
    for (const auto& args : {std::vector<std::string>{"quality-check", pc.string(), kKnot},
                             std::vector<std::string>{"quality-check", kKnot, pc.string()}}) {
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 3) << r.err;
        EXPECT_TRUE(contains(r.err, "Draco point cloud (7733 points, no faces)")) << r.err;
        EXPECT_TRUE(contains(r.err,
                             "quality-check compares a refined mesh's surface with its "
                             "input's, so both need triangles (faces)"))
            << r.err;
        EXPECT_FALSE(contains(r.err, "nothing to refine")) << r.err;
    }
}

TEST(CliSilentOptions, AMissingFileInAnAtListNamesTheListAndLine) {
    const TempDir d;
    fs::copy_file(kKnot, d.path / "k.obj");
    const fs::path list = d.path / "list.txt";
    write_text(list,
               "# inputs\n" + str(d.path / "k.obj") + "\n\n" + str(d.path / "gone.obj") + "\n");
    const CliResult r =
        run_cli({"convert", "@" + str(list), "--out-dir", str(d.path / "o"), "--to", "ply"});
    EXPECT_NE(r.code, 0) << r.err;
    EXPECT_TRUE(contains(r.err, "gone.obj")) << r.err;
    EXPECT_TRUE(contains(r.err, "(named in " + str(list) + ":4)")) << r.err;
    // The file that is there is converted, and its summary names no list line.
    EXPECT_TRUE(fs::exists(d.path / "o" / "k.ply")) << r.err;
    EXPECT_FALSE(contains(r.err, list.string() + ":2")) << r.err;
}

// A VRML scene whose only Shape is a Box (no IndexedFaceSet): glTF output has
// nothing to write. Before, it wrote an empty GLB with exit 0.
TEST(CliSilentOptions, GltfOutputOfABoxOnlyScenesIsAnErrorThatSaysWhy) {
    const TempDir d;
    const fs::path in = d.path / "box.wrl";
    write_text(in, "#VRML V2.0 utf8\nShape { geometry Box { size 1 2 3 } }\n");
    for (const char* ext : {"glb", "gltf"}) {
        const fs::path out = d.path / (std::string("box.") + ext);
        for (const char* command : {"convert", "refine"}) {
            const CliResult r = run_cli({command, str(in), "-o", str(out)});
            EXPECT_EQ(r.code, 3) << command << " " << ext << ": " << r.err;
            const std::string what = std::string(ext) == "glb" ? "GLB" : "glTF";
            EXPECT_TRUE(contains(r.err, "nothing to write as " + what +
                                            ": no meshes; the scene has "
                                            "1 Box node"))
                << r.err;
            EXPECT_TRUE(contains(r.err, "not written to " + what)) << r.err;
            EXPECT_FALSE(fs::exists(out)) << command << " " << ext;
        }
    }
    // DEF'd, beside other unread geometry, in X3D XML: each named by its type.
    const fs::path two = d.path / "two.wrl";
    write_text(two,
               "#VRML V2.0 utf8\nTransform { children [\n"
               "  Shape { appearance Appearance { material Material {} }\n"
               "          geometry DEF B Box {} }\n"
               "  Shape { geometry Sphere { radius 2 } }\n"
               "  Shape { geometry Box {} }\n] }\n");
    const CliResult r2 = run_cli({"convert", str(two), "-o", str(d.path / "two.glb")});
    EXPECT_EQ(r2.code, 3) << r2.err;
    EXPECT_TRUE(contains(r2.err, "the scene has 2 Box nodes, 1 Sphere node, geometry")) << r2.err;
    const fs::path xml = d.path / "cone.x3d";
    write_text(xml,
               "<?xml version=\"1.0\"?>\n<X3D profile=\"Interchange\" version=\"3.3\"><Scene>"
               "<Shape><Appearance><Material/></Appearance><Cone bottomRadius=\"1\"/></Shape>"
               "</Scene></X3D>\n");
    const CliResult r3 = run_cli({"convert", str(xml), "-o", str(d.path / "cone.glb")});
    EXPECT_EQ(r3.code, 3) << r3.err;
    EXPECT_TRUE(contains(r3.err, "the scene has 1 Cone node, a geometry")) << r3.err;
    // A scene with a mesh beside the Box still writes, with the Box reported lost.
    const fs::path mixed = d.path / "mixed.wrl";
    write_text(mixed,
               "#VRML V2.0 utf8\nShape { geometry Box {} }\n"
               "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 "
               "0] } coordIndex [0 1 2 -1] } }\n");
    const CliResult ok = run_cli({"convert", str(mixed), "-o", str(d.path / "mixed.glb")});
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_TRUE(fs::exists(d.path / "mixed.glb"));
    EXPECT_TRUE(contains(ok.err, "1 node carried only as source text")) << ok.err;
    // VRML output keeps the Box.
    const CliResult wrl = run_cli({"convert", str(in), "-o", str(d.path / "box2.wrl")});
    EXPECT_EQ(wrl.code, 0) << wrl.err;
    const auto text = read_bytes(d.path / "box2.wrl");
    EXPECT_TRUE(contains(std::string(text.begin(), text.end()), "Box")) << wrl.err;
}

// Counts say "1 relative URL", not "1 relative URL(s)".
TEST(CliSilentOptions, UrlCountsArePlural) {
    const TempDir d;
    fs::create_directories(d.path / "in");
    fs::create_directories(d.path / "out");
    write_text(d.path / "in" / "t.png", "not really a png");
    write_text(d.path / "in" / "q.wrl",
               "#VRML V2.0 utf8\nShape { appearance Appearance { texture ImageTexture { url "
               "\"t.png\" } }\n geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 "
               "0, 0 1 0] } coordIndex [0 1 2 -1] } }\n"
               "Shape { appearance Appearance { texture ImageTexture { url \"gone.png\" } }\n"
               " geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } "
               "coordIndex [0 1 2 -1] } }\n");
    const CliResult r = run_cli(
        {"convert", str(d.path / "in" / "q.wrl"), "-o", str(d.path / "out" / "q.wrl"), "-v"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(contains(r.err, "(s)")) << r.err;
    EXPECT_TRUE(contains(r.err, "1 relative URL names no file beside the input and is kept"))
        << r.err;
}

}  // namespace
}  // namespace meshpost::test
