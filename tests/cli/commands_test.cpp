// SPDX-License-Identifier: Apache-2.0
// The command line as a new user meets it (review 2026-12-21): commands, help,
// format names, output paths, conflicts, warnings, gzip names, batch layout and
// --shard auto. Run in process through cli::run.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/in_process.h"
#include "cli/inputs.h"
#include "io_helpers.h"

namespace meshpost::test {
namespace {

const std::string kKnot = std::string(MESHPOST_FIXTURES_DIR) + "/examples/knot.obj";

std::string str(const fs::path& p) { return p.string(); }

// Sets environment variables for one scope and restores them.
struct Env {
    std::map<std::string, std::optional<std::string>> saved;
    void set(const std::string& k, const std::string& v) {
        if (!saved.count(k)) {
            const char* old = std::getenv(k.c_str());
            saved[k] = old ? std::optional<std::string>(old) : std::nullopt;
        }
        ::setenv(k.c_str(), v.c_str(), 1);
    }
    void unset(const std::string& k) {
        if (!saved.count(k)) {
            const char* old = std::getenv(k.c_str());
            saved[k] = old ? std::optional<std::string>(old) : std::nullopt;
        }
        ::unsetenv(k.c_str());
    }
    ~Env() {
        for (const auto& [k, v] : saved) {
            if (v)
                ::setenv(k.c_str(), v->c_str(), 1);
            else
                ::unsetenv(k.c_str());
        }
    }
};

TEST(CliCommands, NoArgumentsPrintsUsage) {
    const CliResult r = run_cli({});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "Usage: meshpost")) << r.err;
    EXPECT_TRUE(contains(r.err, "refine")) << r.err;
}

TEST(CliCommands, TypoSuggestsTheCommand) {
    const CliResult r = run_cli({"refin", kKnot});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "unknown command 'refin' (did you mean 'refine'?)")) << r.err;
    const CliResult f = run_cli({"foo"});
    EXPECT_EQ(f.code, 2);
    EXPECT_TRUE(contains(f.err, "unknown command 'foo'")) << f.err;
    EXPECT_FALSE(contains(f.err, "did you mean")) << f.err;
}

TEST(CliCommands, HelpAndHelpCommand) {
    const CliResult h = run_cli({"help"});
    EXPECT_EQ(h.code, 0);
    EXPECT_TRUE(contains(h.out, "Subcommands:")) << h.out;
    const CliResult r = run_cli({"help", "refine"});
    EXPECT_EQ(r.code, 0);
    EXPECT_TRUE(contains(r.out, "Usage: meshpost refine")) << r.out;
    EXPECT_TRUE(contains(r.out, "--max-output-faces")) << r.out;
    const CliResult bad = run_cli({"help", "refin"});
    EXPECT_EQ(bad.code, 2);
    EXPECT_TRUE(contains(bad.err, "did you mean 'refine'")) << bad.err;
}

TEST(CliCommands, HelpShowsNoCli11Glitches) {
    const CliResult r = run_cli({"refine", "--help"});
    ASSERT_EQ(r.code, 0);
    EXPECT_TRUE(contains(r.out, "--attr-interp {linear,butterfly}")) << r.out;
    EXPECT_FALSE(contains(r.out, "->,")) << r.out;
    EXPECT_FALSE(contains(r.out, "EPS:EPS")) << r.out;
    const TempDir d;
    const CliResult bad =
        run_cli({"refine", kKnot, "-o", str(d.path / "k.ply"), "--attr-interp", "foo"});
    EXPECT_EQ(bad.code, 2);
    EXPECT_TRUE(contains(bad.err, "--attr-interp: 'foo' is not one of butterfly, linear"))
        << bad.err;
}

TEST(CliCommands, UnexpectedArgumentsInTheOrderGiven) {
    const CliResult r = run_cli({"info", kKnot, "b", "3"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "meshpost: error: unexpected arguments: b 3")) << r.err;
    // An unknown option is named as one, with the command's closest option, even
    // when something else is missing too (before, "refine --hlep" said "no input").
    const CliResult o = run_cli({"info", kKnot, "--bogus", "3"});
    EXPECT_EQ(o.code, 2);
    EXPECT_TRUE(contains(o.err, "meshpost: error: unknown option '--bogus' for meshpost info"))
        << o.err;
    const CliResult h = run_cli({"refine", "--hlep"});
    EXPECT_EQ(h.code, 2);
    EXPECT_TRUE(contains(h.err,
                         "unknown option '--hlep' for meshpost refine (did you mean "
                         "'--help'?)"))
        << h.err;
    const CliResult l = run_cli({"refine", kKnot, "-o", "x.obj", "--levles=2"});
    EXPECT_TRUE(contains(l.err,
                         "unknown option '--levles' for meshpost refine (did you mean "
                         "'--levels'?)"))
        << l.err;
    // Negative numbers are values, not options.
    EXPECT_EQ(run_cli({"render", kKnot, "-o", "/nonexistent/x.png", "--view", "-1,0,0"})
                  .err.find("unknown option"),
              std::string::npos);
    const CliResult m = run_cli({"refine"});
    EXPECT_EQ(m.code, 2);
    EXPECT_TRUE(contains(m.err, "meshpost: error: no input given")) << m.err;
    const CliResult b = run_cli({"compare", kKnot});
    EXPECT_EQ(b.code, 2);
    EXPECT_TRUE(contains(b.err, "meshpost: error: one mesh given: compare takes A")) << b.err;
    EXPECT_FALSE(contains(b.err, "b is required")) << b.err;
}

TEST(CliCommands, FormatsListsWhatIsReadAndWritten) {
    const CliResult r = run_cli({"formats"});
    ASSERT_EQ(r.code, 0);
    for (const char* f : {"glb", "gltf", "drc", "wrl", "wrz", "x3d", "x3dz", "x3dv", "x3dvz", "obj",
                          "ply", "off", "stl"})
        EXPECT_TRUE(contains(r.out, std::string("  ") + f + " ")) << f;
}

TEST(CliCommands, VersionNamesTheLibrariesAndTheCommit) {
    for (const auto& args : {std::vector<std::string>{"--version"}, {"version"}}) {
        const CliResult r = run_cli(args);
        ASSERT_EQ(r.code, 0);
        EXPECT_TRUE(contains(r.out, "meshpost 0.")) << r.out;
        EXPECT_TRUE(contains(r.out, "(commit ")) << r.out;
        EXPECT_TRUE(contains(r.out, "Draco 1.")) << r.out;
        EXPECT_TRUE(contains(r.out, "OpenMesh ")) << r.out;
        EXPECT_TRUE(contains(r.out, "zlib 1.")) << r.out;
    }
}

TEST(CliFormats, UnknownFormatNamesAreUsageErrorsWithASuggestion) {
    const TempDir d;
    for (const char* opt : {"--to", "--format", "--input-format"}) {
        std::vector<std::string> args{"convert", kKnot, opt, "gbl"};
        if (std::string(opt) == "--to")
            args.insert(args.end(), {"--out-dir", str(d.path / "b")});
        else
            args.insert(args.end(), {"-o", str(d.path / "k.glb")});
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 2) << opt;
        EXPECT_TRUE(contains(r.err, std::string(opt) + ": unknown format 'gbl'")) << r.err;
        EXPECT_TRUE(contains(r.err, "did you mean 'glb'?")) << r.err;
        EXPECT_TRUE(contains(r.err, "glb, gltf, drc, wrl")) << r.err;
    }
    const CliResult f = run_cli({"convert", kKnot, "--out-dir", str(d.path / "b"), "--to", "fbx"});
    EXPECT_EQ(f.code, 2);
    EXPECT_TRUE(contains(f.err, "unknown format 'fbx'")) << f.err;
    EXPECT_FALSE(fs::exists(d.path / "b")) << "nothing written";
}

TEST(CliFormats, StdoutNeedsFormat) {
    const CliResult r = run_cli({"convert", kKnot, "-o", "-"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "-o - needs --format")) << r.err;
    EXPECT_TRUE(r.out.empty());
}

TEST(CliOutput, DirectoryOrUnknownExtensionAsOutputSaysSo) {
    const TempDir d;
    const CliResult dir = run_cli({"convert", kKnot, "-o", str(d.path)});
    EXPECT_EQ(dir.code, 2);
    EXPECT_TRUE(contains(dir.err, "is a directory")) << dir.err;
    EXPECT_TRUE(contains(dir.err, "--out-dir")) << dir.err;
    const CliResult ext = run_cli({"convert", kKnot, "-o", str(d.path / "k.xyz")});
    EXPECT_EQ(ext.code, 2);
    EXPECT_TRUE(contains(ext.err, "cannot tell the output format")) << ext.err;
    EXPECT_TRUE(contains(ext.err, "glb, gltf")) << ext.err;
}

TEST(CliOutput, NeverOverwritesAnInputUnlessAsked) {
    const TempDir d;
    const fs::path in = d.path / "k.obj";
    fs::copy_file(kKnot, in);
    const auto before = fs::file_size(in);
    const CliResult one = run_cli({"refine", str(in), "-o", str(in)});
    EXPECT_EQ(one.code, 2);
    EXPECT_TRUE(contains(one.err, "--overwrite")) << one.err;
    EXPECT_EQ(fs::file_size(in), before);
    const CliResult batch = run_cli({"refine", str(d.path), "--out-dir", str(d.path)});
    EXPECT_EQ(batch.code, 2);
    EXPECT_TRUE(contains(batch.err, "is an input of this batch")) << batch.err;
    EXPECT_EQ(fs::file_size(in), before);
    const CliResult ok = run_cli({"refine", str(in), "-o", str(in), "--overwrite"});
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_NE(fs::file_size(in), before);
}

TEST(CliOutput, GzipNamesWriteGzip) {
    const TempDir d;
    for (const char* name : {"k.wrz", "k.wrl.gz", "k.x3dz", "k.x3dvz", "k.x3dv.gz", "k.ply.gz"}) {
        const fs::path out = d.path / name;
        const CliResult r = run_cli({"convert", kKnot, "-o", str(out)});
        ASSERT_EQ(r.code, 0) << name << r.err;
        std::ifstream f(out, std::ios::binary);
        unsigned char magic[2] = {0, 0};
        f.read(reinterpret_cast<char*>(magic), 2);
        EXPECT_EQ(magic[0], 0x1f) << name;
        EXPECT_EQ(magic[1], 0x8b) << name;
        EXPECT_EQ(std::system(("gzip -t '" + out.string() + "'").c_str()), 0) << name;
        auto back = read_scene(out);
        ASSERT_TRUE(back) << name << ": " << back.error().to_string();
        EXPECT_EQ(back->scene.face_count(), 1536u) << name;
    }
    // Batch --to wrz, and standard output with --format x3dz.
    const CliResult b = run_cli({"convert", kKnot, "--out-dir", str(d.path / "b"), "--to", "wrz"});
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_EQ(std::system(("gzip -t '" + str(d.path / "b" / "knot.wrz") + "'").c_str()), 0);
    const CliResult s = run_cli({"convert", kKnot, "-o", "-", "--format", "x3dz"});
    ASSERT_EQ(s.code, 0) << s.err;
    ASSERT_GE(s.out.size(), 2u);
    EXPECT_EQ(static_cast<unsigned char>(s.out[0]), 0x1f);
    EXPECT_EQ(static_cast<unsigned char>(s.out[1]), 0x8b);
}

TEST(CliBatch, OutputMirrorsTheInputsRelativePaths) {
    const TempDir d;
    fs::create_directories(d.path / "in" / "sub" / "deeper");
    fs::copy_file(kKnot, d.path / "in" / "a.obj");
    fs::copy_file(kKnot, d.path / "in" / "sub" / "deeper" / "b.obj");
    fs::copy_file(kKnot, d.path / "in" / "sub" / "c.obj");
    fs::copy_file(kKnot, d.path / "in" / "sub" / "c.ply");  // OBJ bytes; content decides
    const CliResult r = run_cli({"convert", str(d.path / "in"), "--out-dir", str(d.path / "out"),
                                 "--to", "glb", "-j", "1"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(d.path / "out" / "a.glb"));
    EXPECT_TRUE(fs::exists(d.path / "out" / "sub" / "deeper" / "b.glb"));
    // Two inputs that would write the same file keep their extension in its name.
    EXPECT_TRUE(fs::exists(d.path / "out" / "sub" / "c.obj.glb"));
    EXPECT_TRUE(fs::exists(d.path / "out" / "sub" / "c.ply.glb"));
    EXPECT_FALSE(fs::exists(d.path / "out" / "sub" / "c.glb"));
    EXPECT_FALSE(fs::exists(d.path / "out" / "b.glb")) << "not flattened";
}

TEST(CliBatch, ReportDashIsStandardOutput) {
    const TempDir d;
    const CliResult r =
        run_cli({"convert", kKnot, "--out-dir", str(d.path / "b"), "--to", "ply", "--report", "-"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists("-"));
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["schema"], "meshpost-report");
    EXPECT_EQ(j["summary"]["files"], 1);
    const CliResult both =
        run_cli({"convert", kKnot, "-o", "-", "--format", "ply", "--report", "-"});
    EXPECT_EQ(both.code, 2);
}

TEST(CliWarnings, IneffectiveOptionsAreWarnedNamingTheFileAndTheOption) {
    const TempDir d;
    fs::copy_file(kKnot, d.path / "a.obj");
    fs::copy_file(kKnot, d.path / "b.obj");
    const CliResult r =
        run_cli({"convert", str(d.path / "a.obj"), str(d.path / "b.obj"), "--out-dir",
                 str(d.path / "o"), "--to", "ply", "--qp", "8", "--draco", "-j", "2"});
    ASSERT_EQ(r.code, 0) << r.err;
    // The same for every file of the batch: said once each, naming the option.
    for (const std::string w :
         {"--draco has no effect on ply output", "--qp has no effect on ply output"}) {
        EXPECT_TRUE(contains(r.err, "meshpost: warning: " + w)) << r.err;
        EXPECT_EQ(r.err.find(w), r.err.rfind(w)) << r.err;
    }
    const CliResult one =
        run_cli({"convert", str(d.path / "a.obj"), "-o", str(d.path / "a.ply"), "--qp", "8"});
    EXPECT_TRUE(contains(one.err, str(d.path / "a.ply") + ": warning: --qp has no effect on ply"))
        << "a single file's warning names it: " << one.err;
    const CliResult glb = run_cli({"convert", kKnot, "-o", str(d.path / "k.glb"), "--qp", "8"});
    EXPECT_TRUE(contains(glb.err, "--qp has no effect on glb output")) << glb.err;
    const CliResult draco =
        run_cli({"convert", kKnot, "-o", str(d.path / "k2.glb"), "--qp", "8", "--draco"});
    EXPECT_FALSE(contains(draco.err, "no effect")) << draco.err;
}

TEST(CliWarnings, WriterWarningsNameTheWholeOutputPath) {
    const TempDir d;
    fs::create_directories(d.path / "in" / "x");
    fs::copy_file(kKnot, d.path / "in" / "k.obj");
    fs::copy_file(kKnot, d.path / "in" / "x" / "k.obj");
    const CliResult r = run_cli(
        {"refine", str(d.path / "in"), "--out-dir", str(d.path / "o"), "--to", "obj", "-j", "2"});
    ASSERT_EQ(r.code, 0) << r.err;
    // The OBJ writer's rounding warning, once per output, told apart by its path.
    EXPECT_TRUE(contains(r.err, str(d.path / "o" / "k.obj") + ": warning")) << r.err;
    EXPECT_TRUE(contains(r.err, str(d.path / "o" / "x" / "k.obj") + ": warning")) << r.err;
}

// A writer that cannot carry source text it was given (a PROTO and a Shape of its
// instance, VRML97 text, into X3D XML) names the file, line and column it came from.
TEST(CliWarnings, DroppedSourceTextNamesItsLineAndColumn) {
    const TempDir d;
    const fs::path in = d.path / "p.wrl";
    std::ofstream(in) << "#VRML V2.0 utf8\n"
                         "PROTO Foo [ field SFFloat r 1 ] { Sphere { radius IS r } }\n"
                         "Transform { children [\n"
                         "    Shape { geometry Foo { r 2 } }\n"
                         "] }\n";
    const CliResult r = run_cli({"convert", str(in), "-o", str(d.path / "p.x3d")});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(contains(r.err, str(in) + ":2:1: warning: PROTO Foo (vrml source) cannot be "
                                          "written as x3d; dropped"))
        << r.err;
    EXPECT_TRUE(contains(r.err, str(in) + ":4:5: warning: Shape (vrml source)")) << r.err;
}

// A single-mesh output of a scene with no triangles is an error that says what the
// scene had (before, PLY, STL and OFF wrote an empty file with exit 0, OBJ failed
// with an internal error); VRML output keeps the shape.
TEST(CliWarnings, NothingToWriteIsAnErrorThatSaysWhy) {
    const TempDir d;
    const fs::path in = d.path / "ps.wrl";
    std::ofstream(in) << "#VRML V2.0 utf8\n"
                         "Shape { geometry PointSet { coord Coordinate { point [0 0 0, 1 0 0] } } "
                         "}\n";
    for (const char* ext : {"ply", "obj", "stl", "off", "drc"}) {
        const fs::path out = d.path / (std::string("ps.") + ext);
        const CliResult r = run_cli({"convert", str(in), "-o", str(out)});
        EXPECT_EQ(r.code, 3) << ext << ": " << r.err;
        EXPECT_TRUE(contains(r.err,
                             "no triangles; 1 Shape node of geometry meshpost does not "
                             "read"))
            << r.err;
        EXPECT_FALSE(fs::exists(out)) << ext;
    }
    const CliResult w = run_cli({"convert", str(in), "-o", str(d.path / "ps.x3d")});
    EXPECT_EQ(w.code, 0) << w.err;
    const auto x3d = read_bytes(d.path / "ps.x3d");
    EXPECT_TRUE(contains(std::string(x3d.begin(), x3d.end()), "<PointSet")) << w.err;
}

// The report and roundtrip's tables are outputs too: never over an input, the
// original or a mesh output (before, --report IN replaced the input with JSON).
TEST(CliOverwrite, ReportAndTablesNeverReplaceAnInputOrAnOutput) {
    const TempDir d;
    const fs::path in = d.path / "k.obj";
    fs::copy_file(kKnot, in);
    const auto before = read_bytes(in);
    const std::string out = str(d.path / "k.glb");
    const CliResult r = run_cli({"refine", str(in), "-o", out, "--report", str(in)});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "--report " + str(in) + " is an input")) << r.err;
    const CliResult o = run_cli({"refine", str(in), "-o", out, "--report", out});
    EXPECT_EQ(o.code, 2);
    EXPECT_TRUE(contains(o.err, "is also a mesh output")) << o.err;
    EXPECT_FALSE(fs::exists(out));
    const CliResult t = run_cli({"roundtrip", str(in), "--json", str(in)});
    EXPECT_EQ(t.code, 2);
    EXPECT_TRUE(contains(t.err, "--json " + str(in) + " is the original")) << t.err;
    EXPECT_EQ(read_bytes(in), before);
}

// --shard is for batches: with -o it is an error (a shard may have nothing to
// write there); a shard past the end of the list says it has no inputs.
TEST(CliShard, ShardWithOneOutputIsAnErrorAndAnEmptyShardSaysSo) {
    const TempDir d;
    const CliResult r = run_cli({"refine", kKnot, "-o", str(d.path / "k.glb"), "--shard", "1/2"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(contains(r.err, "--shard splits a batch: give --out-dir")) << r.err;
    const CliResult e =
        run_cli({"convert", kKnot, "--out-dir", str(d.path / "o"), "--shard", "3/4"});
    EXPECT_EQ(e.code, 0) << e.err;
    EXPECT_TRUE(contains(e.err, "note: shard 3/4 has no inputs (1 input in all)")) << e.err;
}

// The non-manifold-vertex note counts the input's own (a bow tie's shared vertex),
// not the vertices where creases are cut (the bundled knot has none; 234 were said).
TEST(CliWarnings, NonManifoldVertexNoteCountsTheInputsOwn) {
    const TempDir d;
    const CliResult knot = run_cli({"refine", kKnot, "-o", str(d.path / "k.ply"), "-v"});
    ASSERT_EQ(knot.code, 0) << knot.err;
    EXPECT_FALSE(contains(knot.err, "non-manifold vert")) << knot.err;
    const fs::path bow = d.path / "bow.obj";
    std::ofstream(bow) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n";
    const CliResult b = run_cli({"refine", str(bow), "-o", str(d.path / "b.ply"), "-v"});
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_TRUE(contains(b.err, "1 non-manifold vertex uses the boundary or fallback rules"))
        << b.err;
}

// CLI11's own wordings are put in the tool's words; suggestions are only made for
// near misses ("-q" suggests nothing, "refine --version" says where it belongs).
TEST(CliCommands, ValueErrorsAndTyposAreSaidPlainly) {
    const TempDir d;
    const std::string out = str(d.path / "k.ply");
    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"refine", kKnot, "-o", out, "-j", "0", "-j", "2"},
         "--jobs is given 2 times; give it once"},
        {{"refine", kKnot, "-o", out, "-l", "two"}, "--levels: 'two' is not a number from 0 to 8"},
        {{"refine", kKnot, "-o", out, "--feature-angle", "200"},
         "--feature-angle: '200' is not a number from 0 to 180"},
        {{"refine", kKnot, "-o", out, "-j", "-1"}, "--jobs: '-1' is not a valid value"},
        {{"--versoin"}, "unknown option '--versoin' (did you mean '--version'?)"},
        {{"refine", kKnot, "-o", out, "--version"}, "--version is meshpost's own"},
    };
    for (const auto& [args, said] : cases) {
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 2) << said;
        EXPECT_TRUE(contains(r.err, said)) << r.err;
    }
    const CliResult q = run_cli({"render", kKnot, "-o", str(d.path / "k.png"), "-q"});
    EXPECT_EQ(q.code, 2);
    EXPECT_FALSE(contains(q.err, "did you mean")) << q.err;
    EXPECT_FALSE(fs::exists(out));
}

// A batch ends with its tally on stderr (the lines before may have scrolled away).
TEST(CliCommands, BatchEndsWithItsTally) {
    const TempDir d;
    fs::create_directories(d.path / "in");
    fs::copy_file(kKnot, d.path / "in" / "a.obj");
    std::ofstream(d.path / "in" / "b.wrl") << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {";
    const CliResult r =
        run_cli({"convert", str(d.path / "in"), "--out-dir", str(d.path / "o"), "--to", "ply"});
    EXPECT_NE(r.code, 0);
    EXPECT_TRUE(contains(r.err, "meshpost: 1 of 2 files done, 1 failed\n")) << r.err;
}

// A .gltf output's size (summary and report) is that of its files: the JSON and
// the .bin beside it (it was the JSON's alone).
TEST(CliCommands, GltfOutputSizeCountsTheFilesBesideIt) {
    const TempDir d;
    const fs::path out = d.path / "k.gltf", report = d.path / "r.json";
    const CliResult r = run_cli({"refine", kKnot, "-o", str(out), "--report", str(report)});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto bytes = read_bytes(report);
    const auto j = nlohmann::json::parse(std::string(bytes.begin(), bytes.end()));
    EXPECT_EQ(j["files"][0]["output_bytes"].get<std::uint64_t>(),
              fs::file_size(out) + fs::file_size(d.path / "k.bin"));
}

TEST(CliConflicts, ContradictoryRefineOptionsNameBoth) {
    const TempDir d;
    const std::string out = str(d.path / "k.ply");
    const std::vector<std::vector<std::string>> cases = {
        {"--sharp", "--no-tension"},
        {"--no-tension", "--sharp"},
        {"--tension", "0.2,0.8,5", "--no-tension"},
        {"--tension", "0.1,0.5,3", "--sharp"},
        {"--uniform", "-t", "0.5"},
        {"--paper", "--uniform"},
        {"--uniform", "--feature-angle", "30"},
        {"--uniform", "--error-slack", "1"},
        {"--uniform", "--offset-slack", "1"},
        {"--paper", "--error-slack", "1"},
        {"--paper", "--feature-angle", "30"},
        {"--restore", "--no-restore"},
        {"--no-restore", "--quantization", "11"},
    };
    for (const auto& extra : cases) {
        std::vector<std::string> args{"refine", kKnot, "-o", out};
        args.insert(args.end(), extra.begin(), extra.end());
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 2) << extra[0];
        EXPECT_TRUE(contains(r.err, "contradict each other")) << r.err;
        EXPECT_FALSE(fs::exists(out));
    }
}

// Thresholds are compared with n1.n2 in [-1, 1]: below -1 (or not a finite number)
// is an error naming the value; above 1 splits every edge (SPEC), with a warning.
TEST(CliConflicts, ThresholdsOutsideTheCosineRangeAreNamed) {
    const TempDir d;
    const std::string out = str(d.path / "k.ply");
    for (const char* bad : {"-2", "0.75,nan", "inf"}) {
        const CliResult r = run_cli({"refine", kKnot, "-o", out, "-t", bad});
        EXPECT_EQ(r.code, 2) << bad;
        EXPECT_TRUE(contains(r.err, "is not in [-1, 1]")) << r.err;
        EXPECT_FALSE(fs::exists(out));
    }
    const CliResult above = run_cli({"refine", kKnot, "-o", out, "-t", "2", "-l", "1"});
    ASSERT_EQ(above.code, 0) << above.err;
    EXPECT_TRUE(contains(above.err, "warning: --thresholds 2 is above 1")) << above.err;
    const CliResult rt = run_cli({"roundtrip", kKnot, "-t", "-3"});
    EXPECT_EQ(rt.code, 2);
    EXPECT_TRUE(contains(rt.err, "is not in [-1, 1]")) << rt.err;
}

// roundtrip refines, so it takes the refiner's limit that its messages name.
TEST(CliLimits, RoundtripTakesTheFaceLimitItsMessageNames) {
    const CliResult r = run_cli(
        {"roundtrip", kKnot, "--ratio", "2", "--qp", "0", "-l", "2", "--max-output-faces", "1000"});
    EXPECT_EQ(r.code, 5) << r.err;
    EXPECT_TRUE(contains(r.err, "over the limit of 1000 (raise it with --max-output-faces)"))
        << r.err;
}

TEST(CliLimits, InfoTakesTheLimitOptionsItsMessagesName) {
    const CliResult r = run_cli({"info", kKnot, "--max-input-bytes", "1000"});
    EXPECT_EQ(r.code, 5);
    EXPECT_TRUE(contains(r.err, "--max-input-bytes")) << r.err;
    const CliResult ok = run_cli({"info", kKnot, "--max-input-bytes", "999999999"});
    EXPECT_EQ(ok.code, 0) << ok.err;
}

TEST(CliLimits, UniformFaceLimitIsKnownBeforeRefining) {
    const TempDir d;
    const auto t0 = std::chrono::steady_clock::now();
    const CliResult r = run_cli({"refine", kKnot, "-o", str(d.path / "k.ply"), "--uniform",
                                 "--no-tension", "-l", "8", "--max-output-faces", "100000"});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.code, 5);
    // 1536 * 4^3 = 98304 fits, level 4 would make 393216.
    EXPECT_TRUE(contains(r.err, "level 4 would make 393216 faces")) << r.err;
    EXPECT_TRUE(contains(r.err, "--max-output-faces")) << r.err;
    EXPECT_LT(s, 2.0) << "refused before computing levels 1-3";
}

TEST(CliInfo, PluralsAndLabelledBins) {
    const CliResult r = run_cli({"info", kKnot});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(contains(r.out, "1 shape, 1 node, 0 materials, 0 textures")) << r.out;
    EXPECT_TRUE(contains(r.out, "[0.8,1.0]:")) << r.out;
}

TEST(CliSummary, AsciiArrowWithoutUtf8Locale) {
    const TempDir d;
    Env env;
    env.set("LC_ALL", "C");
    const CliResult c = run_cli({"convert", kKnot, "-o", str(d.path / "a.ply")});
    ASSERT_EQ(c.code, 0);
    EXPECT_TRUE(contains(c.err, " -> ")) << c.err;
    EXPECT_FALSE(contains(c.err, "\u2192")) << c.err;
    env.set("LC_ALL", "en_US.UTF-8");
    const CliResult u = run_cli({"convert", kKnot, "-o", str(d.path / "b.ply")});
    EXPECT_TRUE(contains(u.err, "\u2192")) << u.err;
}

TEST(CliShard, FromEnvironmentReadsEachJobArray) {
    auto from = [](std::map<std::string, std::string> env, std::optional<unsigned> n) {
        return cli::shard_from_environment(n, [env](const char* k) -> const char* {
            const auto it = env.find(k);
            return it == env.end() ? nullptr : it->second.c_str();
        });
    };
    auto s = from({{"SLURM_ARRAY_TASK_ID", "3"}, {"SLURM_ARRAY_TASK_COUNT", "4"}}, std::nullopt);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->index, 3u);
    EXPECT_EQ(s->count, 4u);
    // --array=1-4: ids 1..4 are shards 0..3.
    s = from({{"SLURM_ARRAY_TASK_ID", "4"},
              {"SLURM_ARRAY_TASK_MIN", "1"},
              {"SLURM_ARRAY_TASK_COUNT", "4"}},
             std::nullopt);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->index, 3u);
    s = from({{"JOB_COMPLETION_INDEX", "2"}}, 5u);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->index, 2u);
    EXPECT_EQ(s->count, 5u);
    EXPECT_FALSE(from({{"JOB_COMPLETION_INDEX", "2"}}, std::nullopt)) << "needs the count";
    s = from({{"AWS_BATCH_JOB_ARRAY_INDEX", "0"}}, 3u);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->index, 0u);
    EXPECT_FALSE(from({{"AWS_BATCH_JOB_ARRAY_INDEX", "3"}}, 3u)) << "index below count";
    EXPECT_FALSE(from({{"AWS_BATCH_JOB_ARRAY_INDEX", "x"}}, 3u));
    EXPECT_FALSE(from({}, 3u)) << "no job array";
    // --array=0-4:2: IDs 0, 2, 4 are shards 0, 1, 2 of 3.
    const std::map<std::string, std::string> stepped = {{"SLURM_ARRAY_TASK_MIN", "0"},
                                                        {"SLURM_ARRAY_TASK_MAX", "4"},
                                                        {"SLURM_ARRAY_TASK_STEP", "2"},
                                                        {"SLURM_ARRAY_TASK_COUNT", "3"}};
    for (const unsigned id : {0u, 2u, 4u}) {
        auto env = stepped;
        env["SLURM_ARRAY_TASK_ID"] = std::to_string(id);
        s = from(env, std::nullopt);
        ASSERT_TRUE(s) << id << ": " << s.error().message;
        EXPECT_EQ(s->index, id / 2);
        EXPECT_EQ(s->count, 3u);
    }
    auto odd = stepped;
    odd["SLURM_ARRAY_TASK_ID"] = "3";
    EXPECT_FALSE(from(odd, std::nullopt)) << "not MIN plus a multiple of STEP";
    // A count that is not the array's would leave files to no task.
    s = from({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_COUNT", "3"}}, 4u);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("SLURM_ARRAY_TASK_COUNT=3 tasks, not 4"), std::string::npos)
        << s.error().message;
    s = from({{"SLURM_ARRAY_TASK_ID", "0"}, {"SLURM_ARRAY_TASK_COUNT", "3"}}, 3u);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->count, 3u);
    // --array=1,3,7 is not evenly spaced: refused, not shards with gaps.
    s = from({{"SLURM_ARRAY_TASK_ID", "3"},
              {"SLURM_ARRAY_TASK_MIN", "1"},
              {"SLURM_ARRAY_TASK_MAX", "7"},
              {"SLURM_ARRAY_TASK_COUNT", "3"}},
             std::nullopt);
    EXPECT_FALSE(s);
    // The messages say what is wrong, not that a number is not a number.
    s = from({{"SLURM_ARRAY_TASK_ID", "2"},
              {"SLURM_ARRAY_TASK_STEP", "0"},
              {"SLURM_ARRAY_TASK_COUNT", "3"}},
             std::nullopt);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("SLURM_ARRAY_TASK_STEP=0 (a job array's step is at least 1)"),
              std::string::npos)
        << s.error().message;
    s = from({{"SLURM_ARRAY_TASK_ID", "1"},
              {"SLURM_ARRAY_TASK_MIN", "3"},
              {"SLURM_ARRAY_TASK_COUNT", "3"}},
             std::nullopt);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("SLURM_ARRAY_TASK_ID=1 is below SLURM_ARRAY_TASK_MIN=3"),
              std::string::npos)
        << s.error().message;
}

// Every shard of each job array's run covers the directory exactly once.
TEST(CliShard, AutoShardsCoverADirectoryExactlyOnce) {
    const TempDir d;
    fs::create_directories(d.path / "in" / "s");
    for (int i = 0; i < 7; ++i)
        fs::copy_file(kKnot,
                      d.path / "in" / (i % 2 ? "s" : ".") / ("k" + std::to_string(i) + ".obj"));
    const unsigned n = 3;
    struct Array {
        const char* name;
        std::function<void(Env&, unsigned)> set;
        std::string shard;
    };
    const std::vector<Array> arrays = {
        {"slurm",
         [](Env& e, unsigned i) {
             e.set("SLURM_ARRAY_TASK_ID", std::to_string(i + 1));
             e.set("SLURM_ARRAY_TASK_MIN", "1");
             e.set("SLURM_ARRAY_TASK_COUNT", "3");
         },
         "auto"},
        // --array=0-4:2 (IDs 0, 2, 4).
        {"slurm-step",
         [](Env& e, unsigned i) {
             e.set("SLURM_ARRAY_TASK_ID", std::to_string(2 * i));
             e.set("SLURM_ARRAY_TASK_MIN", "0");
             e.set("SLURM_ARRAY_TASK_MAX", "4");
             e.set("SLURM_ARRAY_TASK_STEP", "2");
             e.set("SLURM_ARRAY_TASK_COUNT", "3");
         },
         "auto"},
        {"slurm-n",
         [](Env& e, unsigned i) {
             e.set("SLURM_ARRAY_TASK_ID", std::to_string(i));
             e.set("SLURM_ARRAY_TASK_COUNT", "3");
         },
         "auto/3"},
        {"kubernetes", [](Env& e, unsigned i) { e.set("JOB_COMPLETION_INDEX", std::to_string(i)); },
         "auto/3"},
        {"aws", [](Env& e, unsigned i) { e.set("AWS_BATCH_JOB_ARRAY_INDEX", std::to_string(i)); },
         "auto/3"},
    };
    for (const Array& a : arrays) {
        std::multiset<std::string> written;
        for (unsigned i = 0; i < n; ++i) {
            Env env;
            for (const char* v :
                 {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX",
                  "SLURM_ARRAY_TASK_STEP", "SLURM_ARRAY_TASK_COUNT", "JOB_COMPLETION_INDEX",
                  "AWS_BATCH_JOB_ARRAY_INDEX"})
                env.unset(v);
            a.set(env, i);
            const fs::path out = d.path / a.name / std::to_string(i);
            const CliResult r = run_cli({"convert", str(d.path / "in"), "--out-dir", str(out),
                                         "--to", "off", "--shard", a.shard, "-j", "1"});
            ASSERT_EQ(r.code, 0) << a.name << " " << i << ": " << r.err;
            if (!fs::exists(out)) continue;
            for (const auto& e : fs::recursive_directory_iterator(out))
                if (e.is_regular_file()) written.insert(e.path().lexically_relative(out).string());
        }
        EXPECT_EQ(written.size(), 7u) << a.name;
        for (const std::string& w : written) EXPECT_EQ(written.count(w), 1u) << a.name << " " << w;
        EXPECT_EQ(std::set<std::string>(written.begin(), written.end()).size(), 7u) << a.name;
    }
    Env env;
    for (const char* v :
         {"SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX"})
        env.unset(v);
    const CliResult none = run_cli(
        {"convert", str(d.path / "in"), "--out-dir", str(d.path / "none"), "--shard", "auto/3"});
    EXPECT_EQ(none.code, 2);
    EXPECT_TRUE(contains(none.err, "no job-array index")) << none.err;
    // The review's run: 3 tasks with auto/4 left files unprocessed; now an error.
    env.set("SLURM_ARRAY_TASK_ID", "0");
    env.set("SLURM_ARRAY_TASK_COUNT", "3");
    const CliResult four = run_cli(
        {"convert", str(d.path / "in"), "--out-dir", str(d.path / "four"), "--shard", "auto/4"});
    EXPECT_EQ(four.code, 2);
    EXPECT_TRUE(contains(four.err, "SLURM_ARRAY_TASK_COUNT=3 tasks, not 4")) << four.err;
    EXPECT_FALSE(fs::exists(d.path / "four"));
}

TEST(CliSummary, GltfInputSizeCountsItsBuffers) {
    const TempDir d;
    const fs::path gltf = d.path / "k.gltf";
    ASSERT_EQ(run_cli({"convert", kKnot, "-o", str(gltf)}).code, 0);
    std::uint64_t total = fs::file_size(gltf);
    std::size_t side_files = 0;
    for (const auto& e : fs::directory_iterator(d.path))
        if (e.path() != gltf) total += fs::file_size(e.path()), ++side_files;
    ASSERT_GE(side_files, 1u) << "a .bin beside the .gltf";
    const CliResult r = run_cli({"convert", str(gltf), "-o", str(d.path / "k.off")});
    ASSERT_EQ(r.code, 0) << r.err;
    char expected[64];
    std::snprintf(expected, sizeof expected, "(%.1f kB, 1 shape", total / 1e3);
    EXPECT_TRUE(contains(r.err, expected)) << r.err << " expected " << expected;
}

// Review M9: every warning line names its file, also those about the input's
// relative URLs that are added after reading.
TEST(CliWarnings, UrlWarningsNameTheInput) {
    const TempDir d;
    const fs::path in = d.path / "tex.wrl";
    std::ofstream(in) << "#VRML V2.0 utf8\n"
                         "Shape { appearance Appearance { texture ImageTexture { url "
                         "\"missing.png\" } }\n"
                         "  geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, "
                         "0 1 0] } coordIndex [0 1 2 -1] } }\n";
    fs::create_directories(d.path / "out");
    const CliResult r = run_cli({"convert", str(in), "-o", str(d.path / "out" / "t.x3d")});
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_TRUE(contains(r.err, "missing.png")) << r.err;
    std::istringstream lines(r.err);
    for (std::string line; std::getline(lines, line);)
        if (contains(line, "warning")) {
            EXPECT_EQ(line.rfind(str(in), 0), 0u) << line;
        }
}

// Review L8: info describes a Draco point cloud; the commands that need faces
// say so in their own words (exit 3), none speaks of refining but refine.
TEST(CliPointCloud, InfoDescribesItAndEachCommandRefusesInItsOwnWords) {
    const fs::path pc = kModels / "draco-testdata" / "pc_color.drc";
    MESHPOST_SKIP_WITHOUT(pc);
    const TempDir d;
    const CliResult i = run_cli({"info", pc.string()});
    ASSERT_EQ(i.code, 0) << i.err;
    EXPECT_TRUE(contains(i.out, "(points) from Draco")) << i.out;
    EXPECT_TRUE(contains(i.out, "7733 points")) << i.out;
    EXPECT_TRUE(contains(i.out, "attribute COLOR")) << i.out;
    EXPECT_TRUE(contains(i.out, "bbox")) << i.out;
    const CliResult j = run_cli({"info", pc.string(), "--json"});
    ASSERT_EQ(j.code, 0) << j.err;
    const auto doc = nlohmann::json::parse(j.out);
    ASSERT_EQ(doc["shapes"].size(), 1u);
    EXPECT_EQ(doc["shapes"][0]["mode"], "points");
    EXPECT_EQ(doc["shapes"][0]["vertices"], 7733);
    EXPECT_EQ(doc["shapes"][0]["faces"], 0);
    ASSERT_GE(doc["shapes"][0]["attributes"].size(), 1u);
    for (const auto& a : doc["shapes"][0]["attributes"])
        EXPECT_EQ(a["binding"], "per-vertex") << a.dump();

    const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
        {{"convert", pc.string(), "-o", str(d.path / "pc.ply")}, "point clouds are not converted"},
        {{"render", pc.string(), "-o", str(d.path / "pc.png")}, "render draws triangles"},
        {{"compare", pc.string(), kKnot}, "compare measures distances between surfaces"},
        {{"refine", pc.string(), "-o", str(d.path / "pc.glb")}, "nothing to refine"},
    };
    for (const auto& [args, words] : cases) {
        const CliResult r = run_cli(args);
        EXPECT_EQ(r.code, 3) << args[0] << ": " << r.err;
        EXPECT_TRUE(contains(r.err, "Draco point cloud (7733 points")) << r.err;
        EXPECT_TRUE(contains(r.err, words)) << args[0] << ": " << r.err;
        if (args[0] != "refine") {
            EXPECT_FALSE(contains(r.err, "refine")) << r.err;
        }
    }
    EXPECT_TRUE(fs::is_empty(d.path)) << "no output for a refused input";
}

// A batch says an option's "no effect" warning once, not once per file.
TEST(CliWarnings, OptionWarningOncePerBatch) {
    const TempDir d;
    fs::create_directories(d.path / "in");
    for (const char* n : {"a.obj", "b.obj", "c.obj"}) fs::copy_file(kKnot, d.path / "in" / n);
    const CliResult r = run_cli({"convert", str(d.path / "in"), "--out-dir", str(d.path / "out"),
                                 "--to", "ply", "--qp", "12", "-j", "1"});
    ASSERT_EQ(r.code, 0) << r.err;
    std::size_t n = 0;
    for (std::size_t at = r.err.find("--qp has no effect on ply output"); at != std::string::npos;
         at = r.err.find("--qp has no effect on ply output", at + 1))
        ++n;
    EXPECT_EQ(n, 1u) << r.err;
    EXPECT_TRUE(contains(r.err, "meshpost: warning: --qp has no effect on ply output")) << r.err;
}

// roundtrip's "fewer than 4 faces" names the file and the counts.
TEST(CliRoundtrip, TooFewFacesNamesTheFile) {
    const TempDir d;
    const fs::path tri = d.path / "tri.obj";
    std::ofstream(tri) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\n";
    const CliResult r = run_cli({"roundtrip", str(tri)});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, str(tri) + ": error[USAGE]: the simplified mesh would have fewer "
                                           "than 4 faces (0 of the input's 3; lower --ratio)"))
        << r.err;
}

}  // namespace
}  // namespace meshpost::test
