/// @file fuzz_vtu.cpp
/// @brief VTK XML grids (.vtu; the same parser reads .vts, .vtr, .vti) from memory.
#include <tetcast/io/vtu_io.h>

#include "mesh_invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    fuzz::expectTypedErrors([&] {
        MeshReadReport report;
        TetMesh mesh = readVtuBytes(fuzz::bytes(data, size), "fuzz.vtu", &report);
        fuzz::checkMesh(mesh, "fuzz.vtu");
    });
    return 0;
}
