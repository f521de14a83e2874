#pragma once
/// @file huge_pages.h
/// @brief Internal: large buffers backed by transparent huge pages.
///
/// Page faults are expensive on virtual machines (a third of a topology build's time with
/// 4 KiB pages), so large buffers ask for huge pages before their first touch.
#include <cstddef>
#include <cstdint>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace tetcast::detail {

inline void adviseHugePages(const void* p, std::size_t bytes) {
#ifdef __linux__
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    if (bytes < 4 * kHuge) return;
    const std::uintptr_t b = (std::uintptr_t(p) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t e = (std::uintptr_t(p) + bytes) & ~(kHuge - 1);
    if (e > b) madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

/// v.resize(n), with huge pages advised before the fill touches the memory.
template <typename T>
void allocateHuge(std::vector<T>& v, std::size_t n) {
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
    v.resize(n);
}

}  // namespace tetcast::detail
