// SPDX-License-Identifier: Apache-2.0
#include "io/sandbox/decode_guard.h"

#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <new>
#include <thread>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MESHPOST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define MESHPOST_ASAN 1
#endif
#ifdef MESHPOST_ASAN
// The sanitizer allocator's interface (sanitizer/allocator_interface.h ships with
// clang but not with gcc 12, whose libasan exports the same functions).
extern "C" {
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*,
                                                                  std::size_t),
                                              void (*free_hook)(const volatile void*));
int __sanitizer_get_ownership(const volatile void* p);
std::size_t __sanitizer_get_allocated_size(const volatile void* p);
}
#endif

namespace meshpost::detail {

void write_mesh(ByteWriter& w, const Mesh& mesh) {
    w.vec(mesh.positions);
    w.vec(mesh.indices);
    w.u64(mesh.attributes.size());
    for (const AttributeChannel& ch : mesh.attributes) {
        w.str(ch.name);
        w.u8(static_cast<std::uint8_t>(ch.kind));
        w.u8(static_cast<std::uint8_t>(ch.binding));
        w.u8(ch.components);
        w.vec(ch.values);
        w.vec(ch.indices);
    }
    const Quantization& q = mesh.quantization;
    w.f64(q.step);
    for (const double o : q.origin) w.f64(o);
    w.f64(q.range);
    w.u8(q.bits);
    w.u8(q.has_grid ? 1 : 0);
}

bool read_mesh(ByteReader& r, Mesh& mesh) {
    std::uint64_t channels = 0;
    if (!r.vec(mesh.positions) || !r.vec(mesh.indices) || !r.u64(channels) || channels > 4096)
        return false;
    mesh.attributes.resize(static_cast<std::size_t>(channels));
    for (AttributeChannel& ch : mesh.attributes) {
        std::uint8_t kind = 0, binding = 0;
        if (!r.str(ch.name) || !r.u8(kind) || !r.u8(binding) || !r.u8(ch.components) ||
            !r.vec(ch.values) || !r.vec(ch.indices) ||
            kind > static_cast<std::uint8_t>(AttributeKind::Generic) ||
            binding > static_cast<std::uint8_t>(Binding::PerCorner))
            return false;
        ch.kind = static_cast<AttributeKind>(kind);
        ch.binding = static_cast<Binding>(binding);
    }
    Quantization& q = mesh.quantization;
    std::uint8_t has_grid = 0;
    if (!r.f64(q.step) || !r.f64(q.origin[0]) || !r.f64(q.origin[1]) || !r.f64(q.origin[2]) ||
        !r.f64(q.range) || !r.u8(q.bits) || !r.u8(has_grid) || !(q.step >= 0))
        return false;
    q.has_grid = has_grid != 0;
    return true;
}

namespace {

constexpr int kExitOverBudget = 86;  // the allocator hook's exit status (sanitizer builds)

#ifdef MESHPOST_ASAN
// Sanitizer builds: RLIMIT_AS cannot be used (the shadow memory alone is terabytes
// of address space), so the child counts live heap bytes in the allocator's hooks
// and leaves as soon as they pass the budget -- before the memory is touched.
// The hooks are installed at start-up so that they run before libFuzzer's.
std::atomic<bool> g_hook_active{false};
// Signed: blocks allocated before the child started are freed and subtracted too.
std::atomic<std::int64_t> g_hook_live{0};
std::int64_t g_hook_budget = 0;

void on_malloc(const volatile void* /*ptr*/, std::size_t size) {
    if (!g_hook_active.load(std::memory_order_relaxed)) return;
    const auto n = static_cast<std::int64_t>(size);
    if (n > g_hook_budget ||
        g_hook_live.fetch_add(n, std::memory_order_relaxed) + n > g_hook_budget)
        _exit(kExitOverBudget);
}

void on_free(const volatile void* ptr) {
    if (!g_hook_active.load(std::memory_order_relaxed) || ptr == nullptr) return;
    if (__sanitizer_get_ownership(ptr))
        g_hook_live.fetch_sub(static_cast<std::int64_t>(__sanitizer_get_allocated_size(ptr)),
                              std::memory_order_relaxed);
}

[[maybe_unused]] const bool g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free) != 0;

void limit_memory(std::uint64_t budget) {
    g_hook_budget = static_cast<std::int64_t>(budget);
    g_hook_live.store(0);
    g_hook_active.store(true);
}
#else
void limit_memory(std::uint64_t budget) {
    // The child inherits the parent's address space; allow that plus the budget.
    std::uint64_t pages = 0;
    if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
        unsigned long long size = 0;
        if (std::fscanf(f, "%llu", &size) == 1) pages = size;
        std::fclose(f);
    }
    const std::uint64_t current = pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
    const rlimit lim{static_cast<rlim_t>(current + budget), static_cast<rlim_t>(current + budget)};
    setrlimit(RLIMIT_AS, &lim);
}
#endif

std::string mib(std::uint64_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

[[noreturn]] void child_main(
    int fd, const GuardBudget& budget,
    const std::function<Result<std::vector<std::uint8_t>>(const ReadContext&)>& work,
    const ReadContext& ctx) {
    const rlimit cpu{budget.cpu_seconds, budget.cpu_seconds + 1};
    setrlimit(RLIMIT_CPU, &cpu);
    limit_memory(budget.memory_bytes);
    Diagnostics diagnostics;
    ReadContext child_ctx = ctx;
    child_ctx.diagnostics = &diagnostics;
    ByteWriter w;
    try {
        Result<std::vector<std::uint8_t>> r = work(child_ctx);
        if (r) {
            w.u8(0);
            w.vec(*r);
        } else {
            w.u8(1);
            write_error(w, r.error());
        }
    } catch (const std::bad_alloc&) {
        w = ByteWriter();
        w.u8(2);  // over the memory budget
    } catch (const std::exception& e) {
        w = ByteWriter();
        w.u8(1);
        write_error(w, make_error(ErrorCode::Internal, std::string("decoder threw: ") + e.what(),
                                  ctx.at()));
    }
    write_diagnostics(w, diagnostics);
    _exit(write_all(fd, w.bytes()) ? 0 : 3);
}

}  // namespace

GuardBudget guard_budget(const ReadContext& ctx) {
    GuardBudget b;
    if (ctx.options != nullptr) {
        b.memory_bytes = ctx.options->limits.max_decode_memory;
        b.cpu_seconds = ctx.options->limits.max_decode_seconds;
    }
    return b;
}

Result<std::vector<std::uint8_t>> run_guarded(
    const std::function<Result<std::vector<std::uint8_t>>(const ReadContext&)>& work,
    const ReadContext& ctx, const std::string& what) {
    if (ctx.options != nullptr && !ctx.options->limits.isolate_decoders) return work(ctx);
    const GuardBudget budget = guard_budget(ctx);
    const int fd = memfd_create("meshpost-decode", MFD_CLOEXEC);
    if (fd < 0)
        return make_error(
            ErrorCode::Internal,
            "cannot create a memfd for the " + what + " decoder process: " + std::strerror(errno),
            ctx.at());
    std::fflush(nullptr);  // nothing buffered is written twice
    const pid_t pid = fork();
    if (pid < 0) {
        const int err = errno;
        ::close(fd);
        return make_error(ErrorCode::Internal,
                          "cannot fork the " + what + " decoder process: " + std::strerror(err),
                          ctx.at());
    }
    if (pid == 0) child_main(fd, budget, work, ctx);
    // Wait with a wall-clock bound as well: a child forked from a threaded process
    // can block on a lock another thread held at fork time, which no CPU limit sees.
    int status = 0;
    bool timed_out = false;
    {
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::seconds(2 * std::uint64_t{budget.cpu_seconds} + 10);
        auto pause = std::chrono::microseconds(50);
        for (;;) {
            const pid_t done = waitpid(pid, &status, WNOHANG);
            if (done == pid || (done < 0 && errno != EINTR)) break;
            if (std::chrono::steady_clock::now() > deadline) {
                kill(pid, SIGKILL);
                while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
                }
                timed_out = true;
                break;
            }
            std::this_thread::sleep_for(pause);
            pause = std::min(pause * 2, std::chrono::microseconds(20000));
        }
    }
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    auto over_memory = [&] {
        return make_error(ErrorCode::LimitExceeded,
                          what + " decoding needs more than " + mib(budget.memory_bytes) +
                              " (corrupt counts in the file?; raise it with "
                              "--max-decode-memory)",
                          ctx.at());
    };
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        if (timed_out)
            return make_error(ErrorCode::LimitExceeded,
                              what + " decoder process did not finish in " +
                                  std::to_string(2 * budget.cpu_seconds + 10) +
                                  " s of wall-clock time (blocked?)",
                              ctx.at());
        if (sig == SIGXCPU || sig == SIGKILL)
            return make_error(ErrorCode::LimitExceeded,
                              what + " decoding took more than " +
                                  std::to_string(budget.cpu_seconds) +
                                  " s of CPU (raise it with --max-decode-seconds)",
                              ctx.at());
        return make_error(ErrorCode::Parse,
                          what + " decoder crashed on this input (signal " + std::to_string(sig) +
                              ", " + strsignal(sig) + "): the file is corrupt",
                          ctx.at());
    }
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (code == kExitOverBudget) return over_memory();
    if (code != 0)
        return make_error(ErrorCode::Parse,
                          what + " decoder process failed (exit status " + std::to_string(code) +
                              "): the file is corrupt",
                          ctx.at());
    std::vector<std::uint8_t> bytes;
    if (!read_whole(fd, bytes))
        return make_error(ErrorCode::Internal, "cannot read the decoder result", ctx.at());
    ByteReader r(bytes);
    std::uint8_t tag = 0;
    std::vector<std::uint8_t> payload;
    Error error;
    bool ok = r.u8(tag);
    if (ok && tag == 0) {
        ok = r.vec(payload);
    } else if (ok && tag == 1) {
        ok = read_error(r, error);
    }
    Diagnostics diagnostics;
    ok = ok && read_diagnostics(r, diagnostics);
    if (ok && ctx.diagnostics)
        for (Diagnostic& d : diagnostics) ctx.diagnostics->push_back(std::move(d));
    if (!ok || !r.at_end())
        return make_error(ErrorCode::Internal, "malformed result from the " + what + " decoder",
                          ctx.at());
    if (tag == 2) return over_memory();
    if (tag == 1) return error;
    return payload;
}

Result<Mesh> run_guarded_mesh(const std::function<Result<Mesh>(const ReadContext&)>& decode,
                              const ReadContext& ctx, const std::string& what) {
    auto work = [&](const ReadContext& c) -> Result<std::vector<std::uint8_t>> {
        MESHPOST_ASSIGN_OR_RETURN(const Mesh m, decode(c));
        ByteWriter w;
        write_mesh(w, m);
        return std::move(w.bytes());
    };
    MESHPOST_ASSIGN_OR_RETURN(const std::vector<std::uint8_t> encoded,
                              run_guarded(work, ctx, what));
    Mesh mesh;
    ByteReader r(encoded);
    if (!read_mesh(r, mesh) || !r.at_end())
        return make_error(ErrorCode::Internal, "malformed mesh from the " + what + " decoder",
                          ctx.at());
    return mesh;
}

}  // namespace meshpost::detail
