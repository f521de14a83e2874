/// @file fuzz_off.cpp
/// @brief OFF surfaces (mesh2tet's reader): our checks, then OpenMesh (surface_harness.h).
#include "surface_harness.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    return tetcast::fuzz::fuzzSurface(data, size, ".off");
}
