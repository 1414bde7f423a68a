// SPDX-License-Identifier: Apache-2.0
// Internal: runs a decoder we cannot trust with our limits (Debian's Draco 1.5.5,
// draco #1169: a 62-byte .drc makes its sequential decoder allocate 4.5 GB) in a
// forked child process with a memory and CPU budget (ROBUSTNESS.md D3). The child
// writes its result straight from its arrays into a memfd (shared memory) and says
// on a pipe when it is complete; the parent maps the memfd and copies the arrays
// out once, while the child exits. A child that runs out of budget or crashes
// becomes a clean error in the parent; a result counts only if the child then
// exits normally.
//
// fork() is safe here in a single-threaded process and, with glibc's malloc (which
// takes its locks around fork), in a threaded one. gcc 12's libasan does not: a
// child forked while another thread holds an allocator lock blocks for good. The
// CLI therefore runs batch jobs in single-threaded worker processes
// (core/worker_processes.h), not threads.
//
// Memory is capped with RLIMIT_AS (current address space + budget); in sanitizer
// builds, which reserve terabytes of shadow memory, with an allocator hook instead.
// CPU time is capped with RLIMIT_CPU.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/wire.h"
#include "io/formats.h"

namespace meshpost::detail {

void write_mesh(ByteWriter& w, const Mesh& mesh);
bool read_mesh(ByteReader& r, Mesh& mesh);

struct GuardBudget {
    std::uint64_t memory_bytes = 2ull << 30;
    std::uint32_t cpu_seconds = 60;
};

/// The budget for ctx's limits (Limits::max_decode_memory, max_decode_seconds).
GuardBudget guard_budget(const ReadContext& ctx);

/// Runs `work` in a forked child under `budget` and returns the bytes it produced.
/// Diagnostics the child reports through its ReadContext are passed back into
/// ctx's. `what` names the decoder in messages ("Draco"). When isolation is off
/// (Limits::isolate_decoders false) `work` runs in this process.
Result<std::vector<std::uint8_t>> run_guarded(
    const std::function<Result<std::vector<std::uint8_t>>(const ReadContext&)>& work,
    const ReadContext& ctx, const std::string& what);

/// run_guarded for a decoder that produces one Mesh: the child encodes it with
/// write_mesh, this process reads it back.
Result<Mesh> run_guarded_mesh(const std::function<Result<Mesh>(const ReadContext&)>& decode,
                              const ReadContext& ctx, const std::string& what);

}  // namespace meshpost::detail
