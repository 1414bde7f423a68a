// SPDX-License-Identifier: Apache-2.0
// The batch worker pool (core/worker_processes.h): every task runs once, in a
// worker process; a dying worker costs only its task; decoder forks inside the
// workers are safe even in sanitizer builds.
#include "core/worker_processes.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "core/wire.h"
#include "io/sandbox/decode_guard.h"

namespace meshpost {
namespace {

std::vector<std::uint8_t> pid_and_index(std::size_t i) {
    detail::ByteWriter w;
    w.u64(i);
    w.u64(static_cast<std::uint64_t>(getpid()));
    return std::move(w.bytes());
}

struct Seen {
    std::uint64_t index = 0, pid = 0;
};

Seen read_back(const detail::TaskOutcome& t) {
    Seen s;
    detail::ByteReader r(t.bytes);
    EXPECT_TRUE(r.u64(s.index) && r.u64(s.pid) && r.at_end());
    return s;
}

TEST(WorkerProcesses, EveryTaskRunsOnceInAWorkerAndItsBytesComeBack) {
    for (const unsigned workers : {1u, 2u, 5u}) {
        std::vector<std::size_t> progress;
        auto out = detail::run_in_worker_processes(37, workers, pid_and_index,
                                                   [&](std::size_t d) { progress.push_back(d); });
        ASSERT_EQ(out.size(), 37u);
        for (std::size_t i = 0; i < out.size(); ++i) {
            ASSERT_TRUE(out[i].done) << i << ": " << out[i].failure;
            const Seen s = read_back(out[i]);
            EXPECT_EQ(s.index, i);
            EXPECT_NE(s.pid, static_cast<std::uint64_t>(getpid())) << "task " << i << " ran here";
        }
        ASSERT_FALSE(progress.empty());
        EXPECT_EQ(progress.front(), 0u);
        EXPECT_EQ(progress.back(), 37u);
        for (std::size_t k = 1; k < progress.size(); ++k) EXPECT_LE(progress[k - 1], progress[k]);
    }
}

TEST(WorkerProcesses, NoTasks) {
    auto out = detail::run_in_worker_processes(
        0, 2, [](std::size_t) { return std::vector<std::uint8_t>{1}; }, [](std::size_t) {});
    EXPECT_TRUE(out.empty());
}

TEST(WorkerProcesses, AWorkerThatDiesCostsOnlyItsTask) {
    for (const unsigned workers : {1u, 3u}) {
        auto out = detail::run_in_worker_processes(
            20, workers,
            [](std::size_t i) {
                if (i == 7) raise(SIGKILL);
                if (i == 12) _exit(5);
                return pid_and_index(i);
            },
            [](std::size_t) {});
        for (std::size_t i = 0; i < out.size(); ++i) {
            if (i == 7) {
                EXPECT_FALSE(out[i].done);
                EXPECT_NE(out[i].failure.find("signal 9"), std::string::npos) << out[i].failure;
            } else if (i == 12) {
                EXPECT_FALSE(out[i].done);
                EXPECT_NE(out[i].failure.find("exited with status 5"), std::string::npos)
                    << out[i].failure;
            } else {
                ASSERT_TRUE(out[i].done)
                    << workers << " workers, task " << i << ": " << out[i].failure;
                EXPECT_EQ(read_back(out[i]).index, i);
            }
        }
    }
}

// A dead process not yet reaped (by init, once its parent is gone).
bool is_zombie(pid_t pid) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    std::getline(stat, line);
    const auto paren = line.rfind(')');
    return paren != std::string::npos && paren + 2 < line.size() && line[paren + 2] == 'Z';
}

// `timeout meshpost ...` kills only the parent: its workers must not run on.
TEST(WorkerProcesses, WorkersDieWithTheParent) {
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    const pid_t parent = fork();
    ASSERT_GE(parent, 0);
    if (parent == 0) {
        ::close(fds[0]);
        detail::run_in_worker_processes(
            2, 2,
            [&](std::size_t) {
                const pid_t me = getpid();
                if (::write(fds[1], &me, sizeof me) != sizeof me) _exit(1);
                sleep(60);
                return std::vector<std::uint8_t>{};
            },
            [](std::size_t) {});
        _exit(0);
    }
    ::close(fds[1]);
    pid_t workers[2] = {0, 0};
    for (pid_t& w : workers) ASSERT_EQ(::read(fds[0], &w, sizeof w), ssize_t{sizeof w});
    ::close(fds[0]);
    kill(parent, SIGKILL);
    waitpid(parent, nullptr, 0);
    for (const pid_t w : workers) {
        bool gone = false;
        for (int k = 0; k < 500 && !gone; ++k) {
            gone = kill(w, 0) != 0 || is_zombie(w);
            if (!gone) usleep(10000);
        }
        EXPECT_TRUE(gone) << "worker " << w << " outlived its parent";
    }
}

// The reason the pool exists: guarded decodes (which fork) from several workers at
// once, also in sanitizer builds, where the same from threads can block for good.
TEST(WorkerProcesses, GuardedDecodesInParallelWorkersFinish) {
    ReadOptions ro;
    ro.limits.max_decode_seconds = 20;
    auto out = detail::run_in_worker_processes(
        24, 4,
        [&](std::size_t i) {
            Diagnostics diags;
            const detail::ReadContext ctx{"guarded.bin", {}, &ro, &diags};
            std::vector<std::uint8_t> result;
            for (int k = 0; k < 3; ++k) {
                auto r = detail::run_guarded(
                    [i, k](const detail::ReadContext&) -> Result<std::vector<std::uint8_t>> {
                        // Allocate in the child the way a decoder does.
                        const std::vector<std::vector<int>> junk(200, std::vector<int>(100, k));
                        return std::vector<std::uint8_t>(100 + i, static_cast<std::uint8_t>(k));
                    },
                    ctx, "Test");
                if (!r) return std::vector<std::uint8_t>{};
                result = std::move(*r);
            }
            return result;
        },
        [](std::size_t) {});
    for (std::size_t i = 0; i < out.size(); ++i) {
        ASSERT_TRUE(out[i].done) << out[i].failure;
        ASSERT_EQ(out[i].bytes.size(), 100 + i) << "task " << i << ": the guarded decode failed";
        EXPECT_EQ(out[i].bytes.back(), 2);
    }
}

}  // namespace
}  // namespace meshpost
