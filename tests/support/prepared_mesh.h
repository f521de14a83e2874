#pragma once
/// @file prepared_mesh.h
/// @brief A validated mesh with its topology and validation report, as the renderer tests
/// and the degenerate-case generator hold them.
#include <utility>

#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

namespace tetcast::test {

struct PreparedMesh {
    TetMesh mesh;
    Topology topo;
    ValidationReport report;
    explicit PreparedMesh(TetMesh m, const ValidationOptions& options = {}) : mesh(std::move(m)) {
        report = validateMesh(mesh, options, &topo);
    }
};

}  // namespace tetcast::test
