#include <tetcast/render/isa.h>

#include <atomic>
#include <cstdlib>
#include <mutex>

#include <tetcast/core/error.h>

namespace tetcast {

namespace {
// -1: not chosen yet.
std::atomic<int> gActive{-1};
std::once_flag gFromEnvironment;

#if defined(TETCAST_ISA_NATIVE)
// The one level a TETCAST_NATIVE build has: the build machine's, as its macros say.
constexpr IsaLevel kNativeLevel =
#if defined(__AVX512F__) && defined(__AVX512VL__)
    IsaLevel::Avx512;
#elif defined(__AVX2__) && defined(__FMA__)
    IsaLevel::Avx2;
#else
    IsaLevel::Sse4;
#endif
#endif

bool cpuHas(IsaLevel level) {
    __builtin_cpu_init();
    switch (level) {
        case IsaLevel::Sse4:
            return __builtin_cpu_supports("sse4.2") && __builtin_cpu_supports("popcnt");
        case IsaLevel::Avx2:
            return cpuHas(IsaLevel::Sse4) && __builtin_cpu_supports("avx2") &&
                   __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
                   __builtin_cpu_supports("bmi2");
        case IsaLevel::Avx512:
            return cpuHas(IsaLevel::Avx2) && __builtin_cpu_supports("avx512f") &&
                   __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
                   __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512cd");
    }
    return false;
}

const char* lacks(IsaLevel level) {
    switch (level) {
        case IsaLevel::Sse4:
            return "SSE4.2 and POPCNT";
        case IsaLevel::Avx2:
            return "AVX2, FMA, BMI1 and BMI2";
        case IsaLevel::Avx512:
            return "AVX-512F, CD, BW, DQ and VL";
    }
    return "?";
}

void require(IsaLevel level, const char* source) {
#if defined(TETCAST_ISA_NATIVE)
    if (level != kNativeLevel) {
        fail<ValueError>(source, isaName(level), ": this build (TETCAST_NATIVE=ON) has only the ",
                         isaName(kNativeLevel), " kernels");
    }
#endif
    if (!cpuHas(level)) {
        fail<ValueError>(source, isaName(level), ": this CPU lacks ", lacks(level));
    }
}
}  // namespace

const char* isaName(IsaLevel level) {
    switch (level) {
        case IsaLevel::Sse4:
            return "sse4";
        case IsaLevel::Avx2:
            return "avx2";
        case IsaLevel::Avx512:
            return "avx512";
    }
    return "unknown";
}

IsaLevel parseIsa(const std::string& text) {
    for (IsaLevel l : {IsaLevel::Sse4, IsaLevel::Avx2, IsaLevel::Avx512})
        if (text == isaName(l)) return l;
    fail<ValueError>("instruction-set level '", text, "': expected sse4, avx2 or avx512");
}

bool isaSupported(IsaLevel level) {
#if defined(TETCAST_ISA_NATIVE)
    if (level != kNativeLevel) return false;
#endif
    return cpuHas(level);
}

bool isaNativeBuild() {
#if defined(TETCAST_ISA_NATIVE)
    return true;
#else
    return false;
#endif
}

IsaLevel bestIsa() {
#if defined(TETCAST_ISA_NATIVE)
    return kNativeLevel;
#else
    if (cpuHas(IsaLevel::Avx512)) return IsaLevel::Avx512;
    if (cpuHas(IsaLevel::Avx2)) return IsaLevel::Avx2;
    return IsaLevel::Sse4;
#endif
}

IsaLevel activeIsa() {
    std::call_once(gFromEnvironment, [] {
        if (gActive.load() >= 0) return;  // forced before the first use
        const char* env = std::getenv("TETCAST_ISA");
        IsaLevel level = bestIsa();
        if (env && *env) {
            level = parseIsa(env);
            require(level, "TETCAST_ISA=");
        }
        gActive.store(int(level));
    });
    return IsaLevel(gActive.load());
}

void forceIsa(IsaLevel level) {
    require(level, "instruction-set level ");
    gActive.store(int(level));
}

}  // namespace tetcast
