"""Files written at test time by real VTK (Debian's python3-vtk9): every volume cell type, in
.vtu (several encodings) and legacy .vtk (ASCII and big-endian binary), structured .vts and
rectilinear .vtr grids, vector fields; and files as meshio and FEniCS write them. tetcast
reads them into conforming tets whose volume, per cell, is VTK's, with the fields VTK wrote."""

import base64
import json
import os
import struct
import subprocess
import zlib

import numpy as np
import pytest

import tetcast
from conftest import TOOL

vtk = pytest.importorskip(
    "vtk", reason="python3-vtk9 is not installed (scripts/setup.sh installs it): the corpus "
                  "written by VTK is skipped")
from vtk.util import numpy_support as ns  # noqa: E402

# Triangles a boundary face of VTK's surface filter (corners only) becomes in tetcast, by the
# face's node count in the cell: linear faces, quadratic faces cut on their mid-edge nodes.
QUADRATIC = {vtk.VTK_QUADRATIC_TETRA, vtk.VTK_QUADRATIC_HEXAHEDRON, vtk.VTK_QUADRATIC_WEDGE,
             vtk.VTK_QUADRATIC_PYRAMID}


def add_fields(grid):
    pts = ns.vtk_to_numpy(grid.GetPoints().GetData()).astype(np.float64)
    lin = ns.numpy_to_vtk(pts[:, 0] + 2 * pts[:, 1] - 0.5 * pts[:, 2], deep=1)
    lin.SetName("lin")
    grid.GetPointData().AddArray(lin)
    vel = ns.numpy_to_vtk(np.column_stack([pts[:, 1], -pts[:, 0], 0.5 + 0 * pts[:, 2]]), deep=1)
    vel.SetName("velocity")
    grid.GetPointData().AddArray(vel)
    cid = ns.numpy_to_vtk(np.arange(grid.GetNumberOfCells(), dtype=np.float64), deep=1)
    cid.SetName("cid")
    grid.GetCellData().AddArray(cid)
    return pts


def cell_volumes(grid):
    f = vtk.vtkCellSizeFilter()
    f.SetInputData(grid)
    f.ComputeVertexCountOff()
    f.ComputeLengthOff()
    f.ComputeAreaOff()
    f.Update()
    return ns.vtk_to_numpy(f.GetOutput().GetCellData().GetArray("Volume"))


def tet_volumes(mesh):
    p = mesh.points[mesh.tets]
    return np.einsum("ij,ij->i", p[:, 1] - p[:, 0],
                     np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])) / 6.0


def boundary_triangles(grid, quadratic):
    sf = vtk.vtkDataSetSurfaceFilter()
    sf.SetInputData(grid)
    sf.SetNonlinearSubdivisionLevel(0)
    sf.Update()
    out = sf.GetOutput()
    n = 0
    for i in range(out.GetNumberOfCells()):
        corners = out.GetCell(i).GetNumberOfPoints()
        n += (4 if corners == 3 else 6) if quadratic else corners - 2
    return n


def expected_boundary(grid, cell_type):
    if cell_type == vtk.VTK_TRIQUADRATIC_HEXAHEDRON:  # each face: four sub-quads
        return 4 * boundary_triangles(grid, False)
    return boundary_triangles(grid, cell_type in QUADRATIC)


def triquadratic_grid(n=2):
    """n^3 triquadratic hexahedra on a (2n+1)^3 lattice (vtkCellTypeSource has none)."""
    m = 2 * n + 1
    pc = vtk.vtkTriQuadraticHexahedron().GetParametricCoords()
    pc = np.array([pc[3 * i:3 * i + 3] for i in range(27)])
    grid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    for k in range(m):
        for j in range(m):
            for i in range(m):
                pts.InsertNextPoint(i * 0.5 + 0.05 * j, j * 0.5, k * 0.5 + 0.03 * i)
    grid.SetPoints(pts)
    for k in range(n):
        for j in range(n):
            for i in range(n):
                ids = [int((i * 2 + 2 * c[0]) + m * ((j * 2 + 2 * c[1]) + m * (k * 2 + 2 * c[2])))
                       for c in pc]
                grid.InsertNextCell(vtk.VTK_TRIQUADRATIC_HEXAHEDRON, 27, ids)
    return grid


def source_grid(cell_type):
    if cell_type == vtk.VTK_TRIQUADRATIC_HEXAHEDRON:
        return triquadratic_grid()
    s = vtk.vtkCellTypeSource()
    s.SetCellType(cell_type)
    s.SetBlocksDimensions(3, 2, 2)
    s.Update()
    grid = vtk.vtkUnstructuredGrid()
    grid.DeepCopy(s.GetOutput())
    # A shear, so that no face is axis-aligned.
    p = ns.vtk_to_numpy(grid.GetPoints().GetData())
    p[:, 0] += 0.2 * p[:, 1] + 0.1 * p[:, 2]
    grid.GetPoints().Modified()
    return grid


def write_xml(grid, path, mode, compress, header64=True):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(str(path))
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    if not compress:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    assert w.Write() == 1


def write_legacy(grid, path, binary):
    w = vtk.vtkUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(str(path))
    if binary:
        w.SetFileTypeToBinary()  # big-endian, as VTK always writes legacy binary
    assert w.Write() == 1


# (vtkCellTypeSource's pentagonal and hexagonal prisms have polygons with collinear vertices,
# T-junctions for any triangulation: the prisms are tested on regular ones in C++.)
CELL_TYPES = [vtk.VTK_TETRA, vtk.VTK_VOXEL, vtk.VTK_HEXAHEDRON, vtk.VTK_WEDGE, vtk.VTK_PYRAMID,
              vtk.VTK_QUADRATIC_TETRA,
              vtk.VTK_QUADRATIC_HEXAHEDRON, vtk.VTK_QUADRATIC_WEDGE, vtk.VTK_QUADRATIC_PYRAMID,
              vtk.VTK_TRIQUADRATIC_HEXAHEDRON]


def check_against_vtk(mesh, grid, pts, cell_type):
    # Every tet positive, each cell's tets fill exactly its volume (the cell data followed).
    vol = tet_volumes(mesh)
    if cell_type != vtk.VTK_TETRA:
        assert vol.min() > 0
    cid = mesh.fields["cid"].astype(int)
    per_cell = np.bincount(cid, weights=np.abs(vol), minlength=grid.GetNumberOfCells())
    # vtkCellSizeFilter gives 0 for triquadratic hexahedra; triquadratic_grid's are affine, of
    # volume 1.
    want = (np.ones(grid.GetNumberOfCells()) if cell_type == vtk.VTK_TRIQUADRATIC_HEXAHEDRON
            else np.abs(cell_volumes(grid)))
    np.testing.assert_allclose(per_cell, want, rtol=1e-6, atol=1e-9)
    # Conforming: the only boundary faces are the grid's.
    st = mesh.info()
    assert st["boundary_faces"] == expected_boundary(grid, cell_type)
    assert st["components"] == 1
    # Point fields as VTK wrote them, vectors with their components.
    n = len(pts)
    np.testing.assert_allclose(mesh.points[:n], pts, rtol=1e-6, atol=1e-7)  # VTK ascii: 9 digits
    lin = mesh.fields["lin"]
    np.testing.assert_allclose(lin[:n], pts[:, 0] + 2 * pts[:, 1] - 0.5 * pts[:, 2], rtol=1e-9,
                               atol=1e-9)
    v = mesh.fields["velocity"]
    assert v.shape == (len(mesh.points), 3)
    np.testing.assert_allclose(v[:n, 0], pts[:, 1], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("cell_type", CELL_TYPES)
def test_every_cell_type_in_every_encoding(tmp_path, cell_type):
    grid = source_grid(cell_type)
    pts = add_fields(grid)
    files = {"ascii.vtu": lambda p: write_xml(grid, p, "ascii", False),
             "binary_zlib.vtu": lambda p: write_xml(grid, p, "binary", True, header64=False),
             "appended.vtu": lambda p: write_xml(grid, p, "appended", False),
             "ascii.vtk": lambda p: write_legacy(grid, p, False),
             "binary.vtk": lambda p: write_legacy(grid, p, True)}
    for name, write in files.items():
        path = tmp_path / name
        write(path)
        mesh = tetcast.TetMesh.load(path)
        check_against_vtk(mesh, grid, pts, cell_type)
        rep = mesh.read_report
        assert rep["tets_made"] == len(mesh.tets)
        assert sum(rep["cells_read"].values()) == grid.GetNumberOfCells()


def test_info_reports_cells_tets_and_components(tmp_path):
    if not TOOL:
        pytest.skip("TETCAST_TOOL not set")
    grid = source_grid(vtk.VTK_HEXAHEDRON)
    add_fields(grid)
    write_xml(grid, tmp_path / "hex.vtu", "appended", True)
    out = subprocess.run([TOOL, "info", "--json", str(tmp_path / "hex.vtu")], check=True,
                         capture_output=True, text=True).stdout
    j = json.loads(out)
    assert j["cells_read"] == {"VTK_HEXAHEDRON": grid.GetNumberOfCells()}
    assert j["tets_made"] == j["tets"] == 6 * grid.GetNumberOfCells()
    comps = {f["name"]: f["components"] for f in j["fields"]}
    assert comps == {"DistanceToCenter": 1, "Polynomial": 1, "lin": 1, "velocity": 3, "cid": 1}
    text = subprocess.run([TOOL, "info", str(tmp_path / "hex.vtu")], check=True,
                          capture_output=True, text=True).stdout
    assert "cells read       12 VTK_HEXAHEDRON" in text
    assert "velocity" in text and "3 components" in text


def curvilinear_grid(ni=24, nj=16, nk=12):
    """A Blunt-Fin-like curvilinear grid: a half annulus swept and sheared, with a velocity."""
    g = vtk.vtkStructuredGrid()
    g.SetDimensions(ni, nj, nk)
    pts = vtk.vtkPoints()
    for k in range(nk):
        for j in range(nj):
            for i in range(ni):
                r = 1.0 + 2.0 * j / (nj - 1) + 0.1 * np.sin(3.0 * i / ni)
                a = np.pi * i / (ni - 1)
                z = 3.0 * k / (nk - 1)
                pts.InsertNextPoint(r * np.cos(a) + 0.2 * z, r * np.sin(a), z + 0.1 * r)
    g.SetPoints(pts)
    p = ns.vtk_to_numpy(pts.GetData())
    rho = ns.numpy_to_vtk(np.exp(-((p[:, 0] - 0.5) ** 2 + p[:, 1] ** 2) / 2.0), deep=1)
    rho.SetName("density")
    g.GetPointData().AddArray(rho)
    mom = ns.numpy_to_vtk(np.column_stack([-p[:, 1], p[:, 0], 0.3 + 0 * p[:, 2]]), deep=1)
    mom.SetName("momentum")
    g.GetPointData().AddArray(mom)
    return g


def scene_for(bounds, field, size=96, lo_value=0.0, hi_value=1.0):
    (lo, hi) = np.array(bounds[0]), np.array(bounds[1])
    c = (lo + hi) / 2
    return {"field": field,
            "camera": {"eye": list(c + np.array([1.0, -2.5, 1.5]) * np.max(hi - lo)),
                       "target": list(c), "up": [0, 0, 1], "fov_y": 40.0},
            "image": {"width": size, "height": size},
            "transfer_function": {"points": [[lo_value, 0, 0, 0, 0.0],
                                              [hi_value, 1.0, 0.7, 0.3, 1.5]]}}


def test_structured_grid_renders_close_to_vtks_tetrahedralization(tmp_path):
    g = curvilinear_grid()
    w = vtk.vtkXMLStructuredGridWriter()
    w.SetInputData(g)
    w.SetFileName(str(tmp_path / "fin.vts"))
    assert w.Write() == 1
    tf = vtk.vtkDataSetTriangleFilter()
    tf.SetInputData(g)
    tf.Update()
    write_xml(tf.GetOutput(), tmp_path / "fin_vtk_tets.vtu", "appended", True)
    ours = tetcast.TetMesh.load(tmp_path / "fin.vts")
    theirs = tetcast.TetMesh.load(tmp_path / "fin_vtk_tets.vtu")
    assert ours.read_report["cells_read"] == {"VTK_HEXAHEDRON": 23 * 15 * 11}
    np.testing.assert_allclose(np.sum(np.abs(tet_volumes(ours))),
                               np.sum(np.abs(tet_volumes(theirs))), rtol=2e-3)
    assert ours.info()["boundary_faces"] == theirs.info()["boundary_faces"]
    scene = scene_for(ours.bounds, "density")
    a, sa = tetcast.render(scene, mesh=ours)
    b, sb = tetcast.render(scene, mesh=theirs)
    assert sa["lost_rays"] == 0 and sb["lost_rays"] == 0
    covered_a, covered_b = a[..., 3] > 1e-4, b[..., 3] > 1e-4
    assert np.array_equal(covered_a, covered_b)
    # The two pick other diagonals, so they interpolate a little differently.
    diff = np.abs(a[..., 3] - b[..., 3])
    assert diff.max() < 0.02 and diff[covered_a].mean() < 2e-3
    # The vector's magnitude and components render.
    for field in ["momentum", "momentum:magnitude", "momentum:x", "momentum:2"]:
        img, st = tetcast.render(scene_for(ours.bounds, field, lo_value=-4, hi_value=4),
                                 mesh=ours)
        assert st["lost_rays"] == 0 and img[..., 3].max() > 0


def test_rectilinear_grid(tmp_path):
    g = vtk.vtkRectilinearGrid()
    xs, ys, zs = [0, 0.5, 2, 2.25], [-1, 0, 1], [0, 1, 3, 4, 7]
    g.SetDimensions(len(xs), len(ys), len(zs))
    for setter, c in zip([g.SetXCoordinates, g.SetYCoordinates, g.SetZCoordinates], [xs, ys, zs]):
        setter(ns.numpy_to_vtk(np.array(c, dtype=np.float64), deep=1))
    f = ns.numpy_to_vtk(np.arange(g.GetNumberOfPoints(), dtype=np.float32), deep=1)
    f.SetName("f")
    g.GetPointData().AddArray(f)
    c = ns.numpy_to_vtk(np.arange(g.GetNumberOfCells(), dtype=np.int32), deep=1)
    c.SetName("c")
    g.GetCellData().AddArray(c)
    w = vtk.vtkXMLRectilinearGridWriter()
    w.SetInputData(g)
    w.SetFileName(str(tmp_path / "r.vtr"))
    assert w.Write() == 1
    m = tetcast.TetMesh.load(tmp_path / "r.vtr")
    assert len(m.points) == g.GetNumberOfPoints() and len(m.tets) == 6 * g.GetNumberOfCells()
    assert np.sum(tet_volumes(m)) == pytest.approx(2.25 * 2 * 7, rel=1e-12)
    np.testing.assert_array_equal(m.fields["f"], np.arange(g.GetNumberOfPoints()))
    per_cell = np.bincount(m.fields["c"].astype(int), weights=tet_volumes(m))
    np.testing.assert_allclose(per_cell, cell_volumes(g), rtol=1e-12)
    for i in range(g.GetNumberOfPoints()):
        assert tuple(m.points[i]) == g.GetPoint(i)


def test_multi_piece_file_with_empty_pieces(tmp_path):
    grid = source_grid(vtk.VTK_HEXAHEDRON)
    add_fields(grid)
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(str(tmp_path / "pieces.vtu"))
    w.SetNumberOfPieces(3)
    w.SetDataModeToAscii()
    assert w.Write() == 1
    text = open(tmp_path / "pieces.vtu").read()
    assert text.count("<Piece") == 3
    # An empty piece, as parallel writers leave them, first and last.
    empty = ('<Piece NumberOfPoints="0" NumberOfCells="0"><PointData/><CellData/><Points/>'
             '<Cells/></Piece>')
    text = text.replace("<Piece", empty + "<Piece", 1).replace("</UnstructuredGrid>",
                                                              empty + "</UnstructuredGrid>")
    (tmp_path / "pieces.vtu").write_text(text)
    m = tetcast.TetMesh.load(tmp_path / "pieces.vtu")
    # (Without a pipeline to split it, the writer puts the whole grid in each piece.)
    assert len(m.tets) == 3 * 6 * grid.GetNumberOfCells()
    assert {"lin", "velocity", "cid"} <= set(m.fields)
    assert np.sum(tet_volumes(m)) == pytest.approx(3 * np.sum(cell_volumes(grid)), rel=1e-6)


def vtu_text(points, conn, offsets, types, extra_point="", header="UInt64", types_type="UInt8",
             encode=None):
    """A hand-made .vtu as other writers make them; `encode` turns (array, type) into text."""
    def arr(name, values, vtype, comps=1):
        fmt = "ascii" if encode is None else "binary"
        body = " ".join(str(v) for v in np.ravel(values)) if encode is None else encode(values, vtype)
        nc = f' NumberOfComponents="{comps}"' if comps != 1 else ""
        return f'<DataArray type="{vtype}" Name="{name}"{nc} format="{fmt}">{body}</DataArray>'
    comp = ' compressor="vtkZLibDataCompressor"' if encode is not None else ""
    return (f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="0.1" '
            f'byte_order="LittleEndian" header_type="{header}"{comp}><UnstructuredGrid>'
            f'<Piece NumberOfPoints="{len(points)}" NumberOfCells="{len(types)}">'
            f'<Points>{arr("points", points, "Float64", 3)}</Points>'
            f'<Cells>{arr("connectivity", conn, "Int64")}{arr("offsets", offsets, "Int64")}'
            f'{arr("types", types, types_type)}</Cells>'
            f'<PointData>{extra_point}</PointData></Piece></UnstructuredGrid></VTKFile>\n')


def two_hexes():
    pts = np.array([(i, j, k) for k in range(2) for j in range(2) for i in range(3)], float)
    idx = lambda i, j, k: i + 3 * (j + 2 * k)
    conn = []
    for i in range(2):
        conn += [idx(i, 0, 0), idx(i + 1, 0, 0), idx(i + 1, 1, 0), idx(i, 1, 0),
                 idx(i, 0, 1), idx(i + 1, 0, 1), idx(i + 1, 1, 1), idx(i, 1, 1)]
    return pts, conn


def test_fenics_style_padded_offsets_and_vector(tmp_path):
    # Old DOLFIN writers: ascii, an 'offsets' array as long as the connectivity, a vector 'u'.
    pts, conn = two_hexes()
    offsets = [8, 16] + [0] * 14
    u = np.column_stack([pts[:, 0], pts[:, 1] * 2, -pts[:, 2]])
    extra = ('<DataArray type="Float64" Name="u" NumberOfComponents="3" format="ascii">'
             + " ".join(str(v) for v in u.ravel()) + "</DataArray>")
    for types_type in ["UInt8", "Int32", "Int64"]:
        p = tmp_path / f"fenics_{types_type}.vtu"
        p.write_text(vtu_text(pts, conn, offsets, [12, 12], extra, types_type=types_type))
        m = tetcast.TetMesh.load(p)
        assert len(m.tets) == 12 and np.sum(tet_volumes(m)) == pytest.approx(2.0)
        np.testing.assert_array_equal(m.fields["u"][:len(pts)], u)
        assert m.info()["boundary_faces"] == 2 * 10


def test_meshio_style_zlib_uint32_headers(tmp_path):
    # meshio: inline base64, zlib, header_type UInt32 (header and data encoded apart).
    def encode(values, vtype):
        dt = {"Float64": "<f8", "Int64": "<i8", "UInt8": "u1"}[vtype]
        raw = np.asarray(values, dtype=dt).tobytes()
        c = zlib.compress(raw)
        head = struct.pack("<4I", 1, len(raw), len(raw), len(c))
        return (base64.b64encode(head) + base64.b64encode(c)).decode()
    pts, conn = two_hexes()
    p = tmp_path / "meshio.vtu"
    p.write_text(vtu_text(pts, conn, [8, 16], [12, 12], header="UInt32", encode=encode))
    m = tetcast.TetMesh.load(p)
    assert len(m.tets) == 12 and np.sum(tet_volumes(m)) == pytest.approx(2.0)


def test_quadratic_tet_and_hex_grids_render_without_holes(tmp_path):
    for cell_type in [vtk.VTK_QUADRATIC_TETRA, vtk.VTK_HEXAHEDRON]:
        grid = source_grid(cell_type)
        add_fields(grid)
        write_xml(grid, tmp_path / "g.vtu", "appended", True)
        m = tetcast.TetMesh.load(tmp_path / "g.vtu")
        img, st = tetcast.render(scene_for(m.bounds, "velocity:magnitude"), mesh=m)
        assert st["lost_rays"] == 0 and st["nan_pixels"] == 0
        assert img[..., 3].max() > 0
