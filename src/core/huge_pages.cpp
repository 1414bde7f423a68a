// SPDX-License-Identifier: Apache-2.0
#include "core/huge_pages.h"

#include <cstdint>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace meshpost::detail {

void advise_huge_pages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (p == nullptr || bytes < kHugePageAdviceBytes) return;
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
    if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

#if defined(__SANITIZE_ADDRESS__)
#define MESHPOST_HUGE_VIA_NEW 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MESHPOST_HUGE_VIA_NEW 1
#endif
#endif

#if defined(__linux__) && defined(MADV_HUGEPAGE) && !defined(MESHPOST_HUGE_VIA_NEW)
namespace {
constexpr std::size_t kHuge = std::size_t(2) << 20;
std::size_t round_up(std::size_t bytes) { return (bytes + kHuge - 1) & ~(kHuge - 1); }
}  // namespace

void* allocate_huge(std::size_t bytes) {
    if (bytes > (std::size_t(1) << 46)) throw std::bad_alloc();
    const std::size_t size = round_up(bytes);
    // Map a huge page more than needed and give back the unaligned ends.
    void* m =
        mmap(nullptr, size + kHuge, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::bad_alloc();
    const auto raw = reinterpret_cast<std::uintptr_t>(m);
    const std::uintptr_t begin = (raw + kHuge - 1) & ~std::uintptr_t(kHuge - 1);
    if (begin > raw) munmap(m, begin - raw);
    if (const std::uintptr_t tail = raw + size + kHuge - (begin + size); tail > 0)
        munmap(reinterpret_cast<void*>(begin + size), tail);
    (void)madvise(reinterpret_cast<void*>(begin), size, MADV_HUGEPAGE);
    return reinterpret_cast<void*>(begin);
}

void free_huge(void* p, std::size_t bytes) noexcept {
    if (p != nullptr) munmap(p, round_up(bytes));
}

void* allocate_pages(std::size_t bytes) {
    if (bytes >= kHugePageAdviceBytes) return allocate_huge(bytes);
    void* m = mmap(nullptr, bytes == 0 ? 1 : bytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::bad_alloc();
    return m;
}

void free_pages(void* p, std::size_t bytes) noexcept {
    if (bytes >= kHugePageAdviceBytes)
        free_huge(p, bytes);
    else if (p != nullptr)
        munmap(p, bytes == 0 ? 1 : bytes);
}
#else
void* allocate_huge(std::size_t bytes) { return ::operator new(bytes); }
void free_huge(void* p, std::size_t /*bytes*/) noexcept { ::operator delete(p); }
void* allocate_pages(std::size_t bytes) { return ::operator new(bytes); }
void free_pages(void* p, std::size_t /*bytes*/) noexcept { ::operator delete(p); }
#endif

}  // namespace meshpost::detail
