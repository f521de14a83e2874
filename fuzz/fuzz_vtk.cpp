/// @file fuzz_vtk.cpp
/// @brief Legacy VTK (.vtk) UNSTRUCTURED_GRID files, ASCII and BINARY, from memory.
#include <tetcast/io/vtk_legacy_io.h>

#include "mesh_invariants.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    fuzz::expectTypedErrors([&] {
        MeshReadReport report;
        TetMesh mesh = readVtkLegacyBytes(fuzz::bytes(data, size), "fuzz.vtk", &report);
        fuzz::checkMesh(mesh, "fuzz.vtk");
    });
    return 0;
}
