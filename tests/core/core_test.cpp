// The foundation layer (lib/tetcast/core): the parallel-for and its serial path, atomic files,
// exact dyadic arithmetic, bounds, errors and the memory probes.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/bounds3.h>
#include <tetcast/core/detail/exact_dyadic.h>
#include <tetcast/core/error.h>
#include <tetcast/core/memory.h>
#include <tetcast/core/parallel.h>

#include <support/test_dirs.h>

using namespace tetcast;

namespace {

using test::listDir;

std::string freshDir() {
    return test::freshTestDir(TETCAST_TEST_TMP, "core");
}

}  // namespace

TEST(ParallelFor, CoversTheRangeOnceForAnyThreadCountAndGrain) {
    for (int threads : {0, 1, 2, 3, 8})
        for (std::int64_t grain : {1, 7, 64, 100000}) {
            const std::int64_t begin = -37, end = 5000;
            std::vector<std::atomic<int>> hits(std::size_t(end - begin));
            std::atomic<std::int64_t> maxChunk{0};
            parallelFor(
                begin, end, grain,
                [&](std::int64_t b, std::int64_t e) {
                    ASSERT_LT(b, e);
                    std::int64_t seen = maxChunk.load();
                    while (e - b > seen && !maxChunk.compare_exchange_weak(seen, e - b)) {
                    }
                    for (std::int64_t i = b; i < e; ++i) hits[std::size_t(i - begin)]++;
                },
                threads);
            for (std::size_t i = 0; i < hits.size(); ++i)
                ASSERT_EQ(hits[i].load(), 1) << "threads " << threads << " grain " << grain;
            EXPECT_LE(maxChunk.load(), grain) << "threads " << threads;
        }
}

TEST(BlockOffsets, CountsEachBlockAndSumsForAnyThreadCount) {
    for (const std::int64_t n :
         {std::int64_t(0), std::int64_t(1), std::int64_t(64), std::int64_t(10007)})
        for (const int threads : {1, 2}) {
            auto keep = [](std::int64_t i) { return (i * 7919) % 3 == 0; };
            const std::vector<std::int64_t> off = tetcast::blockOffsets(n, 64, keep, threads);
            ASSERT_EQ(off.size(), std::size_t((n + 63) / 64) + 1) << n;
            std::int64_t before = 0;
            for (std::int64_t i = 0; i < n; ++i) {
                if (i % 64 == 0) {
                    EXPECT_EQ(off[std::size_t(i / 64)], before) << n << " at " << i;
                }
                before += keep(i) ? 1 : 0;
            }
            EXPECT_EQ(off.back(), before) << n;
        }
}

TEST(ParallelFor, BlocksCoverTheRangeOnceWithTheirOwnBounds) {
    for (const std::int64_t n : {std::int64_t(0), std::int64_t(1), std::int64_t(100),
                                 std::int64_t(128), std::int64_t(10007)})
        for (const int threads : {1, 2}) {
            const std::int64_t nb = tetcast::blockCount(n, 64);
            EXPECT_EQ(nb, (n + 63) / 64) << n;
            std::vector<int> seen(std::size_t(n), 0);
            std::vector<std::int64_t> ends(std::size_t(nb), -1);
            tetcast::parallelForBlocks(
                n, 64,
                [&](std::int64_t blk, std::int64_t b, std::int64_t e) {
                    EXPECT_EQ(b, blk * 64);
                    EXPECT_EQ(e, std::min(n, b + 64));
                    ends[std::size_t(blk)] = e;
                    for (std::int64_t i = b; i < e; ++i) ++seen[std::size_t(i)];
                },
                threads);
            for (std::int64_t i = 0; i < n; ++i) EXPECT_EQ(seen[std::size_t(i)], 1) << n;
            for (std::int64_t blk = 0; blk < nb; ++blk)
                EXPECT_EQ(ends[std::size_t(blk)], std::min(n, (blk + 1) * 64)) << n;
        }
}

TEST(ParallelFor, EmptyAndReversedRangesCallNothing) {
    int calls = 0;
    parallelFor(5, 5, 1, [&](std::int64_t, std::int64_t) { ++calls; });
    parallelFor(9, 3, 1, [&](std::int64_t, std::int64_t) { ++calls; });
    EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, OneThreadRunsInOrderOnTheCallingThread) {
    const auto caller = std::this_thread::get_id();
    std::vector<std::int64_t> starts;
    parallelFor(
        0, 100, 10,
        [&](std::int64_t b, std::int64_t) {
            EXPECT_EQ(std::this_thread::get_id(), caller);
            starts.push_back(b);
        },
        1);
    const std::vector<std::int64_t> expected{0, 10, 20, 30, 40, 50, 60, 70, 80, 90};
    EXPECT_EQ(starts, expected);
}

TEST(ParallelFor, ThreadIndexStaysBelowTheThreadCount) {
    for (int threads : {1, 2, 3}) {
        std::mutex m;
        int worst = -1;
        parallelFor(
            0, 2000, 1,
            [&](std::int64_t, std::int64_t) {
                const int i = currentThreadIndex();
                std::lock_guard<std::mutex> lock(m);
                worst = std::max(worst, i);
            },
            threads);
        EXPECT_GE(worst, 0);
        EXPECT_LT(worst, resolveThreadCount(threads));
    }
    EXPECT_GE(resolveThreadCount(0), 1);
    EXPECT_EQ(resolveThreadCount(3), 3);
}

TEST(ParallelFor, AnExceptionInTheBodyReachesTheCaller) {
    for (int threads : {1, 2}) {
        EXPECT_THROW(parallelFor(
                         0, 1000, 10,
                         [](std::int64_t b, std::int64_t) {
                             if (b == 500) throw ValueError("element 500: bad");
                         },
                         threads),
                     ValueError);
    }
}

TEST(AtomicFile, WritesTheWholeFileAndLeavesNoTemporary) {
    const std::string dir = freshDir();
    const std::string path = dir + "/out.bin";
    writeBytesAtomically(path, std::string("abc\0def", 7));
    EXPECT_EQ(readFileBytes(path), std::string("abc\0def", 7));
    EXPECT_EQ(listDir(dir), std::set<std::string>{"out.bin"});
}

TEST(AtomicFile, AFailingWriterLeavesTheOldFileAndNoTemporary) {
    const std::string dir = freshDir();
    const std::string path = dir + "/out.txt";
    writeBytesAtomically(path, "old");
    EXPECT_THROW(writeFileAtomically(path,
                                     [](const std::string& tmp) {
                                         std::ofstream(tmp) << "half a fi";
                                         throw IoError(tmp + ": disk full");
                                     }),
                 IoError);
    EXPECT_EQ(readFileBytes(path), "old");
    EXPECT_EQ(listDir(dir), std::set<std::string>{"out.txt"});
}

TEST(AtomicFile, ErrorsNameTheFile) {
    const std::string dir = freshDir();
    const std::string missing = dir + "/no/such/dir/out.txt";
    try {
        writeBytesAtomically(missing, "x");
        FAIL() << "no error";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("out.txt"), std::string::npos) << e.what();
    }
    try {
        readFileBytes(dir + "/absent.vtu");
        FAIL() << "no error";
    } catch (const IoError& e) {
        EXPECT_NE(std::string(e.what()).find("absent.vtu"), std::string::npos) << e.what();
    }
}

TEST(ExactDyadic, SignsThatDoubleArithmeticLoses) {
    using namespace tetcast::exact;
    // (1e16 + 1) - 1e16 is 0 in double, 1 exactly.
    EXPECT_EQ((1e16 + 1.0) - 1e16, 0.0);
    EXPECT_EQ(sign(dyadic(1e16) + dyadic(1.0) - dyadic(1e16)), 1);
    // a*b - c*d with a*b == c*d after rounding but not exactly.
    const double a = 1.0 + 0x1p-30, b = 1.0 - 0x1p-30, c = 1.0, d = 1.0;
    volatile double ab = a * b;  // rounded to 1 (no fused multiply-add)
    EXPECT_EQ(ab - c * d, 0.0);
    EXPECT_EQ(sign(dyadic(a) * dyadic(b) - dyadic(c) * dyadic(d)), -1);
    EXPECT_EQ(sign(dyadic(0.0)), 0);
    EXPECT_EQ(sign(-dyadic(3.5)), -1);
    EXPECT_EQ(sign(dyadic(0x1p-1000) * dyadic(0x1p-60)), 1);  // below double's range: exact
}

TEST(Bounds3, DefaultIsEmptyAndExtendNeedsNoCase) {
    Bounds3d b;
    EXPECT_TRUE(b.empty());
    b.extend(Vec3d{1, -2, 3});
    EXPECT_FALSE(b.empty());
    EXPECT_EQ(b.diagonal().x, 0.0);
    b.extend(Vec3d{-1, 2, 5});
    EXPECT_EQ(b.center().x, 0.0);
    EXPECT_EQ(b.center().z, 4.0);
    Bounds3d other;
    other.extend(b);
    EXPECT_EQ(other.lo.y, -2.0);
    EXPECT_EQ(other.hi.y, 2.0);
}

TEST(Errors, FailConcatenatesAndKeepsTheType) {
    try {
        fail<IoError>("mesh.vtu", ": tet ", 12, ": vertex id ", -3, " out of range");
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "mesh.vtu: tet 12: vertex id -3 out of range");
        EXPECT_NE(dynamic_cast<const IoError*>(&e), nullptr);
        return;
    }
    FAIL() << "no error";
}

TEST(Memory, PeakCoversCurrentAndGrowsWithTouchedMemory) {
    const std::uint64_t before = peakRssBytes();
    EXPECT_GT(currentRssBytes(), 0u);
    std::vector<char> block(std::size_t(64) << 20);
    for (std::size_t i = 0; i < block.size(); i += 4096) block[i] = char(i);
    EXPECT_GE(peakRssBytes(), currentRssBytes());
    EXPECT_GE(peakRssBytes(), before);
    EXPECT_GE(currentRssBytes(), std::uint64_t(60) << 20);
    volatile char sink = block[4096];
    (void)sink;
}
