#pragma once
/// @file surface_harness.h
/// @brief The four surface harnesses (OFF, PLY, OBJ, STL) in one function: readSurface on the
/// input as a file of that extension (our header checks, then OpenMesh), then checkSurface,
/// as mesh2tet does before TetGen.
#include <string>

#include <tetcast/import/surface_check.h>
#include <tetcast/import/surface_reader.h>

#include "fuzz_target.h"

namespace tetcast::fuzz {

inline int fuzzSurface(const std::uint8_t* data, std::size_t size, const std::string& extension) {
    const std::string& path = inputFile(data, size, extension);
    expectTypedErrors([&] {
        const SurfaceMesh s = readSurface(path);
        for (const Triangle& t : s.triangles)
            for (Index v : t)
                if (v < 0 || std::size_t(v) >= s.points.size())
                    invariantBroken(path + ": readSurface returned a corner out of range");
        SurfaceCheckOptions opt;
        opt.threads = 1;
        checkSurface(s, opt);
    });
    return 0;
}

}  // namespace tetcast::fuzz
