#pragma once
/// @file mesh_invariants.h
/// @brief What a mesh reader promises about the mesh it returns, checked by the mesh
/// harnesses; then validateMesh, which the tools run next on every mesh they read.
#include <string>

#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/validation.h>

#include "fuzz_target.h"

namespace tetcast::fuzz {

/// Every tet corner names a point, every field has a whole number of tuples, one per point
/// or tet; a break is a finding (invariantBroken). Then validates the mesh serially
/// (its ValueError is an expected outcome).
inline void checkMesh(TetMesh& mesh, const std::string& name) {
    const auto np = std::int64_t(mesh.numPoints());
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
        for (Index v : mesh.tets[t])
            if (v < 0 || v >= np)
                invariantBroken(name + ": the reader returned tet " + std::to_string(t) +
                                " with vertex " + std::to_string(v) + " of " + std::to_string(np));
    for (const ScalarField& f : mesh.fields) {
        const std::size_t want =
            f.association == FieldAssociation::Point ? mesh.numPoints() : mesh.numTets();
        if (f.components < 1 || f.components > kMaxFieldComponents ||
            f.values.size() != want * std::size_t(f.components))
            invariantBroken(name + ": the reader returned field '" + f.name + "' of " +
                            std::to_string(f.values.size()) + " values, " +
                            std::to_string(f.components) + " components, for " +
                            std::to_string(want) + " elements");
    }
    ValidationOptions opt;
    opt.name = name;
    opt.threads = 1;
    expectTypedErrors([&] { validateMesh(mesh, opt); });
}

}  // namespace tetcast::fuzz
