#include <tetcast/core/parallel.h>

#include <algorithm>
#include <thread>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace tetcast {

int resolveThreadCount(int threads) {
    if (threads > 0) return threads;
    return std::max(1, tbb::this_task_arena::max_concurrency());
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
