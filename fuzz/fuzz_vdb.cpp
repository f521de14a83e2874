/// @file fuzz_vdb.cpp
/// @brief .vdb volumes: our layout pre-check, then OpenVDB's reader through the adapter
/// (VdbFile, readScalarGrid: what vdb2tet and mesh2tet --sample do first), then the cheap
/// queries the importer makes of a grid. OpenVDB trusts length fields inside a grid's tree
/// that the pre-check does not walk (a known, reported limit: docs/fuzzing.md): allocations
/// over 256 MiB, which no 64 KiB input needs, are refused with std::bad_alloc
/// (containLargeAllocations), as a memory limit would, and the adapter reports them as an
/// IoError; the count is printed at exit. Without the cap such inputs take OpenVDB up to just
/// under the 2 GiB finding limit, tens of seconds each on a loaded machine.
#include <tetcast/import/vdb_volume.h>

#include "fuzz_target.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    tetcast::fuzz::containLargeAllocations(256);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace tetcast;
    const std::string& path = fuzz::inputFile(data, size, ".vdb");
    fuzz::expectTypedErrors([&] {
        const VdbFile file(path);
        (void)file.describeGrids();
        int read = 0;
        for (const VdbGridInfo& g : file.grids()) {
            if (!g.isScalar() || read++ == 2) continue;
            fuzz::expectTypedErrors([&] {
                const VdbScalarGrid grid = file.readScalarGrid(g.name);
                const auto range = grid.activeRange();
                (void)grid.worldBounds();
                (void)grid.activeIndexBounds();
                (void)grid.voxelSize();
                (void)grid.countInsideVoxels(0.5 * (range[0] + range[1]), !grid.isLevelSet());
            });
        }
    });
    return 0;
}
