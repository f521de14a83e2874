#pragma once
/// @file isa_levels.h
/// @brief The instruction-set levels this CPU runs, for tests that force each in turn.
#include <vector>

#include <tetcast/render/isa.h>

namespace tetcast::test {

/// The levels this CPU supports, lowest first.
inline std::vector<IsaLevel> supportedLevels() {
    std::vector<IsaLevel> out;
    for (IsaLevel l : {IsaLevel::Sse4, IsaLevel::Avx2, IsaLevel::Avx512})
        if (isaSupported(l)) out.push_back(l);
    return out;
}

/// Restores the best level when it goes out of scope (after a test forced others).
struct RestoreIsa {
    ~RestoreIsa() { forceIsa(bestIsa()); }
};

}  // namespace tetcast::test
