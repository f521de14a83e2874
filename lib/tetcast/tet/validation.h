#pragma once
/// @file validation.h
/// @brief Checks a TetMesh before anything relies on it, and fixes what can be fixed.
///
/// @code
///   tetcast::TetMesh mesh = tetcast::readMesh("mesh.vtu");
///   tetcast::ValidationOptions opt;
///   opt.name = "mesh.vtu";
///   tetcast::Topology topo;
///   auto report = tetcast::validateMesh(mesh, opt, &topo);  // throws on the first error
/// @endcode
///
/// Errors (each a ValueError naming the element, e.g. "mesh.vtu: tet 17 has vertex 9999 out
/// of range [0, 125)"), checked in this order: a field with the wrong number of values,
/// non-finite coordinates or field values (unless allowed), vertex ids out of range, a vertex
/// repeated in a tet, two tets with the same vertex set, a face shared by more than two tets.
/// Fixed and counted: inverted tets (two corners swapped). Kept and counted: zero-volume tets,
/// and folds (with checkFolds).
/// Orientation uses the exact predicate orient3dSign, so the verdict does not depend on
/// rounding. The first offending element (lowest id) is reported, for any thread count.
#include <cstddef>
#include <string>
#include <vector>

#include <tetcast/tet/folds.h>
#include <tetcast/tet/tet_adjacency.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>

namespace tetcast {

/// What validateMesh checks and fixes.
struct ValidationOptions {
    /// Accept NaN or infinite coordinates and field values (counted, not an error). Tets
    /// touching a non-finite vertex are then left as they are.
    bool allowNonFinite = false;
    /// Swap two corners of each inverted tet; otherwise an inverted tet is an error.
    bool fixOrientation = true;
    /// Build the topology to find faces shared by more than two tets (the costly check).
    bool checkFaces = true;
    /// Find folds (folds.h) when a topology or adjacency is asked for: two exact orientation
    /// tests per interior face, so off unless wanted (`tetcast info` wants them).
    bool checkFolds = false;
    /// Name used in messages (typically the file name); "mesh" when empty.
    std::string name;
    /// As in parallelFor.
    int threads = 0;
};

/// What validateMesh found and did.
struct ValidationReport {
    std::size_t invertedFixed = 0;      ///< Inverted tets made positive by a corner swap.
    std::size_t zeroVolume = 0;         ///< Tets of exactly zero volume (kept).
    std::size_t nonFinitePoints = 0;    ///< Vertices with a NaN or infinite coordinate.
    std::size_t nonFiniteValues = 0;    ///< NaN or infinite field values, all fields.
    std::vector<Index> zeroVolumeTets;  ///< The first few zero-volume tets (at most 16).
    /// Seconds spent matching the faces (duplicate tets, shared faces, the adjacency and the
    /// topology when asked for): the topology's share of the validation's time.
    double faceSeconds = 0;
    /// Folds (two tets on the same side of their face: overlapping, not just flipped), found
    /// after the orientation fix with ValidationOptions::checkFolds (folds.h). Kept, not an
    /// error.
    FoldReport folds;
};

/// Validates `mesh` in place (see the file comment). When `topology` or `adjacency` is given
/// it receives that connectivity of the fixed mesh (so it is built once), and the face check is
/// done regardless of `options.checkFaces`. The checks of the tets (ids, orientation) take
/// one pass; duplicate tets and over-shared faces one matching of the half-faces (4 to 8
/// bytes a tet of scratch, freed on return); the mesh changes (orientation fixes) only when every
/// check has passed.
/// @throws ValueError naming the file, the element and the problem.
ValidationReport validateMesh(TetMesh& mesh, const ValidationOptions& options = {},
                              Topology* topology = nullptr, TetAdjacency* adjacency = nullptr);

}  // namespace tetcast
