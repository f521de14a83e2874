#include <tetcast/io/detail/array_convert.h>

#include <algorithm>
#include <atomic>
#include <cstring>

#include <tetcast/core/parallel.h>

namespace tetcast::detail {

namespace {

// Values per chunk: large enough to hide the dispatch, small enough to share out.
constexpr std::int64_t kChunk = 1 << 18;

}  // namespace

void convertToDoubleParallel(const char* src, ScalarType type, bool swap, std::size_t count,
                             double* dst) {
    const std::size_t size = scalarTypeSize(type);
    parallelFor(0, std::int64_t(count), kChunk, [&](std::int64_t b, std::int64_t e) {
        convertToDouble(src + std::size_t(b) * size, type, swap, std::size_t(e - b),
                        dst + std::size_t(b));
    });
}

void atomicMinSize(std::atomic<std::size_t>& slot, std::size_t value) {
    std::size_t cur = slot.load(std::memory_order_relaxed);
    while (value < cur && !slot.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
}

std::size_t convertIds(const char* src, ScalarType type, bool swap, std::size_t count, Index* dst,
                       std::int64_t limit) {
    bool bad = false;
    if ((type == ScalarType::Int64 || type == ScalarType::UInt64) && !swap) {
        // The common case (VTK writes Int64 ids), without the per-value dispatch.
        for (std::size_t i = 0; i < count; ++i) {
            std::int64_t x;
            std::memcpy(&x, src + i * 8, 8);
            if (type == ScalarType::UInt64) x = toInt64(std::uint64_t(x));
            dst[i] = Index(x);
            bad |= std::uint64_t(x) >= std::uint64_t(limit);
        }
    } else {
        visitScalars(src, type, swap, count, [&](std::size_t i, auto value) {
            const std::int64_t x = toInt64(value);
            dst[i] = Index(x);
            bad |= std::uint64_t(x) >= std::uint64_t(limit);
        });
    }
    if (!bad) return count;
    std::size_t first = count;
    visitScalars(src, type, swap, count, [&](std::size_t i, auto value) {
        if (first == count && std::uint64_t(toInt64(value)) >= std::uint64_t(limit)) first = i;
    });
    return first;
}

std::size_t convertIdsParallel(const char* src, ScalarType type, bool swap, std::size_t count,
                               Index* dst, std::int64_t limit) {
    const std::size_t size = scalarTypeSize(type);
    std::atomic<std::size_t> first{count};
    parallelFor(0, std::int64_t(count), kChunk, [&](std::int64_t b, std::int64_t e) {
        const std::size_t n = std::size_t(e - b);
        const std::size_t i =
            convertIds(src + std::size_t(b) * size, type, swap, n, dst + std::size_t(b), limit);
        if (i < n) atomicMinSize(first, std::size_t(b) + i);
    });
    return first.load();
}

}  // namespace tetcast::detail
