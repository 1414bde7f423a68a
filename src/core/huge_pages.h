// SPDX-License-Identifier: Apache-2.0
// Transparent huge pages for the refiner's large tables (Linux).
//
// A level of a 1M-face mesh touches some 200 MB of fresh memory at scattered
// places. With 4 KiB pages that is about 50 000 page faults and a TLB miss on most
// scattered accesses; on this project's VMs the faults alone cost as much as the
// refinement. Where the kernel offers transparent huge pages on request
// (/sys/kernel/mm/transparent_hugepage/enabled = madvise, Debian's default), the
// tables ask for them before they are first written.
#pragma once

#include <cstddef>

namespace meshpost::detail {

/// Blocks at least this large are advised (smaller ones would gain little and
/// could grow the resident size by up to a huge page).
inline constexpr std::size_t kHugePageAdviceBytes = std::size_t(4) << 20;

/// Asks for huge pages on the 2 MiB-aligned part of [p, p + bytes), if the block
/// is at least kHugePageAdviceBytes. Advice only: errors are ignored, and the call
/// does nothing where madvise(MADV_HUGEPAGE) does not exist.
void advise_huge_pages(void* p, std::size_t bytes) noexcept;

/// A block of at least `bytes` (>= kHugePageAdviceBytes) that starts on a huge-page
/// boundary, advised for huge pages as a whole, so that no part of it is faulted
/// in 4 KiB pages (a malloc'd block's unaligned head and tail are, up to 2 MiB
/// each). Throws std::bad_alloc. Sanitizer builds use operator new instead, so
/// that the sanitizer still sees every access.
void* allocate_huge(std::size_t bytes);
/// Frees a block from allocate_huge(bytes) with the same bytes.
void free_huge(void* p, std::size_t bytes) noexcept;

/// A block of at least `bytes` of its own pages (allocate_huge() from
/// kHugePageAdviceBytes), whose free gives the memory back to the kernel whatever
/// the heap's state. Throws std::bad_alloc. Sanitizer builds use operator new
/// instead.
void* allocate_pages(std::size_t bytes);
/// Frees a block from allocate_pages(bytes) with the same bytes.
void free_pages(void* p, std::size_t bytes) noexcept;

/// The same for a vector's reserved storage (call before writing it).
template <class Vector>
void advise_huge_pages(Vector& v) noexcept {
    advise_huge_pages(v.data(), v.capacity() * sizeof(*v.data()));
}

}  // namespace meshpost::detail
