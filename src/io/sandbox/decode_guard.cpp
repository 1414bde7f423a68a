// SPDX-License-Identifier: Apache-2.0
#include "io/sandbox/decode_guard.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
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
#include <memory>
#include <new>
#include <optional>
#include <span>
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
    w.f64(mesh.source_error);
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
        !r.f64(q.range) || !r.u8(q.bits) || !r.u8(has_grid) || !(q.step >= 0) ||
        !r.f64(mesh.source_error) || !(mesh.source_error >= 0))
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

// A memory size as the user gave it: MiB when whole (the usual case), else bytes
// ("--max-decode-memory 1000000" is not "0 MiB").
std::string mib(std::uint64_t bytes) {
    if (bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
    return std::to_string(bytes) + " bytes";
}

// The child's result in the memfd, written in place (no serialised copy in either
// process): [u8 tag][u64 payload size][payload][error if tag 1][diagnostics].
// Tag 0: the payload is the result; 1: an Error follows; 2: over the memory budget.
constexpr off_t kHeaderBytes = 9;

// Writes n bytes at the fd's offset (retrying on EINTR and short writes).
bool put_bytes(int fd, const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    while (n > 0) {
        const ssize_t k = ::write(fd, p, n);
        if (k < 0 && errno == EINTR) continue;
        if (k <= 0) return false;
        p += k;
        n -= static_cast<std::size_t>(k);
    }
    return true;
}

// Writes the payload at the fd's current offset; false on a write error.
using Emit = std::function<bool(int fd)>;
using Produce = std::function<Result<Emit>(const ReadContext&)>;

// `done` is the write end of a pipe: one byte on it says the result is complete, so
// the parent reads it while this process is still being torn down.
[[noreturn]] void child_main(int fd, int done, const GuardBudget& budget, const Produce& produce,
                             const ReadContext& ctx) {
    const rlimit cpu{budget.cpu_seconds, budget.cpu_seconds + 1};
    setrlimit(RLIMIT_CPU, &cpu);
    limit_memory(budget.memory_bytes);
    Diagnostics diagnostics;
    ReadContext child_ctx = ctx;
    child_ctx.diagnostics = &diagnostics;
    ByteWriter tail;
    std::uint8_t tag = 0;
    std::uint64_t payload = 0;
    auto failed = [&](std::uint8_t t) {
        tag = t;
        payload = 0;
        tail = ByteWriter();
    };
    try {
        Result<Emit> r = produce(child_ctx);
        if (r) {
            if (lseek(fd, kHeaderBytes, SEEK_SET) != kHeaderBytes || !(*r)(fd)) _exit(3);
            const off_t end = lseek(fd, 0, SEEK_CUR);
            if (end < kHeaderBytes) _exit(3);
            payload = static_cast<std::uint64_t>(end - kHeaderBytes);
        } else {
            failed(1);
            write_error(tail, r.error());
        }
    } catch (const std::bad_alloc&) {
        failed(2);
    } catch (const std::exception& e) {
        failed(1);
        write_error(tail, make_error(ErrorCode::Internal, std::string("decoder threw: ") + e.what(),
                                     ctx.at()));
    }
    write_diagnostics(tail, diagnostics);
    const off_t tail_at = kHeaderBytes + static_cast<off_t>(payload);
    std::uint8_t header[kHeaderBytes];
    header[0] = tag;
    for (int i = 0; i < 8; ++i) header[1 + i] = static_cast<std::uint8_t>(payload >> (8 * i));
    const bool ok = lseek(fd, tail_at, SEEK_SET) == tail_at &&
                    put_bytes(fd, tail.bytes().data(), tail.bytes().size()) &&
                    ftruncate(fd, tail_at + static_cast<off_t>(tail.bytes().size())) == 0 &&
                    pwrite(fd, header, sizeof header, 0) == static_cast<ssize_t>(sizeof header);
    if (!ok) _exit(3);
    const char byte = 1;
    while (::write(done, &byte, 1) < 0 && errno == EINTR) {
    }
    _exit(0);
}

// The memfd mapped read-only in this process, unmapped on scope exit.
struct Mapping {
    const std::uint8_t* data = nullptr;
    std::size_t size = 0;
    Mapping() = default;
    Mapping(const Mapping&) = delete;
    Mapping& operator=(const Mapping&) = delete;
    ~Mapping() {
        if (data != nullptr) munmap(const_cast<std::uint8_t*>(data), size);
    }
    bool map(int fd) {
        struct stat st {};
        if (fstat(fd, &st) != 0 || st.st_size < 0) return false;
        size = static_cast<std::size_t>(st.st_size);
        if (size == 0) return true;
        void* p = mmap(nullptr, size, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (p == MAP_FAILED) return false;
        data = static_cast<const std::uint8_t*>(p);
        return true;
    }
};

Error over_memory_error(const std::string& what, const GuardBudget& budget,
                        const ReadContext& ctx) {
    return make_error(ErrorCode::LimitExceeded,
                      what + " decoding needs more than " + mib(budget.memory_bytes) +
                          " (corrupt counts in the file?; raise it with "
                          "--max-decode-memory)",
                      ctx.at());
}

// Reads the child's result from the memfd; `consume` takes the payload while it is
// mapped.
Status read_result(int fd, const GuardBudget& budget, const ReadContext& ctx,
                   const std::string& what,
                   const std::function<Status(std::span<const std::uint8_t>)>& consume) {
    Mapping map;
    if (!map.map(fd))
        return make_error(ErrorCode::Internal, "cannot read the decoder result", ctx.at());
    ByteReader header(std::span<const std::uint8_t>(map.data, map.size));
    std::uint8_t tag = 0;
    std::uint64_t payload = 0;
    if (!header.u8(tag) || !header.u64(payload) || payload > map.size - kHeaderBytes)
        return make_error(ErrorCode::Internal, "malformed result from the " + what + " decoder",
                          ctx.at());
    const std::span<const std::uint8_t> body(map.data + kHeaderBytes,
                                             static_cast<std::size_t>(payload));
    ByteReader r(std::span<const std::uint8_t>(map.data + kHeaderBytes + payload,
                                               map.size - kHeaderBytes - payload));
    Error error;
    bool ok = tag <= 2;
    if (ok && tag == 1) ok = read_error(r, error);
    Diagnostics diagnostics;
    ok = ok && read_diagnostics(r, diagnostics);
    if (ok && ctx.diagnostics)
        for (Diagnostic& d : diagnostics) ctx.diagnostics->push_back(std::move(d));
    if (!ok || !r.at_end())
        return make_error(ErrorCode::Internal, "malformed result from the " + what + " decoder",
                          ctx.at());
    if (tag == 2) return over_memory_error(what, budget, ctx);
    if (tag == 1) return error;
    return consume(body);
}

// Runs `produce` in the child; on success, `consume` reads the payload in this
// process (while the memfd is mapped).
Status run_child(const Produce& produce, const ReadContext& ctx, const std::string& what,
                 const std::function<Status(std::span<const std::uint8_t>)>& consume) {
    const GuardBudget budget = guard_budget(ctx);
    const int fd = memfd_create("meshpost-decode", MFD_CLOEXEC);
    if (fd < 0)
        return make_error(
            ErrorCode::Internal,
            "cannot create a memfd for the " + what + " decoder process: " + std::strerror(errno),
            ctx.at());
    int done_pipe[2];
    if (pipe2(done_pipe, O_CLOEXEC) != 0) {
        const int err = errno;
        ::close(fd);
        return make_error(
            ErrorCode::Internal,
            "cannot create a pipe for the " + what + " decoder process: " + std::strerror(err),
            ctx.at());
    }
    std::fflush(nullptr);  // nothing buffered is written twice
    const pid_t pid = fork();
    if (pid < 0) {
        const int err = errno;
        ::close(fd);
        ::close(done_pipe[0]);
        ::close(done_pipe[1]);
        return make_error(ErrorCode::Internal,
                          "cannot fork the " + what + " decoder process: " + std::strerror(err),
                          ctx.at());
    }
    if (pid == 0) {
        ::close(done_pipe[0]);
        child_main(fd, done_pipe[1], budget, produce, ctx);
    }
    ::close(done_pipe[1]);
    const struct Closer {
        int fd, pipe;
        ~Closer() {
            ::close(fd);
            ::close(pipe);
        }
    } closer{fd, done_pipe[0]};
    // Wait for the child's "result complete" byte, or its end, with a wall-clock
    // bound as well: a child forked from a threaded process can block on a lock
    // another thread held at fork time, which no CPU limit sees. (The pipe can stay
    // open in a sibling forked by another thread meanwhile, hence the waitpid too.)
    int status = 0;
    bool timed_out = false, reaped = false, result_ready = false;
    {
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::seconds(2 * std::uint64_t{budget.cpu_seconds} + 10);
        for (;;) {
            pollfd pfd{done_pipe[0], POLLIN, 0};
            const int ready = poll(&pfd, 1, 20);
            if (ready > 0) {
                char byte = 0;
                const ssize_t n = ::read(done_pipe[0], &byte, 1);
                if (n == 1) {
                    result_ready = true;
                    break;
                }
                if (n == 0) break;  // the child ended without a result
            } else if (ready < 0 && errno != EINTR) {
                break;
            }
            const pid_t done = waitpid(pid, &status, WNOHANG);
            if (done == pid || (done < 0 && errno != EINTR)) {
                reaped = true;
                break;
            }
            if (std::chrono::steady_clock::now() > deadline) {
                kill(pid, SIGKILL);
                while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
                }
                timed_out = reaped = true;
                break;
            }
        }
    }
    // A complete result is read while the child exits (on another core); it counts
    // only if the child then exits normally, as before.
    std::optional<Status> consumed;
    if (result_ready && !reaped) consumed = read_result(fd, budget, ctx, what, consume);
    if (!reaped)
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
    auto over_memory = [&] { return over_memory_error(what, budget, ctx); };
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
    if (consumed) return std::move(*consumed);
    return read_result(fd, budget, ctx, what, consume);
}

// The wire format of write_mesh, written to fd piece by piece from the mesh's own
// arrays.
bool emit_mesh(int fd, const Mesh& mesh) {
    auto u8 = [&](std::uint8_t v) { return put_bytes(fd, &v, 1); };
    auto u64 = [&](std::uint64_t v) {
        std::uint8_t b[8];
        for (int i = 0; i < 8; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
        return put_bytes(fd, b, 8);
    };
    auto f64 = [&](double v) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &v, sizeof bits);
        return u64(bits);
    };
    auto vec = [&](const auto& v) {
        return u64(v.size()) && put_bytes(fd, v.data(), v.size() * sizeof(v[0]));
    };
    bool ok = vec(mesh.positions) && vec(mesh.indices) && u64(mesh.attributes.size());
    for (const AttributeChannel& ch : mesh.attributes)
        ok = ok && vec(ch.name) && u8(static_cast<std::uint8_t>(ch.kind)) &&
             u8(static_cast<std::uint8_t>(ch.binding)) && u8(ch.components) && vec(ch.values) &&
             vec(ch.indices);
    const Quantization& q = mesh.quantization;
    ok = ok && f64(q.step);
    for (const double o : q.origin) ok = ok && f64(o);
    return ok && f64(q.range) && u8(q.bits) && u8(q.has_grid ? 1 : 0) && f64(mesh.source_error);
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
    auto produce = [&](const ReadContext& c) -> Result<Emit> {
        auto bytes = std::make_shared<std::vector<std::uint8_t>>();
        MESHPOST_ASSIGN_OR_RETURN(*bytes, work(c));
        return Emit([bytes](int fd) { return put_bytes(fd, bytes->data(), bytes->size()); });
    };
    std::vector<std::uint8_t> out;
    MESHPOST_TRY(run_child(produce, ctx, what, [&](std::span<const std::uint8_t> body) -> Status {
        out.assign(body.begin(), body.end());
        return Ok{};
    }));
    return out;
}

Result<Mesh> run_guarded_mesh(const std::function<Result<Mesh>(const ReadContext&)>& decode,
                              const ReadContext& ctx, const std::string& what) {
    if (ctx.options != nullptr && !ctx.options->limits.isolate_decoders) return decode(ctx);
    // The child writes the decoded arrays straight into the memfd; this process
    // copies them once out of the mapping.
    auto produce = [&](const ReadContext& c) -> Result<Emit> {
        auto mesh = std::make_shared<Mesh>();
        MESHPOST_ASSIGN_OR_RETURN(*mesh, decode(c));
        return Emit([mesh](int fd) { return emit_mesh(fd, *mesh); });
    };
    Mesh mesh;
    MESHPOST_TRY(run_child(produce, ctx, what, [&](std::span<const std::uint8_t> body) -> Status {
        ByteReader r(body);
        if (!read_mesh(r, mesh) || !r.at_end())
            return make_error(ErrorCode::Internal, "malformed mesh from the " + what + " decoder",
                              ctx.at());
        return Ok{};
    }));
    return mesh;
}

}  // namespace meshpost::detail
