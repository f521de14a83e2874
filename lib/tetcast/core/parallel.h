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
#include <cstdint>
#include <functional>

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

}  // namespace tetcast
