// Batch parallelism in processes, not threads. Every file's decode may fork a
// decoder child (io/decode_guard.h); forking from a process whose other threads
// are allocating can leave the child blocked on an allocator lock for good (gcc
// 12's libasan takes no locks around fork). A worker process is single-threaded,
// so its forks are safe, and a worker that crashes costs its one file, not the run.
#pragma once

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace meshpost::detail {

struct TaskOutcome {
    bool done = false;                ///< the task ran and its bytes arrived
    std::vector<std::uint8_t> bytes;  ///< what the task returned
    std::string failure;              ///< when !done: why (the worker died, ...)
};

/// Runs task(i) for every i in [0, count) in up to `workers` forked worker
/// processes, each taking the next index nobody has taken. A task's bytes come
/// back to this process; a worker that dies is replaced while tasks remain, and
/// the task it was on gets a failure naming the signal or exit status.
/// `on_progress(done)` is called from this thread, first with 0 once the workers
/// are forked (threads started from then on are not in them), then as tasks
/// finish. Tasks no worker could take run here, one after another.
/// When `*stop` becomes non-zero (a signal handler's flag), the workers are
/// killed and no task is started any more: what finished is returned as done, the
/// rest neither done nor failed.
std::vector<TaskOutcome> run_in_worker_processes(
    std::size_t count, unsigned workers,
    const std::function<std::vector<std::uint8_t>(std::size_t)>& task,
    const std::function<void(std::size_t)>& on_progress,
    const volatile std::sig_atomic_t* stop = nullptr);

}  // namespace meshpost::detail
