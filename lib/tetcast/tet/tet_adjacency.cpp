// Adjacency: every half-face (tet, corner) paired with the other half-face of its face by the
// partitioned matching of face_matching.cpp.
#include <tetcast/tet/tet_adjacency.h>

#include <tetcast/core/error.h>
#include <tetcast/core/detail/huge_pages.h>

#include <tetcast/tet/detail/face_matching.h>

namespace tetcast {

TetAdjacency buildAdjacency(const TetMesh& mesh, int threads, std::int64_t sliceHalfFaces) {
    const std::int64_t nt = std::int64_t(mesh.tets.size());
    const std::int64_t nv = std::int64_t(mesh.points.size());
    if (nt > TetAdjacency::kMaxTets || nv > kMaxElements)
        fail<ValueError>("topology: ", nt, " tets and ", nv, " vertices: more than ",
                         TetAdjacency::kMaxTets, " tets or a 32-bit vertex index can address");
    TetAdjacency adj;
    detail::allocateHuge(adj.across, std::size_t(nt), threads);
    detail::FaceMatchOptions options;
    options.partitionHalfFaces = sliceHalfFaces;
    const detail::FaceMatchResult r = detail::matchFaces(
        mesh, threads, options, adj.across.empty() ? nullptr : adj.across[0].data());
    if (r.badTet != detail::FaceMatchResult::kNone) {
        for (Index v : mesh.tets[std::size_t(r.badTet)])
            if (v < 0 || v >= nv)
                fail<ValueError>("topology: tet ", r.badTet, " has vertex ", v,
                                 " out of range [0, ", nv, ")");
    }
    if (!r.sharedFace.empty()) fail<ValueError>("topology: ", r.sharedFace);
    adj.numFaces = r.numFaces;
    adj.numBoundaryFaces = r.numBoundaryFaces;
    return adj;
}

}  // namespace tetcast
