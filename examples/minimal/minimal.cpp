// minimal.cpp: the smallest complete tour of a tetcast tet grid.
//
// It builds a grid, attaches a scalar field, validates it, derives its topology, and then
// uses the topology the way a ray caster does: it walks from tet to tet through shared faces
// to find the tet that contains a point, and interpolates the field there.
//
// Build (in the tetcast tree): the target `tetcast_example_minimal`. Outside the tree, see
// examples/find_package for the CMake lines; this file only needs tetcast::core.
#include <cstdio>

#include <tetcast/tet/generators.h>
#include <tetcast/tet/tet_mesh.h>
#include <tetcast/tet/topology.h>
#include <tetcast/tet/validation.h>

int main() {
    using namespace tetcast;

    // 1. A grid. TetMesh is plain data: `points` (double), `tets` (four vertex ids each) and
    //    named `fields`. makeBoxGrid fills it with 3x3x3 cubes over [0,1]^3, each cube split
    //    into 6 tets. You could equally fill the arrays yourself, or read a file with
    //    readMesh() from <tetcast/io/mesh_io.h>.
    TetMesh mesh = makeBoxGrid(3, 3, 3, {0, 0, 0}, {1, 1, 1}, CubeSplit::Six);

    // 2. A field: one value per vertex, interpolated linearly inside each tet. A linear
    //    function is reproduced exactly by that interpolation, which we check at the end.
    auto f = [](const Vec3d& p) { return 1.0 + 2.0 * p.x - 3.0 * p.y + 0.5 * p.z; };
    addPointField(mesh, "f", f);

    // 3. Validation. Everything downstream assumes valid input, so check it once, right after
    //    loading: ids in range, no repeated or duplicate tets, at most two tets per face,
    //    finite numbers. Inverted tets are fixed in place (two corners swapped). Errors are
    //    thrown as tetcast::ValueError with a message naming the element; here there are none.
    //    Passing a Topology pointer builds the topology of the fixed mesh in the same call.
    Topology topo;
    ValidationOptions options;
    options.name = "box grid";  // used in error messages, usually the file name
    const ValidationReport report = validateMesh(mesh, options, &topo);
    std::printf("validated: %zu inverted tets fixed, %zu zero-volume tets\n", report.invertedFixed,
                report.zeroVolume);

    // 4. Topology: flat arrays indexed by tet or face id.
    //    tetFaces[t][k]      the face opposite corner k of tet t
    //    tetNeighbors[t][k]  the tet on the other side of that face, or kNoIndex (boundary)
    //    faceTets[f]         the one or two tets of face f
    //    boundaryFaces       the faces with a single tet: the surface of the grid
    std::printf("%zu vertices, %zu tets, %zu faces, %zu on the boundary, %zu component(s)\n",
                mesh.numPoints(), mesh.numTets(), topo.numFaces(), topo.boundaryFaces.size(),
                countComponents(mesh, topo));

    // 5. A walk. Every tet is positively oriented after validation, and the corners of face k
    //    are ordered (kTetFaceCorners) so that its normal points out of the tet. So the sign
    //    of orient3dSign(face corners..., p) tells whether p lies beyond face k; if it does,
    //    step to the neighbour across it. On a grid like this one the walk reaches the tet
    //    containing p; on arbitrary meshes a walk can cycle, hence the step limit.
    const Vec3d p{0.71, 0.23, 0.52};
    Index t = 0;
    int steps = 0;
    for (; steps < 1000; ++steps) {
        const Tet& tet = mesh.tets[std::size_t(t)];
        int exit = -1;
        for (int k = 0; k < 4 && exit < 0; ++k) {
            const Vec3d& a = mesh.points[std::size_t(tet[std::size_t(kTetFaceCorners[k][0])])];
            const Vec3d& b = mesh.points[std::size_t(tet[std::size_t(kTetFaceCorners[k][1])])];
            const Vec3d& c = mesh.points[std::size_t(tet[std::size_t(kTetFaceCorners[k][2])])];
            if (orient3dSign(a, b, c, p) > 0) exit = k;
        }
        if (exit < 0) break;  // p is inside (or on) tet t
        t = topo.tetNeighbors[std::size_t(t)][std::size_t(exit)];
        if (t == kNoIndex) {
            std::printf("the point is outside the grid\n");
            return 1;
        }
    }
    std::printf("point (%g, %g, %g) is in tet %d, found in %d steps from tet 0\n", p.x, p.y, p.z, t,
                steps);

    // 6. Interpolation: barycentric coordinates are ratios of signed volumes (orient3dFast is
    //    six times the signed volume), the field is their weighted sum of corner values.
    const Tet& tet = mesh.tets[std::size_t(t)];
    const Vec3d c[4] = {mesh.points[std::size_t(tet[0])], mesh.points[std::size_t(tet[1])],
                        mesh.points[std::size_t(tet[2])], mesh.points[std::size_t(tet[3])]};
    const double whole = orient3dFast(c[0], c[1], c[2], c[3]);
    const double w[4] = {
        orient3dFast(p, c[1], c[2], c[3]) / whole, orient3dFast(c[0], p, c[2], c[3]) / whole,
        orient3dFast(c[0], c[1], p, c[3]) / whole, orient3dFast(c[0], c[1], c[2], p) / whole};
    const ScalarField& field = *mesh.findField("f");
    double value = 0;
    for (int i = 0; i < 4; ++i) value += w[i] * field.values[std::size_t(tet[std::size_t(i)])];
    const double exact = f(p);
    const bool ok = value > exact - 1e-12 && value < exact + 1e-12;
    std::printf("f(p) interpolated %.15g, exact %.15g: interpolation %s\n", value, exact,
                ok ? "ok" : "WRONG");
    return ok ? 0 : 1;
}
