#pragma once
// A seeded generator of degenerate render configurations: lattices split in 5 and 6,
// TetGen Delaunay meshes of jittered lattices, the eye on (or within 1e-12 of) a vertex, edge or
// face, inside a sliver, rays grazing sliver faces, big coordinates with small cells. Each case
// is a mesh (shared between the cases that view it) and the settings of one small image, made
// so that pixel centres land exactly on lattice lines and planes wherever the family asks.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <support/hash01.h>
#include <support/prepared_mesh.h>
#include <tetcast/render/renderer.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

namespace tetcast::degen {

/// A validated mesh (folds checked too) with its topology.
struct PreparedMesh : test::PreparedMesh {
    explicit PreparedMesh(TetMesh m);
};

struct DegenerateCase {
    std::string family;  ///< e.g. "lattice6", "delaunay-1e-9", "eye-on-vertex"
    std::string name;    ///< the case within its family (view, eye)
    std::shared_ptr<const PreparedMesh> mesh;
    RenderSettings settings;  ///< field "f", threads 2, method to be set by the caller
};

/// The families' names, in the order degenerateCases lists them.
std::vector<std::string> degenerateFamilies();

/// The cases of one family (a name of degenerateFamilies) for one seed (the seed moves the
/// jitters, picks the eyes and the views).
std::vector<DegenerateCase> degenerateCases(std::uint64_t seed, const std::string& family);

using test::hash01;

}  // namespace tetcast::degen
