#include <tetcast/core/parallel.h>

#include <algorithm>
#include <cstdio>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace tetcast {

namespace {
constexpr int kMaxOversubscribedThreads = 256;
}  // namespace

int hardwareThreadCount() {
    // TBB's count honours the process's CPU affinity mask, which hardware_concurrency does not.
    return std::max(1, tbb::this_task_arena::max_concurrency());
}

int resolveThreadCount(int threads) {
    const int hw = hardwareThreadCount();
    // TBB crashes on arenas of 10^5 threads. Modest oversubscription stays allowed (tests
    // check that any thread count gives the same bits); the tools cap to the hardware.
    if (threads > 0) return std::min(threads, std::max(hw, kMaxOversubscribedThreads));
    return hw;
}

int capThreadCount(int threads, const char* who) {
    const int hw = hardwareThreadCount();
    if (threads <= hw) return threads;
    std::fprintf(stderr, "%s: note: --threads %d capped to the %d hardware threads\n", who, threads,
                 hw);
    return hw;
}

int currentThreadIndex() {
    int i = tbb::this_task_arena::current_thread_index();
    return i < 0 ? 0 : i;
}

void parallelFor(std::int64_t begin, std::int64_t end, std::int64_t grain,
                 const std::function<void(std::int64_t, std::int64_t)>& body, int threads) {
    if (end <= begin) return;
    grain = std::max<std::int64_t>(1, grain);
    const int n = resolveThreadCount(threads);
    if (n == 1) {
        for (std::int64_t b = begin; b < end; b += grain) body(b, std::min(end, b + grain));
        return;
    }
    auto run = [&] {
        tbb::parallel_for(tbb::blocked_range<std::int64_t>(begin, end, grain),
                          [&](const tbb::blocked_range<std::int64_t>& r) {
                              // blocked_range may hand out up to 2*grain-1; keep chunks <= grain.
                              for (std::int64_t b = r.begin(); b < r.end(); b += grain)
                                  body(b, std::min(r.end(), b + grain));
                          });
    };
    tbb::task_arena arena(n);
    arena.execute(run);
}

}  // namespace tetcast
