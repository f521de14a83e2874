#pragma once
/// @file parallel.h
/// @brief The one parallel-for of tetcast: TBB underneath, with a serial path.
///
/// @code
///   tetcast::parallelFor(0, n, 1024, [&](std::int64_t b, std::int64_t e) { ... }, threads);
/// @endcode
/// `threads` = 0 uses every core, 1 runs the body on the calling thread in order (handy in a
/// debugger), N > 1 runs in an arena of N threads. Results must never depend on which thread
/// ran which range: seed by element, never by thread.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <numeric>
#include <vector>

namespace tetcast {

/// Number of hardware threads this process may use (at least 1).
int hardwareThreadCount();

/// Number of threads `threads` resolves to: 0 = every hardware thread; counts beyond
/// max(hardware, 256) are capped to it (never handed to TBB as they are).
int resolveThreadCount(int threads);

/// For tools: `threads` capped to the hardware, with a one-line note on stderr (prefixed by
/// `who`) when it was larger. 0 and negative values are returned as they are.
int capThreadCount(int threads, const char* who);

/// Index of the calling worker within the current parallelFor, in [0, resolveThreadCount(threads)).
int currentThreadIndex();

/// Calls body(b, e) on disjoint sub-ranges covering [begin, end), each of at most `grain`
/// elements (and at least one), possibly concurrently.
void parallelFor(std::int64_t begin, std::int64_t end, std::int64_t grain,
                 const std::function<void(std::int64_t, std::int64_t)>& body, int threads = 0);

/// Number of blocks of `block` elements that cover [0, n).
inline std::int64_t blockCount(std::int64_t n, std::int64_t block) {
    return (n + block - 1) / block;
}

/// Calls body(blk, b, e) for each fixed block blk of [0, n), [b, e) = [blk * block,
/// min(n, (blk + 1) * block)), blocks possibly concurrently. Partial results kept per block
/// (not per thread) and combined in block order are the same for any thread count.
template <class Body>
void parallelForBlocks(std::int64_t n, std::int64_t block, const Body& body, int threads = 0) {
    parallelFor(
        0, blockCount(n, block), 1,
        [&](std::int64_t bb, std::int64_t be) {
            for (std::int64_t blk = bb; blk < be; ++blk)
                body(blk, blk * block, std::min(n, blk * block + block));
        },
        threads);
}

/// The offsets of a parallel compaction of [0, n) in blocks of `block` elements: element k of
/// the result is how many i in the blocks before block k have keep(i) true, and the last
/// element is the total, so a second pass over block k writes from there. The same for any
/// thread count.
template <class Keep>
std::vector<std::int64_t> blockOffsets(std::int64_t n, std::int64_t block, const Keep& keep,
                                       int threads = 0) {
    std::vector<std::int64_t> offsets(std::size_t(blockCount(n, block)) + 1, 0);
    parallelForBlocks(
        n, block,
        [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
            std::int64_t count = 0;
            for (std::int64_t i = b; i < e; ++i) count += keep(i) ? 1 : 0;
            offsets[std::size_t(blk) + 1] = count;
        },
        threads);
    std::partial_sum(offsets.begin(), offsets.end(), offsets.begin());
    return offsets;
}

}  // namespace tetcast
