// SPDX-License-Identifier: Apache-2.0
// Internal: the refiner's threads inside one level (edge points, faces). Contiguous
// slices of [0, n) whose bounds depend on the chunk count only, each writing its own
// results, so that the output is the same for any thread count.
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace meshpost::detail {

/// Threads inside a level: each takes at least this many faces (fewer faces, fewer
/// threads; a level under twice this runs on the calling thread alone, no thread
/// started). Chosen by measurement (docs/benchmarks.md, 2026-12-21).
inline constexpr std::size_t kFacesPerThread = 1 << 15;

/// How many contiguous chunks [0, n) is cut into for `threads` threads.
inline unsigned chunk_count(std::size_t n, unsigned threads, std::size_t min_per_chunk) {
    const std::size_t most = std::max<std::size_t>(1, n / min_per_chunk);
    return static_cast<unsigned>(std::clamp<std::size_t>(threads, 1, most));
}

/// Runs body(chunk, begin, end) on `chunks` contiguous slices of [0, n), slice k
/// being [n k / chunks, n (k + 1) / chunks); the calling thread takes slice 0.
template <class Body>
void run_chunks(unsigned chunks, std::size_t n, const Body& body) {
    auto bound = [&](unsigned k) { return n * k / chunks; };
    if (chunks <= 1) {
        body(0u, std::size_t(0), n);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(chunks - 1);
    for (unsigned k = 1; k < chunks; ++k)
        pool.emplace_back([&body, &bound, k] { body(k, bound(k), bound(k + 1)); });
    body(0u, std::size_t(0), bound(1));
    for (std::thread& t : pool) t.join();
}

}  // namespace meshpost::detail
