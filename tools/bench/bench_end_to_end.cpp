// SPDX-License-Identifier: Apache-2.0
// meshpost_bench --end-to-end: the whole command, stage by stage, against the
// pipeline a user would assemble today from the anchors (Draco's draco_decoder ->
// OpenMesh read + ModifiedButterflyT + normals -> OpenMesh write), same run, same
// files. Every job runs in a fresh forked child (every page new, as in a command-
// line run); each stage is timed with the wall clock, the child's peak RSS comes
// from wait4(). The median of --runs N runs (default 3) per row.
//
// Inputs (made in a temporary folder from ../shared/models horse.ply):
//   horse.drc  horse as .drc (meshpost's Draco writer, default quantization)
//   big.drc    horse refined 2 uniform levels (1.55M faces) as .drc
//   big.ply    the same mesh as binary PLY (with its normals)
//   big-pos.ply  the same without normals (the plain binary PLY reader's case)
// The "CLI s" column runs the meshpost binary itself on the same files (the one
// built beside the bench, or $MESHPOST_BENCH_CLI).
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/ModifiedButterFlyT.hh>
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "meshpost/experiment/openmesh_bridge.h"
#include "meshpost/io.h"
#include "meshpost/refine.h"

namespace fs = std::filesystem;
using namespace meshpost;
using Clock = std::chrono::steady_clock;

namespace {

enum Stage { kRead, kDecode, kRefine, kNormals, kWrite, kStages };
constexpr std::array<const char*, kStages> kStageNames = {"read", "decode", "refine", "normals",
                                                          "write"};

struct Timing {
    std::array<double, kStages> s{};  // seconds per stage
    double total = 0;
    double peak_mib = 0;
    bool ok = false;
};

double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs job in a fresh child; the child's stage times come back through a pipe,
// its peak RSS from wait4.
Timing in_child(const std::function<bool(Timing&)>& job) {
    int fds[2];
    if (pipe(fds) != 0) return {};
    std::fflush(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        Timing t;
        const auto t0 = Clock::now();
        t.ok = job(t);
        t.total = since(t0);
        if (write(fds[1], &t, sizeof t) != sizeof t) _exit(1);
        _exit(0);
    }
    close(fds[1]);
    Timing t;
    if (read(fds[0], &t, sizeof t) != sizeof t) t = {};
    close(fds[0]);
    int st = 0;
    rusage ru{};
    wait4(pid, &st, 0, &ru);
    t.peak_mib = double(ru.ru_maxrss) / 1024.0;
    return t;
}

// Runs a program (argv[0] a path) in a child; wall time and peak RSS.
Timing run_program(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    std::fflush(nullptr);
    const auto t0 = Clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
        const int null = ::open("/dev/null", O_WRONLY);
        if (null >= 0) {
            dup2(null, 1);
            dup2(null, 2);
        }
        execv(argv[0], argv.data());
        _exit(127);
    }
    int st = 0;
    rusage ru{};
    wait4(pid, &st, 0, &ru);
    Timing t;
    t.total = since(t0);
    t.peak_mib = double(ru.ru_maxrss) / 1024.0;
    t.ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
    return t;
}

Timing median(std::vector<Timing> runs) {
    std::sort(runs.begin(), runs.end(),
              [](const Timing& a, const Timing& b) { return a.total < b.total; });
    Timing m = runs[runs.size() / 2];
    for (int k = 0; k < kStages; ++k) {
        std::vector<double> v;
        for (const Timing& r : runs) v.push_back(r.s[k]);
        std::sort(v.begin(), v.end());
        m.s[k] = v[v.size() / 2];
    }
    std::vector<double> p;
    for (const Timing& r : runs) p.push_back(r.peak_mib);
    std::sort(p.begin(), p.end());
    m.peak_mib = p[p.size() / 2];
    for (const Timing& r : runs) m.ok = m.ok && r.ok;
    return m;
}

bool read_bytes(const fs::path& p, std::vector<std::uint8_t>& out) {
    std::ifstream in(p, std::ios::binary);
    if (!in) return false;
    in.seekg(0, std::ios::end);
    out.resize(static_cast<std::size_t>(in.tellg()));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()));
    return bool(in);
}

struct Job {
    std::string label;
    fs::path input, output;
    int levels = 0;  // 0: convert
    bool isolate = true;
};

RefineOptions refine_options(int levels) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = true;
    o.recompute_normals = false;  // timed as its own stage
    return o;
}

// meshpost's stages, through the library, as the CLI runs them.
bool meshpost_job(const Job& j, Timing& t) {
    auto t0 = Clock::now();
    std::vector<std::uint8_t> bytes;
    if (!read_bytes(j.input, bytes)) return false;
    t.s[kRead] = since(t0);
    ReadOptions ro;
    ro.limits.isolate_decoders = j.isolate;
    t0 = Clock::now();
    auto decoded = read_scene(std::span<const std::uint8_t>(bytes), j.input.string(), ro);
    t.s[kDecode] = since(t0);
    if (!decoded) {
        std::fprintf(stderr, "%s\n", decoded.error().to_string().c_str());
        return false;
    }
    Scene scene = std::move(decoded->scene);
    if (j.levels > 0) {
        t0 = Clock::now();
        auto refined = refine(scene, refine_options(j.levels), 1);
        t.s[kRefine] = since(t0);
        if (!refined) return false;
        scene = std::move(refined->scene);
        t0 = Clock::now();
        for (Shape& s : scene.shapes)
            if (s.mode == PrimitiveMode::Triangles) recompute_normals(s.mesh);
        t.s[kNormals] = since(t0);
    }
    t0 = Clock::now();
    const WriteOptions wo;
    auto w = write_scene(scene, j.output, wo);
    t.s[kWrite] = since(t0);
    if (!w) std::fprintf(stderr, "%s\n", w.error().to_string().c_str());
    return bool(w);
}

// The peer: draco_decoder (a separate program, as a user would run it) writes a
// PLY; OpenMesh reads it, refines with ModifiedButterflyT, computes normals and
// writes the output.
bool peer_job(const fs::path& drc, const fs::path& decoded_ply, const fs::path& output, int levels,
              Timing& t) {
    auto t0 = Clock::now();
    const Timing dec =
        run_program({"/usr/bin/draco_decoder", "-i", drc.string(), "-o", decoded_ply.string()});
    t.s[kDecode] = since(t0);
    if (!dec.ok) return false;
    t0 = Clock::now();
    OpenMeshTriMesh mesh;
    if (!OpenMesh::IO::read_mesh(mesh, decoded_ply.string())) return false;
    t.s[kRead] = since(t0);
    t0 = Clock::now();
    OpenMesh::Subdivider::Uniform::ModifiedButterflyT<OpenMeshTriMesh> mbs;
    mbs.attach(mesh);
    mbs(static_cast<std::size_t>(levels));
    mbs.detach();
    t.s[kRefine] = since(t0);
    t0 = Clock::now();
    mesh.request_face_normals();
    mesh.request_vertex_normals();
    mesh.update_normals();
    t.s[kNormals] = since(t0);
    t0 = Clock::now();
    OpenMesh::IO::Options wopt = OpenMesh::IO::Options::VertexNormal;
    if (output.extension() == ".ply") wopt += OpenMesh::IO::Options::Binary;
    const bool ok = OpenMesh::IO::write_mesh(mesh, output.string(), wopt);
    t.s[kWrite] = since(t0);
    return ok;
}

std::uint64_t bytes_of(const fs::path& p) {
    std::error_code ec;
    const auto n = fs::file_size(p, ec);
    return ec ? 0 : n;
}

void row(const std::string& who, const std::string& label, const Timing& t, std::uint64_t bytes,
         double cli) {
    std::printf("| %s | %s |", who.c_str(), label.c_str());
    for (int k = 0; k < kStages; ++k) std::printf(" %.3f |", t.s[k]);
    char cli_text[32] = "-";
    if (cli > 0) std::snprintf(cli_text, sizeof cli_text, "%.3f", cli);
    std::printf(" %.3f | %s | %.1f | %.0f |%s\n", t.total, cli_text, double(bytes) / 1048576.0,
                t.peak_mib, t.ok ? "" : " FAILED");
    std::fflush(stdout);
}

}  // namespace

int end_to_end_main(int argc, char** argv) {
    int runs = 3;
    std::string only;  // --only TEXT: the rows whose case contains TEXT
    fs::path horse_ply =
        fs::path(MESHPOST_SHARED_MODELS_DIR) / "common-3d-test-models" / "horse.ply";
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc)
            runs = std::max(1, std::atoi(argv[++i]));
        else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc)
            only = argv[++i];
        else if (std::strcmp(argv[i], "--end-to-end") != 0)
            horse_ply = argv[i];
    }
    const fs::path dir = fs::temp_directory_path() / ("meshpost-e2e-" + std::to_string(getpid()));
    fs::create_directories(dir);
    // Inputs.
    {
        auto horse = read_scene(horse_ply);
        if (!horse) {
            std::fprintf(stderr, "meshpost_bench: cannot read %s (is ../shared/models there?)\n",
                         horse_ply.string().c_str());
            return 1;
        }
        const WriteOptions wo;
        if (!write_scene(horse->scene, dir / "horse.drc", wo)) return 1;
        auto h = read_scene(dir / "horse.drc");
        if (!h) return 1;
        RefineOptions ro;
        ro.levels = 2;
        ro.uniform = true;
        auto big = refine(h->scene, ro, 1);
        if (!big) return 1;
        if (!write_scene(big->scene, dir / "big.drc", wo) ||
            !write_scene(big->scene, dir / "big.ply", wo))
            return 1;
        for (Shape& s : big->scene.shapes) s.mesh.attributes.clear();
        if (!write_scene(big->scene, dir / "big-pos.ply", wo)) return 1;
    }
    const fs::path horse = dir / "horse.drc", big_drc = dir / "big.drc", big_ply = dir / "big.ply",
                   big_pos_ply = dir / "big-pos.ply";
    std::printf(
        "inputs: %s (%.2f MiB), %s (%.2f MiB), %s (%.2f MiB); median of %d runs, each "
        "in a fresh process\n\n",
        horse.filename().c_str(), bytes_of(horse) / 1048576.0, big_drc.filename().c_str(),
        bytes_of(big_drc) / 1048576.0, big_ply.filename().c_str(), bytes_of(big_ply) / 1048576.0,
        runs);
    std::printf(
        "| pipeline | case | read s | decode s | refine s | normals s | write s | total "
        "s | CLI s | output MiB | peak RSS MiB |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    const std::vector<Job> jobs = {
        {"horse.drc -> glb, -l 2", horse, dir / "out.glb", 2, true},
        {"horse.drc -> wrl, -l 2", horse, dir / "out.wrl", 2, true},
        {"horse.drc -> x3d, -l 2", horse, dir / "out.x3d", 2, true},
        {"horse.drc -> obj, -l 2", horse, dir / "out.obj", 2, true},
        {"horse.drc -> ply, -l 2", horse, dir / "out.ply", 2, true},
        {"big.drc -> glb", big_drc, dir / "big-out.glb", 0, true},
        {"big.drc -> glb, no isolation", big_drc, dir / "big-out.glb", 0, false},
        {"big.ply -> glb", big_ply, dir / "big-ply-out.glb", 0, true},
        {"big-pos.ply -> glb", big_pos_ply, dir / "big-pos-out.glb", 0, true},
    };
    // MESHPOST_BENCH_CLI: another meshpost binary for the CLI column (e.g. main's).
    const char* cli_env = std::getenv("MESHPOST_BENCH_CLI");
    const std::string cli_path = cli_env != nullptr ? cli_env : MESHPOST_CLI;
    std::vector<double> totals;
    for (const Job& j : jobs) {
        if (!only.empty() && j.label.find(only) == std::string::npos) {
            totals.push_back(0);
            continue;
        }
        std::vector<Timing> t, cli;
        for (int r = 0; r < runs; ++r) {
            t.push_back(in_child([&](Timing& tt) { return meshpost_job(j, tt); }));
            std::vector<std::string> args = {cli_path,          j.levels > 0 ? "refine" : "convert",
                                             j.input.string(),  "-o",
                                             j.output.string(), "-q"};
            if (j.levels > 0) {
                args.insert(args.end(), {"--uniform", "-l", std::to_string(j.levels)});
            }
            if (!j.isolate) args.push_back("--no-decode-isolation");
            cli.push_back(run_program(args));
        }
        const Timing m = median(t);
        row("meshpost", j.label, m, bytes_of(j.output), median(cli).total);
        totals.push_back(m.total);
    }
    const bool have_decoder = access("/usr/bin/draco_decoder", X_OK) == 0;
    if (!only.empty()) {
        // --only: no peer rows
    } else if (!have_decoder) {
        std::printf("\n(no /usr/bin/draco_decoder: the peer pipeline is not run)\n");
    } else {
        // OpenMesh writes neither glTF nor VRML: its binary PLY stands for the binary
        // output, its OBJ for the text output.
        struct Peer {
            std::string label;
            fs::path output;
            std::size_t versus;  // the meshpost row it is compared with
        };
        const std::vector<Peer> peers = {
            {"horse.drc -> ply (binary; vs meshpost glb)", dir / "peer.ply", 0},
            {"horse.drc -> obj (text; vs meshpost wrl)", dir / "peer.obj", 1},
        };
        for (const Peer& p : peers) {
            std::vector<Timing> t;
            for (int r = 0; r < runs; ++r)
                t.push_back(in_child([&](Timing& tt) {
                    return peer_job(horse, dir / "peer-decoded.ply", p.output, 2, tt);
                }));
            const Timing m = median(t);
            row("draco_decoder + OpenMesh", p.label, m, bytes_of(p.output), 0);
            std::printf("|  | ratio peer / meshpost (%s) | | | | | | %.1fx | | | |\n",
                        jobs[p.versus].label.c_str(), m.total / totals[p.versus]);
        }
    }
    std::error_code ec;
    fs::remove_all(dir, ec);
    return 0;
}
