// SPDX-License-Identifier: Apache-2.0
// meshpost vs OpenMesh's ModifiedButterflyT on the same meshes in the same run.
// Reports, for both under the same conditions: the warm time (best of the same
// number of runs, freed memory kept by the allocator), the cold time and the peak
// memory in fresh forked children (every page new, as in a command-line run; the
// median of 3 runs each; VmHWM minus the resident size before the job), and their
// ratios.
//
// Usage: meshpost_bench [MESH.obj|.off|.ply] [--quick] [--profile N] [--cold N]
//   default mesh: ../shared/models/common-3d-test-models/stanford-bunny.obj
//   --profile N: only refine the large mesh one uniform level with meshpost, N times
//   (for perf/callgrind; prints the per-run time, no OpenMesh, no ratios).
//   --profile-adaptive N: the same with the adaptive case (2 levels).
//   --profile-small N: the uniform level of --profile on the input mesh itself.
//   --threads T: the --profile runs with T threads inside the level (default 1).
//   --cold N: the same uniform level in N fresh children, each printing its wall
//   time and page faults (a huge page counts as one).
//   --end-to-end [--runs N] [horse.ply]: the whole command stage by stage against
//   draco_decoder + OpenMesh (bench_end_to_end.cpp).
//   --chained N: 3 uniform levels of the mesh in one call (levels 2 and 3 derive
//   their connectivity from the level before) against 3 calls of one level (each
//   builds it), interleaved N times; prints the medians.
// Cases: the mesh (~70k faces) and the mesh after 2 uniform levels (~1.1M faces),
// uniform levels 1, 2, 3 (only 1 for the large mesh) and adaptive (default schedule).
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/ModifiedButterFlyT.hh>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "meshpost/experiment/openmesh_bridge.h"
#include "meshpost/refine.h"

using namespace meshpost;
using Clock = std::chrono::steady_clock;

namespace {

long status_kib(const char* key) {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + std::strlen(key));
    return 0;
}

// One job run once in a fresh child: its peak memory (peak - resident before the
// job) and its wall time, cold: every page it touches is new, as in a command-line
// run. `setup` runs after the resident size is taken and before the clock starts:
// in the memory, not in the time (OpenMesh's copy of the input, refined in place).
struct ChildRun {
    double mib = -1, seconds = -1;
};
ChildRun child_run(
    const std::function<void()>& prepare, const std::function<void()>& job,
    const std::function<void()>& setup = [] {}) {
    int fds[2];
    if (pipe(fds) != 0) return {};
    const pid_t pid = fork();
    if (pid == 0) {
        close(fds[0]);
        prepare();
        // Return the heap kept by mallopt to the kernel and reset the peak, so the
        // job's own allocations are what VmHWM sees.
        malloc_trim(0);
        if (FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
            std::fputs("5", f);
            std::fclose(f);
        }
        const long before = status_kib("VmRSS:");
        setup();
        const auto t0 = Clock::now();
        job();
        ChildRun r;
        r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        r.mib = double(status_kib("VmHWM:") - before) / 1024.0;
        if (write(fds[1], &r, sizeof r) != sizeof r) _exit(1);
        _exit(0);
    }
    close(fds[1]);
    ChildRun r;
    if (read(fds[0], &r, sizeof r) != sizeof r) r = {};
    close(fds[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    return r;
}

// The median time and the median peak of some runs (each on its own).
ChildRun median_run(std::vector<ChildRun> runs) {
    ChildRun m;
    std::sort(runs.begin(), runs.end(),
              [](const ChildRun& a, const ChildRun& b) { return a.seconds < b.seconds; });
    m.seconds = runs[runs.size() / 2].seconds;
    std::sort(runs.begin(), runs.end(),
              [](const ChildRun& a, const ChildRun& b) { return a.mib < b.mib; });
    m.mib = runs[runs.size() / 2].mib;
    return m;
}

// CPU time of this thread: on a shared machine, less noisy than the wall clock.
double cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Best time of job() over `runs`; prepare() runs before each, untimed.
double best_seconds(
    int runs, const std::function<void()>& job, const std::function<void()>& prepare = [] {}) {
    double best = 1e30;
    for (int i = 0; i < runs; ++i) {
        prepare();
        const auto t0 = Clock::now();
        job();
        best = std::min(best, std::chrono::duration<double>(Clock::now() - t0).count());
    }
    return best;
}

RefineOptions options(int levels, bool uniform) {
    RefineOptions o;
    o.levels = levels;
    o.uniform = uniform;
    if (uniform) o.tension = Tension::off();  // the same rules as OpenMesh's
    o.recompute_normals = false;
    o.max_output_faces = 200'000'000;
    return o;
}

}  // namespace

int end_to_end_main(int argc, char** argv);  // bench_end_to_end.cpp

// clang-tidy 16 reports every variable of this main as const-able, loop counters and
// option flags it assigns included (false positives; the same check is right elsewhere).
// NOLINTBEGIN(misc-const-correctness)
int main(int argc, char** argv) {
    for (int i = 1; i < argc; ++i)
        if (std::strcmp(argv[i], "--end-to-end") == 0) return end_to_end_main(argc, argv);
    std::string path =
        std::string(MESHPOST_SHARED_MODELS_DIR) + "/common-3d-test-models/stanford-bunny.obj";
    bool quick = false;
    int profile_runs = 0, cold_runs = 0, chained_runs = 0, attribute_runs = 0;
    unsigned profile_threads = 1;
    bool profile_adaptive = false, profile_small = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--quick") == 0)
            quick = true;
        else if ((std::strcmp(argv[i], "--profile") == 0 ||
                  std::strcmp(argv[i], "--profile-adaptive") == 0 ||
                  std::strcmp(argv[i], "--profile-small") == 0) &&
                 i + 1 < argc) {
            profile_adaptive = std::strcmp(argv[i], "--profile-adaptive") == 0;
            profile_small = std::strcmp(argv[i], "--profile-small") == 0;
            profile_runs = std::atoi(argv[++i]);
        } else if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
            profile_threads = static_cast<unsigned>(std::atoi(argv[++i]));
        } else if (std::strcmp(argv[i], "--cold") == 0 && i + 1 < argc) {
            cold_runs = std::atoi(argv[++i]);
        } else if (std::strcmp(argv[i], "--attributes") == 0 && i + 1 < argc) {
            attribute_runs = std::atoi(argv[++i]);
        } else if (std::strcmp(argv[i], "--chained") == 0 && i + 1 < argc) {
            chained_runs = std::atoi(argv[++i]);
        } else
            path = argv[i];
    }
    OpenMeshTriMesh loaded;
    if (!OpenMesh::IO::read_mesh(loaded, path)) {
        std::fprintf(stderr, "meshpost_bench: cannot read %s (is ../shared/models there?)\n",
                     path.c_str());
        return 1;
    }
    const Mesh small = from_openmesh(loaded);
    auto big_r = refine(small, options(2, true));
    if (!big_r) return 1;
    const Mesh big = std::move(big_r->mesh);
    // Page faults on first touch cost ~10 us each on this machine's VMs; for the
    // timings, freed memory stays in the heap so that repeated runs measure the
    // algorithms, not the kernel (both peers alike). Memory is measured first, with
    // glibc's defaults (large blocks mapped, and returned when freed): the children
    // must not inherit a heap of freed blocks, whose reuse would make their peaks
    // depend on where the heap put things.
    auto keep_freed_memory = [] {
        mallopt(M_MMAP_THRESHOLD, 1 << 30);
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
    };
    if (profile_runs > 0) {
        keep_freed_memory();
        RefineOptions o = profile_adaptive ? options(2, false) : options(1, true);
        o.threads = profile_threads;
        const Mesh& in = profile_small ? small : big;
        for (int i = 0; i < profile_runs; ++i) {
            const auto t0 = Clock::now();
            const double c0 = cpu_seconds();
            auto r = refine(in, o);
            std::printf("%zu -> %zu faces: %.4f s (cpu %.4f s)\n", in.face_count(),
                        r ? r->mesh.face_count() : 0,
                        std::chrono::duration<double>(Clock::now() - t0).count(),
                        cpu_seconds() - c0);
        }
        return 0;
    }

    if (chained_runs > 0) {
        keep_freed_memory();
        std::vector<double> one_call, chained;
        auto seconds = [](const std::function<void()>& job) {
            const auto t0 = Clock::now();
            job();
            return std::chrono::duration<double>(Clock::now() - t0).count();
        };
        for (int i = 0; i < chained_runs; ++i) {
            one_call.push_back(seconds([&] { (void)refine(small, options(3, true)); }));
            chained.push_back(seconds([&] {
                Mesh m = small;
                for (int level = 0; level < 3; ++level)
                    m = std::move(refine(m, options(1, true))->mesh);
            }));
        }
        auto median = [](std::vector<double> v) {
            std::sort(v.begin(), v.end());
            return v[v.size() / 2];
        };
        std::printf(
            "%zu faces, 3 uniform levels: one call %.3f s, three calls %.3f s (medians of %d)\n",
            small.face_count(), median(one_call), median(chained), chained_runs);
        return 0;
    }

    if (attribute_runs > 0) {
        // The 1.1M uniform level with attribute channels, as glTF and OBJ inputs carry them
        // (meshpost only: OpenMesh's subdivider refines positions alone), in fresh
        // children, interleaved; medians of attribute_runs.
        struct Channel {
            const char* name;
            AttributeKind kind;
            std::uint8_t components;
            Binding binding;
        };
        // Per-corner channels index the vertex's value (no seams), as OBJ's vt do.
        auto with = [&](std::initializer_list<Channel> channels) {
            Mesh m = big;
            for (const Channel& ch : channels) {
                AttributeChannel a;
                a.name = ch.name;
                a.kind = ch.kind;
                a.components = ch.components;
                a.binding = ch.binding;
                a.values.resize(m.vertex_count() * ch.components);
                for (std::size_t i = 0; i < a.values.size(); ++i)
                    a.values[i] = float(i % 97) / 97.0f;
                if (ch.binding == Binding::PerCorner) a.indices = m.indices;
                m.attributes.push_back(std::move(a));
            }
            return m;
        };
        constexpr auto kPerVertex = Binding::PerVertex;
        struct Variant {
            const char* name;
            Mesh mesh;
            bool recompute_normals;
        };
        const Variant variants[] = {
            {"no channel", big, false},
            {"COLOR_0 (vec3)", with({{"COLOR_0", AttributeKind::Color, 3, kPerVertex}}), false},
            {"COLOR_0 (vec4) + TEXCOORD_0",
             with({{"COLOR_0", AttributeKind::Color, 4, kPerVertex},
                   {"TEXCOORD_0", AttributeKind::TexCoord, 2, kPerVertex}}),
             false},
            {"NORMAL + TEXCOORD_0, normals recomputed (glTF default job)",
             with({{"NORMAL", AttributeKind::Normal, 3, kPerVertex},
                   {"TEXCOORD_0", AttributeKind::TexCoord, 2, kPerVertex}}),
             true},
            {"TEXCOORD_0 per corner (OBJ vt)",
             with({{"TEXCOORD_0", AttributeKind::TexCoord, 2, Binding::PerCorner}}), false},
        };
        constexpr int kVariants = sizeof variants / sizeof variants[0];
        std::vector<ChildRun> runs[kVariants];
        for (int i = 0; i < attribute_runs; ++i)
            for (int v = 0; v < kVariants; ++v) {
                RefineOptions o = options(1, true);
                o.recompute_normals = variants[v].recompute_normals;
                runs[v].push_back(child_run([] {}, [&] { auto r = refine(variants[v].mesh, o); }));
            }
        for (int v = 0; v < kVariants; ++v) {
            const ChildRun m = median_run(runs[v]);
            std::printf("%zu -> %zu faces, %s: cold %.3f s, peak %.1f MiB (medians of %d)\n",
                        big.face_count(), 4 * big.face_count(), variants[v].name, m.seconds, m.mib,
                        attribute_runs);
        }
        return 0;
    }

    if (cold_runs > 0) {
        // The 1.1M uniform level in fresh children: wall time and the page faults
        // the run takes (a huge page counts as one).
        for (int i = 0; i < cold_runs; ++i) {
            const pid_t pid = fork();
            if (pid == 0) {
                rusage u0{}, u1{};
                getrusage(RUSAGE_SELF, &u0);
                const auto t0 = Clock::now();
                auto r = refine(big, options(1, true));
                const double t = std::chrono::duration<double>(Clock::now() - t0).count();
                getrusage(RUSAGE_SELF, &u1);
                std::printf("cold %zu -> %zu faces: %.3f s, %ld page faults\n", big.face_count(),
                            r ? r->mesh.face_count() : 0, t, u1.ru_minflt - u0.ru_minflt);
                std::fflush(stdout);
                _exit(0);
            }
            int st = 0;
            waitpid(pid, &st, 0);
        }
        return 0;
    }

    struct Case {
        const char* name;
        const Mesh* mesh;
        int levels;
        bool uniform;
    };
    std::vector<Case> cases = {{"bunny", &small, 1, true},    {"bunny", &small, 2, true},
                               {"bunny", &small, 3, true},    {"bunny", &small, 3, false},
                               {"bunny-1.1M", &big, 1, true}, {"bunny-1.1M", &big, 2, false}};
    if (quick) cases.resize(2);
    std::printf("mesh: %s (%zu vertices, %zu faces); large: %zu faces\n", path.c_str(),
                small.vertex_count(), small.face_count(), big.face_count());
    std::printf(
        "| mesh | faces in | levels | mode | faces out | meshpost s | OpenMesh s | speed-up | "
        "meshpost cold s | OpenMesh cold s | cold speed-up | meshpost MiB | OpenMesh MiB | "
        "memory ratio |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    // OpenMesh: uniform with the same number of levels (it has no adaptive mode). It
    // refines in place, so its job starts from a copy of the input: the copy is
    // outside its timed part, and part of its memory (both peaks are then the output
    // plus working memory; meshpost's input is const and never copied).
    auto openmesh_job = [](OpenMeshTriMesh& om, int levels) {
        OpenMesh::Subdivider::Uniform::ModifiedButterflyT<OpenMeshTriMesh> mbs;
        mbs.attach(om);
        mbs(static_cast<std::size_t>(levels));
        mbs.detach();
    };
    // Cold: each job in fresh children, every page new (as a command-line run); the
    // median of kColdRuns, the two peers' children interleaved.
    constexpr int kColdRuns = 3;
    std::vector<std::pair<ChildRun, ChildRun>> cold;  // per case: meshpost, OpenMesh
    for (const Case& c : cases) {
        const RefineOptions o = options(c.levels, c.uniform);
        const OpenMeshTriMesh om_in = to_openmesh(*c.mesh);
        std::vector<ChildRun> ours, theirs;
        for (int k = 0; k < kColdRuns; ++k) {
            ours.push_back(child_run([] {}, [&] { auto r = refine(*c.mesh, o); }));
            OpenMeshTriMesh om;
            theirs.push_back(
                child_run([] {}, [&] { openmesh_job(om, c.levels); }, [&] { om = om_in; }));
        }
        cold.emplace_back(median_run(ours), median_run(theirs));
    }
    // Warm: the best of the same number of runs for both, freed memory kept.
    keep_freed_memory();
    for (std::size_t ci = 0; ci < cases.size(); ++ci) {
        const Case& c = cases[ci];
        const auto& [ours_cold, theirs_cold] = cold[ci];
        const RefineOptions o = options(c.levels, c.uniform);
        std::size_t faces_out = 0;
        const int runs = c.mesh->face_count() > 500000 ? 3 : 5;
        const double ours = best_seconds(runs, [&] {
            auto r = refine(*c.mesh, o);
            faces_out = r ? r->mesh.face_count() : 0;
        });
        const OpenMeshTriMesh om_in = to_openmesh(*c.mesh);
        OpenMeshTriMesh om;
        const double theirs = best_seconds(
            runs, [&] { openmesh_job(om, c.levels); }, [&] { om = om_in; });
        std::printf(
            "| %s | %zu | %d | %s | %zu | %.3f | %.3f | %.1fx | %.3f | %.3f | %.1fx | %.0f | %.0f "
            "| "
            "%.2f |\n",
            c.name, c.mesh->face_count(), c.levels,
            c.uniform ? "uniform" : "adaptive (vs OM uniform)", faces_out, ours, theirs,
            theirs / ours, ours_cold.seconds, theirs_cold.seconds,
            theirs_cold.seconds / ours_cold.seconds, ours_cold.mib, theirs_cold.mib,
            theirs_cold.mib > 0 ? ours_cold.mib / theirs_cold.mib : 0.0);
        std::fflush(stdout);
    }
    return 0;
}
// NOLINTEND(misc-const-correctness)
