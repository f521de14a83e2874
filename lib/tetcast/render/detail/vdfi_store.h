#pragma once
/// @file vdfi_store.h
/// @brief Internal: where the VDFI of a face lives, the method's policy: FullStore (bunyk, one
/// record per face for the frame) and HashStore (vf, index, group: a small per-thread buffer). Both
/// give View::computeVdfi's bits.
///
/// A header of the walk kernel unit tet_walk.cpp (of no other unit): included after
/// detail/isa_begin.h, its code is in walk::TETCAST_ISA_NS and carries the unit's level; the
/// baseline headers it uses (tet_walk.h, exact_side.h, integrator.h, the standard library) the
/// unit includes before isa_begin.h. The numbered rules it cites are in tet_walk.cpp's header.
#if !defined(TETCAST_ISA_REGION)
#error "vdfi_store.h: a kernel unit's header, included after detail/isa_begin.h"
#endif
#include <tetcast/render/detail/walk_scratch.h>
#include <tetcast/render/detail/walk_vdfi.h>

namespace tetcast::walk {
namespace TETCAST_ISA_NS {
// Internal linkage, as when the walk was one file (tet_walk.cpp alone includes this): GCC
// inlines a function of internal linkage that is called once, whatever its size.
namespace {

// bunyk: one record per face for the whole frame, computed by whichever thread needs it first.
class FullStore {
  public:
    /// HashStore's signature (castTile makes either); it keeps nothing in the scratch.
    FullStore(const View& v, Scratch&, WalkCounters& c) : mView(v), mC(c) {}
    const FaceVdfi& get(const WalkTet& T, int k) {
        ++mC.lookups;
        const Index f = T.face[k], slot = mView.faceSlot[f];
        std::atomic<std::uint8_t>& st = mView.fullState[slot];
        std::uint8_t s = st.load(std::memory_order_acquire);
        if (s == 2) {
            ++mC.hits;
            return mView.fullVdfi[slot];
        }
        if (s == 0 && st.compare_exchange_strong(s, 1, std::memory_order_acq_rel)) {
            computeVdfi(mView, f, faceCorners(T, k), mView.fullVdfi[slot]);
            st.store(2, std::memory_order_release);
            return mView.fullVdfi[slot];
        }
        computeVdfi(mView, f, faceCorners(T, k), mLocal);  // another thread is writing it
        return mLocal;
    }

  private:
    const View& mView;
    WalkCounters& mC;
    FaceVdfi mLocal;
};

// vf / index / group: a small per-thread buffer; a miss computes the VDFI into the least
// recently used slot of its set (with one way per set: the paper's direct-mapped buffer).
template <bool kDepthHash>
class HashStore {
  public:
    HashStore(const View& v, Scratch& s, WalkCounters& c) : mView(v), mS(s), mC(c) {
        mZScale = double(s.sets) / std::max(1e-300, v.zMax - v.zMin);
    }
    __attribute__((always_inline)) const FaceVdfi& get(const WalkTet& T, int k) {
        ++mC.lookups;
        const Index f = T.face[k];
        const std::size_t base = std::size_t(setOf(T, k)) * std::size_t(mS.ways);
        Index* keys = mS.keys.data() + base;
        std::uint32_t* ages = mS.ages.data() + base;
        const std::uint32_t now = ++mS.clock;
        int victim = 0;
        // The common way counts unrolled: a set is scanned without branches (which way hits, and
        // how old each way is, are data the branch predictor cannot learn).
        int w;
        switch (mS.ways) {
            case 4:
                w = probe<4>(keys, ages, 4, f, victim);
                break;
            case 8:
                w = probe<8>(keys, ages, 8, f, victim);
                break;
            case 16:
                w = probe<16>(keys, ages, 16, f, victim);
                break;
            case 32:
                w = probe<32>(keys, ages, 32, f, victim);
                break;
            default:
                w = probe<0>(keys, ages, mS.ways, f, victim);
                break;
        }
        if (__builtin_expect(w >= 0, 1)) {
            ++mC.hits;
            ages[w] = now;
            return mS.slots[base + std::size_t(w)];
        }
        return miss(T, k, base + std::size_t(victim), now);
    }

  private:
    // Out of line: the hit path above is inlined into the walk, the rare miss is not.
    __attribute__((noinline)) const FaceVdfi& miss(const WalkTet& T, int k, std::size_t slot,
                                                   std::uint32_t now) {
        const Index f = T.face[k];
        mS.keys[slot] = f;
        mS.ages[slot] = now;
        FaceVdfi& out = mS.slots[slot];
        computeVdfi(mView, f, faceCorners(T, k), out);
        return out;
    }

    // The way of the set that holds f (-1: none) and the least recently used way (the first
    // of the oldest). Written without data-dependent branches: which way hits, and which is
    // oldest, are data the branch predictor cannot learn.
    template <int kWays>
    static int probe(const Index* keys, const std::uint32_t* ages, int ways, Index f, int& victim) {
#if defined(__SSE4_1__)
        if constexpr (kWays == 4) {
            const __m128i k = _mm_loadu_si128(reinterpret_cast<const __m128i*>(keys));
            const int hitMask =
                _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(k, _mm_set1_epi32(f))));
            const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ages));
            __m128i m = _mm_min_epu32(a, _mm_shuffle_epi32(a, _MM_SHUFFLE(2, 3, 0, 1)));
            m = _mm_min_epu32(m, _mm_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
            const int oldMask = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a, m)));
            victim = __builtin_ctz(unsigned(oldMask));
            return hitMask ? __builtin_ctz(unsigned(hitMask)) : -1;
        }
#endif
#if TETCAST_SIMD_AVX2
        if constexpr (kWays > 0 && kWays % 8 == 0) {
            // Chunks of 8 ways: the hit by key compares, the victim by a min over the ages.
            constexpr int kChunks = kWays / 8;
            const __m256i key = _mm256_set1_epi32(f);
            std::uint32_t hitMask = 0;
            __m256i age[kChunks];
            __m256i m = _mm256_set1_epi32(-1);
            for (int c = 0; c < kChunks; ++c) {
                const __m256i k = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(keys) + c);
                hitMask |= std::uint32_t(
                               _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(k, key))))
                           << (8 * c);
                age[c] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ages) + c);
                m = _mm256_min_epu32(m, age[c]);
            }
            m = _mm256_min_epu32(m, _mm256_shuffle_epi32(m, _MM_SHUFFLE(2, 3, 0, 1)));
            m = _mm256_min_epu32(m, _mm256_shuffle_epi32(m, _MM_SHUFFLE(1, 0, 3, 2)));
            m = _mm256_min_epu32(m, _mm256_permute2x128_si256(m, m, 1));
            std::uint32_t oldMask = 0;
            for (int c = 0; c < kChunks; ++c)
                oldMask |= std::uint32_t(_mm256_movemask_ps(
                               _mm256_castsi256_ps(_mm256_cmpeq_epi32(age[c], m))))
                           << (8 * c);
            victim = __builtin_ctz(oldMask);
            return hitMask ? __builtin_ctz(hitMask) : -1;
        }
#endif
        const int n = kWays > 0 ? kWays : ways;
        int hit = -1, v = 0;
        std::uint32_t oldest = ages[0];
        for (int w = 0; w < n; ++w) {
            hit = keys[w] == f ? w : hit;
            const bool older = ages[w] < oldest;
            v = older ? w : v;
            oldest = older ? ages[w] : oldest;
        }
        victim = v;
        return hit;
    }

    std::uint32_t setOf(const WalkTet& T, int k) const {
        if constexpr (kDepthHash) {
            // VF-Ray's Z-hash: the set from the depth of the face's centroid in the view.
            const Triangle t = faceCorners(T, k);
            const Vec3d c =
                (mView.points[t[0]] + mView.points[t[1]] + mView.points[t[2]]) * (1.0 / 3);
            const double z = dot(c - mView.O, mView.f);
            const double s = std::floor((z - mView.zMin) * mZScale);
            return std::uint32_t(std::clamp(s, 0.0, double(mS.sets - 1)));
        } else {
            return mS.setOf(std::uint32_t(T.face[k]));
        }
    }
    const View& mView;
    Scratch& mS;
    WalkCounters& mC;
    double mZScale = 1;
};

}  // namespace
}  // namespace TETCAST_ISA_NS
}  // namespace tetcast::walk
