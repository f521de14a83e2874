#include <tetcast/io/detail/vtk_cells.h>

#include <tetcast/core/error.h>
#include <tetcast/io/vtk_types.h>

namespace tetcast {

namespace {
void recordCells(const CellSplitter& split, const std::string& where, MeshReadReport* report,
                 const std::vector<std::uint64_t>& skipped) {
    if (!report) return;
    for (std::size_t t = 0; t < split.cellsOfType.size(); ++t)
        report->cellsOfType[t] += split.cellsOfType[t];
    for (std::size_t t = 0; t < skipped.size(); ++t)
        if (skipped[t] > 0)
            report->notes.push_back(where + std::to_string(skipped[t]) + " " +
                                    vtkCellTypeName(std::int64_t(t)) + " cell" +
                                    (skipped[t] == 1 ? "" : "s") +
                                    " skipped (not volumes), with their cell data");
    if (split.tangledCells > 0)
        report->notes.push_back(where + std::to_string(split.tangledCells) +
                                " cells are folded so that their tets overlap (inside-out or "
                                "badly twisted cells)");
}
}  // namespace

CellSplitter splitVtkCells(const std::vector<Vec3d>& points, const VtkCellArrays& cells,
                           const std::string& where, MeshReadReport* report) {
    const std::size_t nc = cells.types.size();
    const std::int64_t np = std::int64_t(points.size());
    CellSplitter split(points);
    split.reserve(cells.connectivity.size());
    std::vector<std::uint64_t> skipped(CellSplitter::kMaxType + 1, 0);
    for (std::size_t c = 0; c < nc; ++c) {
        const std::int64_t b = cells.offsets[c], e = cells.offsets[c + 1];
        const std::int64_t type = cells.types[c];
        if (e < b || b < 0)
            fail<IoError>(where, "cell ", c, ": offsets go from ", b, " to ", e,
                          " (they must not decrease)");
        if (std::uint64_t(e) > cells.connectivity.size())
            fail<IoError>(where, "cell ", c, ": offset ", e, " is past the ",
                          cells.connectivity.size(), " connectivity values");
        const std::int64_t* ids = cells.connectivity.data() + b;
        const std::size_t n = std::size_t(e - b);
        for (std::size_t i = 0; i < n; ++i)
            if (ids[i] < 0 || ids[i] >= np)
                fail<IoError>(where, "cell ", c, ": vertex id ", ids[i], " out of range [0, ", np,
                              ")");
        switch (split.split(type, ids, n, c)) {
            case CellSplitResult::Split:
                break;
            case CellSplitResult::NotVolume:
                ++skipped[std::size_t(type)];
                break;
            case CellSplitResult::WrongNodeCount:
                fail<IoError>(where, "cell ", c, ": ", vtkCellTypeName(type), " with ", n,
                              " vertices (expected ", CellSplitter::nodeCount(type), ")");
            case CellSplitResult::Unsupported:
                fail<IoError>(
                    where, "cell ", c, " is ", vtkCellTypeName(type), " (type ", type,
                    "), which tetcast cannot split into tets (supported: tetra, voxel, "
                    "hexahedron, wedge, pyramid, pentagonal and hexagonal prisms, quadratic "
                    "tetra, hexahedron, wedge and pyramid, triquadratic hexahedron)");
        }
    }
    recordCells(split, where, report, skipped);
    return split;
}

CellSplitter splitStructuredCells(const std::vector<Vec3d>& points, const std::int64_t dims[3],
                                  MeshReadReport* report) {
    CellSplitter split(points);
    const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
    if (nx < 2 || ny < 2 || nz < 2) return split;
    split.reserve(std::size_t((nx - 1) * (ny - 1) * (nz - 1) * 6));
    std::size_t cell = 0;
    for (std::int64_t k = 0; k + 1 < nz; ++k)
        for (std::int64_t j = 0; j + 1 < ny; ++j)
            for (std::int64_t i = 0; i + 1 < nx; ++i, ++cell) {
                const std::int64_t p = i + nx * (j + ny * k), sx = 1, sy = nx, sz = nx * ny;
                const std::int64_t ids[8] = {p,      p + sx,      p + sx + sy,      p + sy,
                                             p + sz, p + sx + sz, p + sx + sy + sz, p + sy + sz};
                split.split(12, ids, 8, cell);
            }
    recordCells(split, "", report, {});
    return split;
}

void finishSplit(CellSplitter& split, TetMesh& mesh, std::vector<ScalarField> fields,
                 std::size_t numCells, const std::string& where, MeshReadReport* report) {
    const std::size_t steiner = split.steinerPoints.size();
    try {
        applyCellSplit(split, mesh, std::move(fields), numCells);
    } catch (const ValueError& e) {
        fail<IoError>(where, e.what());
    }
    if (report) {
        report->tetsMade += mesh.tets.size();
        report->steinerPoints += steiner;
    }
}

}  // namespace tetcast
