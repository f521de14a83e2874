/// @file large_allocation_guard.cpp
/// @brief Replaces the global operator new so that one allocation over the fuzzing memory
/// limit (2048 MiB, as -rss_limit_mb / -malloc_limit_mb) is caught when it is requested,
/// before the memory is touched: by default it aborts (a finding: a reader that allocates
/// more than a small input can justify); over the limit of containLargeAllocations it throws
/// std::bad_alloc instead and is counted (third-party readers, and the readers' mutation test:
/// large_allocation_guard.h).
///
/// Under AddressSanitizer the replacement is compiled only where TETCAST_FUZZ_GUARD_ALWAYS is
/// defined (the VDB harness, the readers' mutation test): ASan's own operator new catches more
/// (new/delete mismatches), and libFuzzer's -malloc_limit_mb (or ASan's max_allocation_size_mb)
/// reports the rest.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "large_allocation_guard.h"

#if defined(__SANITIZE_ADDRESS__)
#define TETCAST_FUZZ_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TETCAST_FUZZ_ASAN 1
#endif
#endif

#if !defined(TETCAST_FUZZ_ASAN) || defined(TETCAST_FUZZ_GUARD_ALWAYS)
#define TETCAST_FUZZ_GUARD 1
#endif

namespace tetcast::fuzz {
namespace {

std::atomic<std::size_t> gContainBytes{0};
std::atomic<unsigned long> gContained{0};

void reportContained() {
    const unsigned long n = gContained.load();
    if (n)
        std::fprintf(stderr,
                     "fuzz: %lu allocation(s) over %zu MiB were refused with std::bad_alloc "
                     "(contained)\n",
                     n, gContainBytes.load() >> 20);
}

}  // namespace

void containLargeAllocations(std::size_t limitMiB) {
    static const bool registered = (std::atexit(reportContained), true);
    (void)registered;
    gContainBytes = limitMiB << 20;
}

}  // namespace tetcast::fuzz

#ifdef TETCAST_FUZZ_GUARD
namespace {

std::size_t limitBytes() {
    static const std::size_t limit = [] {
        const char* e = std::getenv("TETCAST_FUZZ_MALLOC_LIMIT_MB");
        const unsigned long mb = e && *e ? std::strtoul(e, nullptr, 10) : 2048ul;
        return std::size_t(mb) << 20;
    }();
    return limit;
}

void* guardedAlloc(std::size_t size, bool nothrow) {
    using namespace tetcast::fuzz;
    const std::size_t contain = gContainBytes.load();
    if (contain && size > contain) {
        ++gContained;
        if (nothrow) return nullptr;
        throw std::bad_alloc();
    }
    if (size > limitBytes()) {
        std::fprintf(stderr,
                     "==fuzz== ERROR: allocation of %zu MiB, over the limit of %zu MiB "
                     "(out-of-memory finding)\n",
                     size >> 20, limitBytes() >> 20);
        std::abort();
    }
    void* p = std::malloc(size ? size : 1);
    if (!p && !nothrow) throw std::bad_alloc();
    return p;
}

}  // namespace

void* operator new(std::size_t size) {
    return guardedAlloc(size, false);
}
void* operator new[](std::size_t size) {
    return guardedAlloc(size, false);
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return guardedAlloc(size, true);
    } catch (...) {
        return nullptr;
    }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
    try {
        return guardedAlloc(size, true);
    } catch (...) {
        return nullptr;
    }
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
    std::free(p);
}
#endif
