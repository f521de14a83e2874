#pragma once
/// @file huge_pages.h
/// @brief Internal: large buffers backed by transparent huge pages.
///
/// Page faults are expensive on virtual machines (a third of a topology build's time with
/// 4 KiB pages), so large buffers ask for huge pages before their first touch, and the kernel's
/// clearing of fresh pages (2 s a GB on this VM under load) is shared by every thread.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <tetcast/core/parallel.h>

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

/// Faults in the pages of [p, p + bytes) on every thread (one write a page), so a serial fill
/// after it finds them present. The bytes' values are left unspecified: for storage about to
/// be filled.
inline void touchPagesParallel(void* p, std::size_t bytes, int threads = 0) {
    constexpr std::size_t kPage = 4096, kChunk = std::size_t(2) << 20;
    if (bytes < 2 * kChunk) return;
    char* base = static_cast<char*>(p);
    parallelFor(
        0, std::int64_t((bytes + kChunk - 1) / kChunk), 1,
        [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t c = b; c < e; ++c) {
                const std::size_t end = std::min(bytes, std::size_t(c + 1) * kChunk);
                for (std::size_t i = std::size_t(c) * kChunk; i < end; i += kPage)
                    static_cast<volatile char*>(base)[i] = 0;
            }
        },
        threads);
}

/// v.resize(n), with huge pages advised and the pages faulted in on every thread before the
/// (serial) fill.
template <typename T>
void allocateHuge(std::vector<T>& v, std::size_t n, int threads = 0) {
    static_assert(std::is_trivially_copyable<T>::value, "storage written before construction");
    v.reserve(n);
    adviseHugePages(v.data(), n * sizeof(T));
    if (v.size() < n) touchPagesParallel(v.data() + v.size(), (n - v.size()) * sizeof(T), threads);
    v.resize(n);
}

}  // namespace tetcast::detail
