#pragma once
/// @file face_matching.h
/// @brief Internal: pairs the half-faces of a TetMesh (the work behind buildAdjacency and the
/// face checks of validateMesh), in parallel, with 4 to 8 bytes a tet of scratch.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast::detail {

struct FaceMatchOptions {
    /// Bit t set: tet t is read with corners 2 and 3 swapped (validation's orientation fix,
    /// applied to the mesh only once every check has passed). Null: as stored.
    const std::uint64_t* swapped = nullptr;
    /// Average half-faces per partition of lowest vertices (0: a default that fits in L2).
    std::int64_t partitionHalfFaces = 0;
    /// Look for two tets with the same vertex set (they share all four faces).
    bool findDuplicates = false;
};

struct FaceMatchResult {
    static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
    std::size_t numFaces = 0, numBoundaryFaces = 0;
    /// The lowest tet with a vertex out of range (nothing else is then done), or kNone.
    std::int64_t badTet = kNone;
    /// With findDuplicates: the lowest tet that has a duplicate, and its lowest duplicate.
    std::int64_t duplicateA = kNone, duplicateB = kNone;
    /// A face of more than two tets, the lowest by its vertices: "face (a, b, c) is shared by
    /// N tets (t, ...); at most two may share a face"; empty when there is none.
    std::string sharedFace;
};

/// Pairs every half-face (tet t, corner k; code 4t + k) with the other half-face of its face.
/// `across` (4 per tet, or null when only the checks are wanted) receives the partner's code
/// or 0xffffffff on the boundary; entries of a face with more than two tets are unspecified.
/// The result is the same for any thread count and partition size. The mesh must have at
/// most 2^30 - 1 tets and 2^31 - 1 vertices.
///
/// The half-faces are bucketed by their lowest vertex: a count per (tet block, partition of
/// vertex ids), a scatter of the tets' ids into the one or two partitions of their faces'
/// lowest vertices, then each partition, small enough for the L2 cache, pairs its half-faces
/// through a hash table of its faces (sorted by vertex and face where one has three tets).
FaceMatchResult matchFaces(const TetMesh& mesh, int threads, const FaceMatchOptions& options,
                           std::uint32_t* across);

}  // namespace tetcast::detail
