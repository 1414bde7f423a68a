#include "core/worker_processes.h"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <new>

#include "core/wire.h"

namespace meshpost::detail {

namespace {

// Shared between this process and its workers (an anonymous shared mapping).
struct Board {
    std::atomic<std::uint64_t> next{0};  ///< the next task nobody has taken
    std::atomic<std::uint64_t> done{0};  ///< tasks whose bytes are written
    // Followed by one owner slot per task: 1 + the worker's slot, 0 = not taken.
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

struct Worker {
    pid_t pid = -1;
    int fd = -1;  ///< memfd the worker appends its records to
};

std::string death(int status) {
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        return "its worker process died of signal " + std::to_string(sig) + " (" + strsignal(sig) +
               ")";
    }
    return "its worker process exited with status " +
           std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + " before finishing it";
}

}  // namespace

std::vector<TaskOutcome> run_in_worker_processes(
    std::size_t count, unsigned workers,
    const std::function<std::vector<std::uint8_t>(std::size_t)>& task,
    const std::function<void(std::size_t)>& on_progress, const volatile std::sig_atomic_t* stop) {
    std::vector<TaskOutcome> out(count);
    if (workers > count) workers = static_cast<unsigned>(count);
    const std::size_t map_size = sizeof(Board) + count * sizeof(std::atomic<std::uint32_t>);
    void* map = mmap(nullptr, map_size, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (map == MAP_FAILED) workers = 0;
    Board* board = map == MAP_FAILED ? nullptr : new (map) Board;
    auto* owner = map == MAP_FAILED ? nullptr
                                    : reinterpret_cast<std::atomic<std::uint32_t>*>(
                                          static_cast<char*>(map) + sizeof(Board));
    for (std::size_t i = 0; owner && i < count; ++i) new (&owner[i]) std::atomic<std::uint32_t>(0);

    // A worker: take indices until none are left; append [index][size][bytes] to
    // its memfd after each task, so that a later crash loses only the task it hits.
    const pid_t parent = getpid();
    auto worker_main = [&](std::uint32_t slot, int fd) {
        // Die with the parent, as threads would: `timeout meshpost ...` kills only it.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (getppid() != parent) _exit(0);
        for (std::uint64_t i = board->next++; i < count; i = board->next++) {
            owner[i].store(slot + 1);
            std::vector<std::uint8_t> bytes;
            try {
                bytes = task(static_cast<std::size_t>(i));
            } catch (...) {
                _exit(4);  // the task's own failures are in its bytes; this is a bug
            }
            ByteWriter w;
            w.u64(i);
            w.vec(bytes);
            if (!write_all(fd, w.bytes())) _exit(3);
            board->done++;
        }
        _exit(0);
    };

    std::vector<Worker> pool;
    auto spawn = [&](std::uint32_t slot) -> bool {
        const int fd = memfd_create("meshpost-worker", MFD_CLOEXEC);
        if (fd < 0) return false;
        std::fflush(nullptr);  // nothing buffered is written twice
        const pid_t pid = fork();
        if (pid < 0) {
            ::close(fd);
            return false;
        }
        if (pid == 0) worker_main(slot, fd);
        if (slot < pool.size())
            pool[slot] = Worker{pid, fd};
        else
            pool.push_back(Worker{pid, fd});
        return true;
    };
    for (unsigned k = 0; k < workers; ++k)
        if (!spawn(k)) break;
    on_progress(0);  // the workers are forked: this process may start threads now

    // Collects a finished worker's records; its claimed, unreported task fails.
    std::vector<std::uint8_t> record_bytes;
    auto collect = [&](std::uint32_t slot, int status) {
        Worker& wk = pool[slot];
        if (read_whole(wk.fd, record_bytes)) {
            ByteReader r(record_bytes);
            std::uint64_t i = 0;
            std::vector<std::uint8_t> bytes;
            while (r.u64(i) && i < count && r.vec(bytes)) {
                out[i].done = true;
                out[i].bytes = std::move(bytes);
                bytes = {};
            }
        }
        ::close(wk.fd);
        wk = Worker{};
        for (std::size_t i = 0; i < count; ++i)
            if (owner[i].load() == slot + 1 && !out[i].done) {
                out[i].failure = death(status);
                owner[i].store(0xffffffffu);  // reported; a new worker in this slot is not blamed
            }
    };

    std::size_t last_done = 0;
    bool stopped = false;
    for (bool any_live = !pool.empty(); any_live;) {
        any_live = false;
        if (stop && *stop && !stopped) {
            stopped = true;  // finished tasks are in the memfds; collect() reads them
            for (const Worker& wk : pool)
                if (wk.pid > 0) kill(wk.pid, SIGKILL);
        }
        for (std::uint32_t slot = 0; slot < pool.size(); ++slot) {
            if (pool[slot].pid < 0) continue;
            int status = 0;
            const pid_t got = waitpid(pool[slot].pid, &status, WNOHANG);
            if (got == 0 || (got < 0 && errno == EINTR)) {
                any_live = true;
                continue;
            }
            collect(slot, status);
            // A worker that died early leaves tasks nobody has taken.
            if (!stopped && board->next.load() < count && spawn(slot)) any_live = true;
        }
        if (const std::size_t d = board->done.load(); d != last_done) on_progress(last_done = d);
        if (any_live) usleep(10000);
    }

    // Tasks no worker took (none could be forked, or a replacement could not be): here.
    for (std::size_t i = 0; i < count && !stopped && !(stop && *stop); ++i) {
        if (out[i].done || !out[i].failure.empty()) continue;
        out[i].bytes = task(i);
        out[i].done = true;
        on_progress(++last_done);
    }
    if (map != MAP_FAILED) munmap(map, map_size);
    return out;
}

}  // namespace meshpost::detail
