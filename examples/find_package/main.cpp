// Consumer of an installed tetcast: builds a box grid, its topology, and prints the counts.
// Exits with 1 if the counts differ from the closed forms (so a test can rely on it).
#include <cstdio>

#include <tetcast/core/version.h>
#include <tetcast/tet/generators.h>
#include <tetcast/tet/topology.h>

int main() {
    const int n = 4;
    const tetcast::TetMesh mesh =
        tetcast::makeBoxGrid(n, n, n, {0, 0, 0}, {1, 1, 1}, tetcast::CubeSplit::Six);
    const tetcast::Topology topo = tetcast::buildTopology(mesh);
    const std::size_t components = tetcast::countComponents(mesh, topo);
    std::printf(
        "tetcast %s: %zu vertices, %zu tets, %zu faces, %zu boundary faces, %zu components\n",
        tetcast::kVersion, mesh.numPoints(), mesh.numTets(), topo.numFaces(),
        topo.boundaryFaces.size(), components);
    // Kuhn split: 6 tets a cube, 12n^2 boundary triangles, (24n^3 + 12n^2) / 2 faces.
    const bool ok = mesh.numTets() == std::size_t(6 * n * n * n) &&
                    topo.boundaryFaces.size() == std::size_t(12 * n * n) &&
                    topo.numFaces() == std::size_t(12 * n * n * n + 6 * n * n) && components == 1;
    std::printf("%s\n", ok ? "counts ok" : "counts WRONG");
    return ok ? 0 : 1;
}
