#pragma once
/// @file prepare_mesh.h
/// @brief A mesh made ready to render, the one way the tool, the benchmarks and the Python
/// module do it: validated (errors name the mesh's elements, the first fixes applied), put in
/// Morton order (the walk's locality), and its renderer built from the adjacency validation
/// found, so the faces are matched once.
///
/// @code
///   tetcast::TetMesh mesh = tetcast::readMesh("grid.vtu");
///   tetcast::PrepareOptions po;
///   po.name = "grid.vtu";
///   tetcast::PreparedMesh p = tetcast::prepareMesh(mesh, po);  // mesh changes: keep it alive
///   tetcast::Image img = p.renderer->render(settings, &stats);
/// @endcode
#include <memory>
#include <string>

#include <tetcast/render/renderer.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/validation.h>

namespace tetcast {

/// What prepareMesh does besides validating.
struct PrepareOptions {
    /// Names the mesh in messages (typically its file); "mesh" in validation's when empty.
    std::string name;
    int threads = 0;  ///< as in parallelFor
    /// Morton order after validation (mortonOrder, which renumbers the adjacency along). Off
    /// for a mesh already in the order wanted (a cached reordered mesh, or a study of orders).
    bool reorder = true;
    /// Build the renderer (which takes the adjacency). Off: the adjacency is returned instead,
    /// for a caller that builds its renderers itself.
    bool buildRenderer = true;
};

/// The prepared mesh's renderer (or adjacency), what validation found, and where the time went
/// (for the stats' time_split).
struct PreparedMesh {
    std::unique_ptr<Renderer> renderer;  ///< null without PrepareOptions::buildRenderer
    TetAdjacency adjacency;              ///< empty when the renderer took it
    ValidationReport validation;
    double validateSeconds = 0;  ///< the checks of the tets, the face matching not included
    double topologySeconds = 0;  ///< matching the faces (duplicates, over-shared, adjacency)
    double reorderSeconds = 0;
    double buildSeconds = 0;  ///< the renderer's view-independent data
};

/// Validates `mesh` in place (validation.h, with the options' name and threads; orientation
/// fixed, faces checked), reorders it unless told not to, and builds its renderer, which keeps
/// a reference to `mesh`: the mesh must outlive it and not change.
/// @throws ValueError naming the mesh and the element or the problem (an empty mesh, one too
/// large for the walk).
PreparedMesh prepareMesh(TetMesh& mesh, const PrepareOptions& options = {});

}  // namespace tetcast
