#pragma once
/// @file cell_splitter.h
/// @brief CellSplitter: VTK's volume cells (hexahedron, voxel, wedge, pyramid, pentagonal and
/// hexagonal prisms, and the quadratic tetra, hexahedron, wedge, pyramid and triquadratic
/// hexahedron) into tets that conform across the cells' shared faces.
///
/// @code
///   tetcast::CellSplitter split(mesh.points);
///   for (cell c ...) split.split(type, ids, nodeCount, c);  // ids checked in range first
///   tetcast::applyCellSplit(split, mesh, std::move(fields));  // tets, Steiner points, fields
/// @endcode
///
/// Conformity (after Dompierre et al. 1999, "How to subdivide pyramids, prisms and hexahedra
/// into tetrahedra"): every polygonal face is split into triangles from its vertex of smallest
/// global id (a quad by the diagonal from that vertex), which the two cells sharing the face
/// choose alike. A cell is then the cone from its own smallest vertex over the triangles of the
/// faces that do not contain it: every face through that vertex has its diagonal there (the
/// vertex is the smallest of the face too), so no cone tet is flat and, for a convex cell, the
/// cone fills it exactly (hex 6 tets, prism 3, pyramid 2). A cell for which the cone has tets
/// of both orientations (a non-convex or twisted cell, as curvilinear grids have) takes a
/// Steiner point at its vertices' centroid, its point fields the vertices' mean, and becomes the
/// cone from it over all its face triangles (hex 12 tets), the same faces as before.
///
/// Quadratic cells are cut on their mid-edge nodes into linear sub-cells, which are split the
/// same way, so the field keeps its resolution: a corner tet (the apex of a pyramid: a
/// pyramid) at each corner and the inner polyhedron of the mid-edge nodes (the octahedron of
/// a quadratic tet: 8 tets in all; the cuboctahedron of a quadratic hex), and a triquadratic
/// hex into its eight sub-hexes.
///
/// Every tet made is positively oriented, except flat ones (coincident vertices), which are
/// kept so that the tets around them still share faces. Cells that are not volumes (vertices,
/// lines, polygons) are counted and skipped.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <tetcast/tet/tet_mesh.h>

namespace tetcast {

/// Outcome of CellSplitter::split for one cell.
enum class CellSplitResult {
    Split,          ///< tets appended
    NotVolume,      ///< a vertex, line or polygon cell: nothing appended
    Unsupported,    ///< a volume cell type the splitter does not know (polyhedron, Lagrange)
    WrongNodeCount  ///< the node count does not match the cell type
};

class CellSplitter {
  public:
    /// Highest VTK cell type counted in cellsOfType.
    static constexpr int kMaxType = 127;

    /// `points` must not change while the splitter is used; Steiner points are kept apart.
    explicit CellSplitter(const std::vector<Vec3d>& points);

    /// Nodes a cell of VTK type `type` has (4 for VTK_TETRA, 20 for VTK_QUADRATIC_HEXAHEDRON),
    /// 0 for a type with a variable count (polygons) and -1 for an unknown type.
    static int nodeCount(std::int64_t type);
    /// True for the volume cell types split() makes tets of.
    static bool isSupportedVolume(std::int64_t type);

    /// Splits cell number `cell` (type `type`, node ids `ids[0..n)` in [0, points.size())).
    CellSplitResult split(std::int64_t type, const std::int64_t* ids, std::size_t n,
                          std::size_t cell);

    /// Reserves room for about `tets` tets.
    void reserve(std::size_t tets);

    std::vector<Tet> tets;
    /// The cell each tet came from.
    std::vector<Index> tetCell;
    /// Steiner points, to be numbered after the file's points, and for each the ids of the
    /// vertices it is the mean of: steinerSources[steinerStart[k] .. steinerStart[k+1]).
    std::vector<Vec3d> steinerPoints;
    std::vector<std::size_t> steinerStart{0};
    std::vector<Index> steinerSources;
    /// Cells read, by VTK type (types above kMaxType are counted at kMaxType).
    std::array<std::uint64_t, kMaxType + 1> cellsOfType{};
    /// Cells whose tets overlap: neither the cone from their smallest vertex nor the one from
    /// their centroid has all its tets alike oriented (badly twisted or inside-out cells).
    std::uint64_t tangledCells = 0;

    /// A polyhedron as faces of local node indices (the tables of cell_splitter.cpp).
    struct Shape;

  private:
    void splitShape(const Shape& shape, const std::int64_t* ids, std::size_t cell);

    const std::vector<Vec3d>& mPoints;
};

/// Moves the split into `mesh`, whose points are the file's: the tets replace mesh.tets, the
/// Steiner points are appended, and `fields` (point fields with one tuple per file point, cell
/// fields one per file cell) become mesh.fields: a Steiner point takes the mean of its
/// vertices' values, a tet its cell's values.
/// @throws ValueError if a field's size does not match or the tets exceed 32-bit ids.
void applyCellSplit(CellSplitter& split, TetMesh& mesh, std::vector<ScalarField> fields,
                    std::size_t numCells);

}  // namespace tetcast
