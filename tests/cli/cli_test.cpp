// SPDX-License-Identifier: Apache-2.0
// The real meshpost binary: exit codes, messages, pipes, atomic output, batch,
// shards, determinism across -j, and the --report schema.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "meshpost/io.h"

namespace fs = std::filesystem;
using namespace meshpost;

namespace {

struct CliRun {
    int code = -1;
    std::string out, err;
};

// Runs a shell command line with the binary substituted for "meshpost".
CliRun sh(const std::string& cmdline) {
    static int counter = 0;
    const fs::path dir = fs::temp_directory_path();
    const std::string base =
        "meshpost_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter++);
    const fs::path out = dir / (base + ".out"), err = dir / (base + ".err");
    std::string cmd = cmdline;
    for (std::size_t p = 0; (p = cmd.find("meshpost ", p)) != std::string::npos;) {
        if (p > 0 && cmd[p - 1] != ' ' && cmd[p - 1] != '|' && cmd[p - 1] != '(') {
            p += 9;
            continue;
        }
        cmd.replace(p, 8, MESHPOST_CLI);
        p += std::strlen(MESHPOST_CLI);
    }
    const std::string full = "cd " + std::string(MESHPOST_SOURCE_DIR) + " && (" + cmd + ") >" +
                             out.string() + " 2>" + err.string();
    const int st = std::system(full.c_str());
    CliRun r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    const std::ifstream o(out), e(err);
    std::stringstream so, se;
    so << o.rdbuf();
    se << e.rdbuf();
    r.out = so.str();
    r.err = se.str();
    fs::remove(out);
    fs::remove(err);
    return r;
}

struct TempDir {
    fs::path path;
    TempDir() {
        static int n = 0;
        path = fs::temp_directory_path() /
               ("meshpost_cli_dir_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~TempDir() { fs::remove_all(path); }
    std::string operator/(const std::string& name) const { return (path / name).string(); }
};

const std::string kKnot = std::string(MESHPOST_SOURCE_DIR) + "/fixtures/examples/knot.obj";

std::size_t faces_of(const std::string& path) {
    auto d = read_scene(fs::path(path));
    if (!d) {
        ADD_FAILURE() << d.error().to_string();
        return 0;
    }
    return d->scene.face_count();
}

std::string slurp(const std::string& path) {
    const std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::size_t files_in(const fs::path& dir) {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
    return n;
}

}  // namespace

// --version names the commit that was built (not the one the build tree was
// configured at): the same as git's HEAD of the source tree, "-dirty" when its
// tracked files differ. Skips outside a git checkout.
TEST(Cli, VersionNamesTheCommitBuilt) {
    const std::string src = MESHPOST_SOURCE_DIR;
    CliRun head = sh("git -C " + src + " rev-parse --short=12 HEAD 2>/dev/null");
    if (head.code != 0 || head.out.size() < 12) GTEST_SKIP() << src << " is not a git checkout";
    head.out.resize(12);
    const bool dirty = sh("git -C " + src + " diff --quiet HEAD --").code != 0;
    const CliRun v = sh("meshpost --version");
    ASSERT_EQ(v.code, 0);
    EXPECT_NE(v.out.find("(commit " + head.out + (dirty ? "-dirty)" : ")")), std::string::npos)
        << v.out;
}

// Binary output to a terminal is refused (it would garble it); text is written.
TEST(Cli, BinaryToATerminalIsRefused) {
    const CliRun r =
        sh("script -qec \" meshpost refine " + kKnot + " -o - --format glb\" /dev/null");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.out.find("standard output is a terminal, and glb is binary"), std::string::npos)
        << r.out;
    const CliRun t =
        sh("script -qec \" meshpost convert " + kKnot + " -o - --format wrl\" /dev/null");
    EXPECT_EQ(t.code, 0) << t.out;
    EXPECT_NE(t.out.find("#VRML V2.0 utf8"), std::string::npos);
}

// A terminal as standard input: refused at once with a hint (info, refine, compare),
// where the command used to wait silently for a mesh to be typed.
TEST(Cli, TerminalAsStdinIsRefusedWithAHint) {
    for (const std::string& command :
         {std::string("info -"), std::string("refine - -o /tmp/never.obj"), "compare - " + kKnot}) {
        const CliRun r = sh("script -qec \" meshpost " + command + "\" /dev/null");
        EXPECT_EQ(r.code, 2) << command << ": " << r.out;
        EXPECT_NE(r.out.find("stdin: error[USAGE]: standard input is a terminal, and meshpost "
                             "reads a mesh file from it: pipe or redirect one"),
                  std::string::npos)
            << command << ": " << r.out;
    }
    EXPECT_FALSE(fs::exists("/tmp/never.obj"));
}

TEST(Cli, VersionAndHelpExitZero) {
    const CliRun v = sh("meshpost --version");
    EXPECT_EQ(v.code, 0);
    EXPECT_NE(v.out.find("meshpost 0."), std::string::npos);
    EXPECT_EQ(sh("meshpost refine --help").code, 0);
    EXPECT_EQ(sh("meshpost info --help").code, 0);
}

TEST(Cli, UsageErrorsExitTwo) {
    EXPECT_EQ(sh("meshpost ").code, 2);
    EXPECT_EQ(sh("meshpost refine " + kKnot + " -o /tmp/x.obj --no-such-option").code, 2);
    EXPECT_EQ(sh("meshpost refine " + kKnot + " -o /tmp/x.obj --levels abc").code, 2);
    EXPECT_EQ(sh("meshpost refine " + kKnot + " -o /tmp/x.obj --tension 1,2").code, 2);
    EXPECT_EQ(sh("meshpost refine " + kKnot + " --shard 3/2 -o /tmp/x.obj").code, 2);
    EXPECT_EQ(sh("meshpost refine " + kKnot).code, 2) << "no output given";
}

TEST(Cli, MissingInputExitsOneNamingTheFile) {
    const TempDir d;
    const CliRun r = sh("meshpost refine no/such/file.obj -o " + (d / "out.obj"));
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("no/such/file.obj"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "out.obj"));
}

TEST(Cli, UnsupportedContentExitsThree) {
    const TempDir d;
    std::ofstream(d / "junk.bin") << "this is not a mesh\n";
    const CliRun r = sh("meshpost refine " + (d / "junk.bin") + " -o " + (d / "out.obj"));
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_FALSE(fs::exists(d / "out.obj"));
}

TEST(Cli, ParseErrorExitsOneWithLocationAndKeepsExistingOutput) {
    const TempDir d;
    std::ofstream(d / "bad.wrl") << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n"
                                    "  coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
                                    "  coordIndex [ 0 1 7 -1 ] } }\n";
    std::ofstream(d / "out.obj") << "previous content\n";
    const CliRun r = sh("meshpost refine " + (d / "bad.wrl") + " -o " + (d / "out.obj"));
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("bad.wrl:"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(d / "out.obj"), "previous content\n");
    EXPECT_EQ(files_in(d.path), 2u) << "no temporary file left behind";
}

TEST(Cli, LimitExitsFiveNamingTheOption) {
    const TempDir d;
    const CliRun r = sh("meshpost refine " + kKnot + " -o " + (d / "o.obj") + " --max-faces 100");
    EXPECT_EQ(r.code, 5);
    EXPECT_NE(r.err.find("--max-faces"), std::string::npos) << r.err;
    const CliRun r2 = sh("meshpost refine " + kKnot + " -o " + (d / "o.obj") +
                         " --uniform -l 6 --max-output-faces 100000");
    EXPECT_EQ(r2.code, 5);
    EXPECT_NE(r2.err.find("--max-output-faces"), std::string::npos) << r2.err;
    EXPECT_FALSE(fs::exists(d / "o.obj"));
}

TEST(Cli, WriteFailureExitsFourWithoutPartialFile) {
    const TempDir d;
    const CliRun r = sh("meshpost refine " + kKnot + " -o " + (d / "missing-dir/out.obj"));
    EXPECT_EQ(r.code, 4) << r.err;
    const CliRun f =
        sh("MESHPOST_FAIL_WRITE_AFTER=4096 meshpost refine " + kKnot + " -o " + (d / "out.ply"));
    EXPECT_EQ(f.code, 4) << f.err;
    EXPECT_FALSE(fs::exists(d / "out.ply"));
    EXPECT_EQ(files_in(d.path), 0u);
}

TEST(Cli, SummaryLineOnStderrAndQuietMode) {
    const TempDir d;
    const CliRun r = sh("LC_ALL=C.UTF-8 meshpost refine " + kKnot + " -o " + (d / "o.obj"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(r.out.empty());
    EXPECT_NE(r.err.find("1536 faces"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("\u2192"), std::string::npos);
    const CliRun q = sh("meshpost refine " + kKnot + " -o " + (d / "o.ply") + " -q");
    EXPECT_EQ(q.code, 0);
    EXPECT_TRUE(q.err.empty()) << q.err;
    const CliRun s = sh("meshpost refine " + kKnot + " -o " + (d / "o.obj") + " --stats");
    EXPECT_NE(s.err.find("1->4"), std::string::npos);
}

TEST(Cli, StdinToStdoutForEachTextAndBinaryFormat) {
    const TempDir d;
    const std::size_t expected = faces_of(kKnot);
    for (const char* fmt : {"obj", "ply", "off", "stl", "wrl", "x3d", "x3dv", "glb", "drc"}) {
        SCOPED_TRACE(fmt);
        const std::string out = d / (std::string("piped.") + fmt);
        const CliRun r =
            sh("cat " + kKnot + " | meshpost convert - -o - --format " + fmt + " > " + out);
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_EQ(faces_of(out), expected);
        // And back in through stdin, detected from content.
        const CliRun back =
            sh("cat " + out + " | meshpost refine - -o - --format obj -l 1 --uniform > " +
               (d / "back.obj"));
        ASSERT_EQ(back.code, 0) << back.err;
        EXPECT_EQ(faces_of(d / "back.obj"), 4 * expected);
    }
}

TEST(Cli, SameBytesOnEveryRunAndForAnyJobCount) {
    const TempDir d;
    ASSERT_EQ(sh("meshpost refine " + kKnot + " -o " + (d / "a.wrl") + " -j 1").code, 0);
    ASSERT_EQ(sh("meshpost refine " + kKnot + " -o " + (d / "b.wrl") + " -j 2").code, 0);
    ASSERT_EQ(sh("meshpost refine " + kKnot + " -o " + (d / "c.wrl") + " -j 2").code, 0);
    EXPECT_EQ(slurp(d / "a.wrl"), slurp(d / "b.wrl"));
    EXPECT_EQ(slurp(d / "b.wrl"), slurp(d / "c.wrl"));
    // Batch: the same files whatever -j is.
    const TempDir in;
    for (int i = 0; i < 4; ++i) fs::copy_file(kKnot, in / ("k" + std::to_string(i) + ".obj"));
    ASSERT_EQ(
        sh("meshpost refine " + in.path.string() + " --out-dir " + (d / "j1") + " --to ply -j 1")
            .code,
        0);
    ASSERT_EQ(
        sh("meshpost refine " + in.path.string() + " --out-dir " + (d / "j2") + " --to ply -j 2")
            .code,
        0);
    for (int i = 0; i < 4; ++i) {
        const std::string n = "k" + std::to_string(i) + ".ply";
        EXPECT_EQ(slurp(d / ("j1/" + n)), slurp(d / ("j2/" + n)));
    }
}

TEST(Cli, BatchReportsABadFileAndFinishesTheOthers) {
    const TempDir in, out;
    fs::copy_file(kKnot, in / "a.obj");
    std::ofstream(in / "b.wrl")
        << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [ 0 1 2 ";
    fs::copy_file(kKnot, in / "c.obj");
    const CliRun r = sh("meshpost refine " + (in / "a.obj") + " " + (in / "b.wrl") + " " +
                        (in / "c.obj") + " --out-dir " + out.path.string() + " --to glb");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("b.wrl"), std::string::npos);
    EXPECT_TRUE(fs::exists(out / "a.glb"));
    EXPECT_TRUE(fs::exists(out / "c.glb"));
    EXPECT_FALSE(fs::exists(out / "b.glb"));
}

TEST(Cli, ShardsCoverEveryInputExactlyOnce) {
    const TempDir in, out;
    for (int i = 0; i < 7; ++i) fs::copy_file(kKnot, in / ("m" + std::to_string(i) + ".obj"));
    {
        std::ofstream list(in / "list.txt");
        for (int i = 0; i < 7; ++i) list << (in / ("m" + std::to_string(i) + ".obj")) << "\n";
    }
    std::multiset<std::string> seen;
    for (int s = 0; s < 3; ++s) {
        const std::string dir = out / ("s" + std::to_string(s));
        const CliRun r = sh("meshpost convert @" + (in / "list.txt") + " --out-dir " + dir +
                            " --to ply --shard " + std::to_string(s) + "/3 -q");
        ASSERT_EQ(r.code, 0) << r.err;
        for (const auto& e : fs::directory_iterator(dir)) seen.insert(e.path().filename().string());
    }
    EXPECT_EQ(seen.size(), 7u);
    for (int i = 0; i < 7; ++i) EXPECT_EQ(seen.count("m" + std::to_string(i) + ".ply"), 1u);
}

// Shards of one batch into one --out-dir write what one unsharded run writes:
// the names are chosen over the whole input list, so a.obj and a.off, which
// fall in different shards, still become a.obj.ply and a.off.ply (before, each
// shard named only its own inputs, both wrote a.ply and one was lost).
TEST(Cli, ShardsIntoOneOutDirWriteWhatOneRunWrites) {
    const TempDir d;
    fs::create_directories(d / "in");
    for (const char* n : {"a.obj", "b.obj", "c.obj"}) fs::copy_file(kKnot, d.path / "in" / n);
    ASSERT_EQ(sh("meshpost convert " + kKnot + " -o " + (d / "in/a.off") + " -q").code, 0);
    auto names = [](const std::string& dir) {
        std::set<std::string> out;
        for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
        return out;
    };
    ASSERT_EQ(
        sh("meshpost convert " + (d / "in") + " --out-dir " + (d / "one") + " --to ply -q").code,
        0);
    for (int s = 0; s < 3; ++s)
        ASSERT_EQ(sh("meshpost convert " + (d / "in") + " --out-dir " + (d / "sharded") +
                     " --to ply -q --shard " + std::to_string(s) + "/3")
                      .code,
                  0);
    const std::set<std::string> one = names(d / "one");
    EXPECT_EQ(one, (std::set<std::string>{"a.obj.ply", "a.off.ply", "b.ply", "c.ply"}));
    EXPECT_EQ(names(d / "sharded"), one);
}

TEST(Cli, ReportValidatesAgainstItsSchema) {
    const TempDir d;
    std::ofstream(d / "bad.wrl")
        << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndex [ 0 1 2 ";
    const CliRun r = sh("meshpost refine " + kKnot + " " + (d / "bad.wrl") + " --out-dir " +
                        (d / "o") + " --report " + (d / "report.json") + " -q");
    EXPECT_NE(r.code, 0);
    const auto j = nlohmann::json::parse(slurp(d / "report.json"));
    EXPECT_EQ(j["schema"], "meshpost-report");
    EXPECT_EQ(j["files"].size(), 2u);
    EXPECT_TRUE(j["files"][0]["ok"].get<bool>());
    EXPECT_FALSE(j["files"][1]["ok"].get<bool>());
    EXPECT_EQ(j["files"][0]["shapes"][0]["levels"].size(), 2u);
    const fs::path node_dir = MESHPOST_NODE_TOOLS_DIR;
    ASSERT_TRUE(fs::exists(node_dir / "node_modules/ajv"))
        << "npm checkers missing: run tools/setup.sh (installs ajv into tools/checks/node)";
    const CliRun v = sh("cd " + node_dir.string() +
                        " && node validate-json-schema.mjs ../../../docs/report-schema.json " +
                        (d / "report.json"));
    EXPECT_EQ(v.code, 0) << v.err;
}

TEST(Cli, StrictTurnsRepairsIntoErrors) {
    const TempDir d;
    // Two triangles sharing an edge with opposite orientation: a cut edge, a repair.
    std::ofstream(d / "flip.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n";
    const CliRun ok = sh("meshpost refine " + (d / "flip.obj") + " -o " + (d / "o.obj"));
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_NE(ok.err.find("repair"), std::string::npos) << ok.err;
    const CliRun s =
        sh("meshpost refine " + (d / "flip.obj") + " -o " + (d / "o2.obj") + " --strict");
    // A refused repair has its own label and exit code, not a parse error's (it was
    // "error[PARSE]: --strict: repair: ...", exit 1, as if the file were malformed).
    EXPECT_EQ(s.code, 6) << s.err;
    EXPECT_NE(s.err.find(d / "flip.obj" + ": error[STRICT]: --strict refuses this repair: "),
              std::string::npos)
        << s.err;
    EXPECT_EQ(s.err.find("error[PARSE]"), std::string::npos) << s.err;
    EXPECT_FALSE(fs::exists(d / "o2.obj"));
    // A refused loss (OBJ output drops the colours) likewise, and in the --report.
    std::ofstream(d / "c.wrl") << "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord "
                                  "Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] "
                                  "color Color { color [1 0 0] } colorPerVertex FALSE } }\n";
    const CliRun l = sh("meshpost convert " + (d / "c.wrl") + " -o " + (d / "c.obj") +
                        " --strict --report " + (d / "r.json"));
    EXPECT_EQ(l.code, 6) << l.err;
    EXPECT_NE(l.err.find("error[STRICT]: --strict refuses this loss: "), std::string::npos)
        << l.err;
    EXPECT_FALSE(fs::exists(d / "c.obj"));
    const auto report = nlohmann::json::parse(slurp(d / "r.json"));
    EXPECT_EQ(report["files"][0]["exit_code"], 6) << report.dump(1);
    EXPECT_EQ(report["files"][0]["error"]["code"], "STRICT") << report.dump(1);
}

// The review's repro: the Box's split normals written to PLY, then refined under
// --strict. It failed on "merged 16 of 24 PLY vertices" (a repair); seams are not.
TEST(Cli, OwnPlyOutputWithSplitNormalsReadsBackUnderStrict) {
    const std::string box = std::string(MESHPOST_SOURCE_DIR) +
                            "/../shared/models/glTF-Sample-Assets/Box/glTF-Draco/Box.gltf";
    if (!fs::exists(box)) GTEST_SKIP() << box << " is absent (../shared/models not installed)";
    const TempDir d;
    const CliRun w = sh("meshpost convert " + box + " -o " + (d / "box.ply"));
    ASSERT_EQ(w.code, 0) << w.err;
    const CliRun r = sh("meshpost refine --strict " + (d / "box.ply") + " -o " + (d / "r.ply"));
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("repair"), std::string::npos) << r.err;
    const CliRun again = sh("meshpost convert --strict " + (d / "r.ply") + " -o " + (d / "s.ply"));
    EXPECT_EQ(again.code, 0) << again.err;
}

// roundtrip on a mesh with non-manifold faces: OpenMesh's own "PolyMeshT::add_face:
// complex vertex" lines (one a refused face) no longer reach stderr; our one note
// counts them.
TEST(Cli, RoundtripCountsRefusedFacesInOneNoteWithoutOpenMeshLines) {
    const TempDir d;
    std::ofstream(d / "nm.obj") << slurp(kKnot) << "f 1 2 3\nf 1 2 4\nf 2 1 5\n";
    const CliRun r = sh("meshpost roundtrip " + (d / "nm.obj") + " --qp 0 -l 1");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.find("PolyMeshT"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("meshpost: note: OpenMesh refused 3 non-manifold faces of " +
                         (d / "nm.obj") + "; they are not in the simplified mesh\n"),
              std::string::npos)
        << r.err;
    std::size_t lines = 0;
    for (const char c : r.err) lines += c == '\n';
    EXPECT_EQ(lines, 1u) << r.err;
}

TEST(Cli, KilledRunLeavesNoPartialFile) {
    const TempDir d;
    // A large job (6 uniform levels: 6.3M faces) killed with SIGKILL at several moments,
    // some of them during the write: the target never exists partially.
    for (const int delay_ms : {200, 600, 1200}) {
        const std::string target = d / "big.ply";
        const pid_t pid = fork();
        if (pid == 0) {
            const std::string cli = MESHPOST_CLI;
            execl(cli.c_str(), cli.c_str(), "refine", kKnot.c_str(), "-o", target.c_str(),
                  "--uniform", "-l", "6", "-q", static_cast<char*>(nullptr));
            _exit(127);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
        kill(pid, SIGKILL);
        int st = 0;
        waitpid(pid, &st, 0);
        if (WIFEXITED(st)) {
            // Finished before the kill: the file must be whole.
            ASSERT_EQ(WEXITSTATUS(st), 0);
            EXPECT_EQ(faces_of(target), 1536u * 4096u);
            fs::remove(target);
        } else {
            EXPECT_FALSE(fs::exists(target))
                << "partial output after SIGKILL at " << delay_ms << " ms";
        }
        for (const auto& e : fs::directory_iterator(d.path))
            EXPECT_EQ(e.path().filename().string().find(".big.ply.tmp"), std::string::npos)
                << "named temporary left: " << e.path();
    }
}

TEST(Cli, InfoDescribesTheMesh) {
    const CliRun r = sh("meshpost info " + kKnot + " --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["shapes"].size(), 1u);
    EXPECT_EQ(j["shapes"][0]["faces"], 1536);
    EXPECT_EQ(j["shapes"][0]["boundary_edges"], 0);
    EXPECT_EQ(j["shapes"][0]["valence_histogram"]["6"], 768);
    const CliRun t = sh("meshpost info " + kKnot);
    EXPECT_NE(t.out.find("valence 6:768"), std::string::npos) << t.out;
}

// T8: repeated positions are welded only on request, and the weld is reported.
TEST(Cli, WeldIsOnRequestAndReported) {
    const TempDir d;
    const std::string in = "fixtures/bad/t8_duplicate_vertices.off";
    const CliRun plain =
        sh("meshpost refine " + in + " --levels 1 -o " + (d.path / "a.off").string() + " -v");
    ASSERT_EQ(plain.code, 0) << plain.err;
    EXPECT_EQ(plain.err.find("weld"), std::string::npos) << plain.err;
    EXPECT_NE(plain.err.find("6 -> "), std::string::npos) << plain.err;  // 6 vertices in
    const CliRun welded =
        sh("meshpost refine " + in + " --weld 0 --levels 1 -v -o " + (d.path / "b.off").string());
    ASSERT_EQ(welded.code, 0) << welded.err;
    EXPECT_NE(welded.err.find("repair: --weld 0: shape \"t8_duplicate_vertices\": 6 -> 4 vertices"),
              std::string::npos)
        << welded.err;
    const CliRun strict =
        sh("meshpost refine " + in + " --weld 0 --strict -o " + (d.path / "c.off").string());
    EXPECT_EQ(strict.code, 6) << strict.err;
    EXPECT_FALSE(fs::exists(d.path / "c.off"));
    const CliRun bad = sh("meshpost refine " + in + " --weld -1 -o " + (d.path / "e.off").string());
    EXPECT_EQ(bad.code, 2) << bad.err;
    EXPECT_NE(bad.err.find("expects a distance >= 0"), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(d.path / "e.off"));
}

// Standard input has no name, but its size is shown as a file's (counted as it
// comes through a pipe; it said "stdin (1 shape, ...)"); the shapes it had are not
// named "-".
TEST(Cli, StdinIsCalledStdinAndItsShapesAreNotNamedDash) {
    const TempDir d;
    const CliRun r = sh("cat " + kKnot + " | meshpost convert - -o " + (d / "k.gltf"));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(r.err.rfind("stdin (44.3 kB, 1 shape, 1536 faces)", 0), 0u) << r.err;
    const CliRun from_file = sh("meshpost convert - -o " + (d / "k2.gltf") + " < " + kKnot);
    EXPECT_EQ(from_file.err.rfind("stdin (44.3 kB, 1 shape, 1536 faces)", 0), 0u) << from_file.err;
    const CliRun info = sh("cat " + kKnot + " | meshpost info -");
    ASSERT_EQ(info.code, 0) << info.err;
    EXPECT_EQ(info.out.rfind("stdin (44.3 kB): obj, 1 shape", 0), 0u) << info.out;
    const CliRun info_file = sh("meshpost info " + kKnot);
    EXPECT_EQ(info_file.out.rfind(kKnot + " (44.3 kB): obj, 1 shape", 0), 0u) << info_file.out;
    EXPECT_EQ(slurp(d / "k.gltf").find("\"name\":\"-\""), std::string::npos);
    // Draco from a pipe: the reader names the shape and its node after the stream.
    const std::string drc = d / "k.drc";
    ASSERT_EQ(sh("meshpost convert " + kKnot + " -o " + drc + " -q").code, 0);
    const CliRun g = sh("cat " + drc + " | meshpost convert - -o " + (d / "kd.gltf"));
    ASSERT_EQ(g.code, 0) << g.err;
    EXPECT_EQ(slurp(d / "kd.gltf").find("\"name\":\"-\""), std::string::npos);
}

// SIGINT or SIGTERM stops a batch between files: what finished is summarised and
// reported, the inputs that did not finish are named, and the exit code is
// 128 + the signal (130, 143). The signal is sent to meshpost itself (not to a
// shell around it), after the first output exists.
TEST(Cli, InterruptedBatchStillWritesItsReport) {
    for (const int sig : {SIGINT, SIGTERM}) {
        SCOPED_TRACE(sig == SIGINT ? "SIGINT" : "SIGTERM");
        const TempDir d;
        fs::create_directories(d / "in");
        for (int i = 0; i < 8; ++i) fs::copy_file(kKnot, d / ("in/k" + std::to_string(i) + ".obj"));
        const std::string report = d / "r.json", in = d / "in", out = d / "o";
        const pid_t child = ::fork();  // only async-signal-safe calls in the child
        ASSERT_GE(child, 0);
        if (child == 0) {
            const int null = ::open("/dev/null", O_WRONLY);
            ::dup2(null, 1);
            ::dup2(null, 2);
            ::execl(MESHPOST_CLI, "meshpost", "refine", in.c_str(), "--out-dir", out.c_str(),
                    "--to", "ply", "-j", "2", "--uniform", "--no-tension", "-l", "6", "--report",
                    report.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
        // Wait for the first finished output (or 60 s), then signal.
        const auto t0 = std::chrono::steady_clock::now();
        auto seconds = [&] {
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };
        while (seconds() < 60 && (!fs::exists(d / "o") || files_in(d.path / "o") == 0))
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        // Its worker reports it just after the rename; each file takes seconds.
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
        ::kill(child, sig);
        int st = 0;
        ASSERT_EQ(::waitpid(child, &st, 0), child);
        EXPECT_LT(seconds(), 90.0) << "stopped soon after the signal";
        ASSERT_TRUE(WIFEXITED(st)) << "exited, not killed by the signal";
        EXPECT_EQ(WEXITSTATUS(st), 128 + sig);
        ASSERT_TRUE(fs::exists(report));
        const auto j = nlohmann::json::parse(slurp(report));
        EXPECT_EQ(j["summary"]["interrupted"], true);
        EXPECT_EQ(j["summary"]["signal"], sig == SIGINT ? "SIGINT" : "SIGTERM");
        EXPECT_EQ(j["summary"]["inputs"], 8);
        ASSERT_LT(j["files"].size(), 8u);
        ASSERT_GE(j["files"].size(), 1u);
        // Every input once: finished (with its output) or named as not finished.
        std::set<std::string> seen, reported;
        for (const auto& f : j["files"]) {
            EXPECT_TRUE(fs::exists(f["output"].get<std::string>()));
            EXPECT_TRUE(seen.insert(f["input"].get<std::string>()).second);
            reported.insert(fs::path(f["output"].get<std::string>()).filename().string());
        }
        for (const auto& n : j["summary"]["not_finished"])
            EXPECT_TRUE(seen.insert(n.get<std::string>()).second) << n;
        EXPECT_EQ(seen.size(), 8u);
        // No partial file: any output is whole. The inputs are copies, so every
        // whole output has the size of a reported one; a worker stopped between
        // its rename and its report leaves a whole file that is not reported.
        const auto whole = fs::file_size(j["files"][0]["output"].get<std::string>());
        std::size_t unreported = 0;
        for (const auto& e : fs::directory_iterator(d.path / "o")) {
            EXPECT_EQ(e.file_size(), whole) << e.path();
            unreported += reported.count(e.path().filename().string()) == 0;
        }
        EXPECT_LE(unreported, 2u) << "at most one per worker (-j 2)";
    }
}

// On a terminal (a pty through script(1)) the progress line names the phases:
// reading (inputs of 4 MB and more), the levels (when refining lasts over a
// second), writing with the bytes written so far; the line is cleared at the end.
// Without a terminal nothing but the summary is printed. The input is made here:
// the knot refined to 1.6M faces (a 50 MB OBJ). The output goes to standard
// output, a pipe whose reader starts after 3 s: the write blocks, and the
// progress line, alive until the bytes are written, shows the writing phase
// however fast the machine is. (Before, standard output was written after the
// progress line had gone; on a fast CI machine the whole run took under a
// second and no writing phase was shown.)
TEST(Cli, ProgressShowsThePhasesOnATerminal) {
    const TempDir d;
    ASSERT_EQ(sh("meshpost refine " + kKnot + " -o " + (d / "big.obj") +
                 " --uniform --no-tension -l 5 -q")
                  .code,
              0);
    ASSERT_GT(fs::file_size(d / "big.obj"), 4u << 20);
    const CliRun r = sh("script -qec \" meshpost refine " + (d / "big.obj") +
                        " -o - --format obj --uniform --no-tension -l 1 | (sleep 3; cat > " +
                        (d / "k.obj") + ")\" /dev/null");
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_GT(fs::file_size(d / "k.obj"), fs::file_size(d / "big.obj"));
    EXPECT_NE(r.out.find("reading " + (d / "big.obj") + " ("), std::string::npos) << r.out;
    const auto w = r.out.find("writing ");
    ASSERT_NE(w, std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" MB written", w), std::string::npos) << r.out;
    // Cleared before the summary line.
    const auto summary = r.out.find("big.obj (");
    ASSERT_NE(summary, std::string::npos) << r.out;
    EXPECT_NE(r.out.rfind("\r\033[K", summary), std::string::npos);
    // Not a terminal: no progress text at all.
    const CliRun plain = sh("meshpost refine " + (d / "big.obj") + " -o " + (d / "k2.obj") +
                            " --uniform --no-tension -l 1");
    ASSERT_EQ(plain.code, 0) << plain.err;
    EXPECT_EQ(plain.err.find("writing"), std::string::npos) << plain.err;
    EXPECT_EQ(plain.err.find('\r'), std::string::npos) << plain.err;
}
