"""mesh2tet and vdb2tet from Python: same results as the tools, errors, pyopenvdb grids."""

import json
import math

import numpy as np
import pytest

import tetcast
from conftest import run_tool

CUBE_POINTS = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                        (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)], dtype=float)
# Counter-clockwise seen from outside.
CUBE_TRIANGLES = np.array([(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
                           (2, 3, 7), (2, 7, 6), (0, 4, 7), (0, 7, 3), (1, 2, 6), (1, 6, 5)])


def write_off(path, points, triangles):
    lines = ["OFF", f"{len(points)} {len(triangles)} 0"]
    lines += [" ".join(repr(float(c)) for c in p) for p in points]
    lines += ["3 " + " ".join(str(int(i)) for i in t) for t in triangles]
    path.write_text("\n".join(lines) + "\n")
    return path


needs_mesh2tet = pytest.mark.skipif(not tetcast.HAVE_MESH2TET, reason="built without mesh2tet")
needs_vdb2tet = pytest.mark.skipif(not tetcast.HAVE_VDB2TET, reason="built without vdb2tet")


@needs_mesh2tet
def test_mesh2tet_matches_the_tool(tmp_path):
    off = write_off(tmp_path / "cube.off", CUBE_POINTS, CUBE_TRIANGLES)
    # TetGen 1.5 does not refine the 12-triangle cube while preserving its surface (-Y).
    mesh = tetcast.mesh2tet(off, out=tmp_path / "py.vtu", max_volume=0.01, analytic=["radial"],
                            fields={"lin": "linear"}, preserve_surface=False)
    rep = mesh.conversion_report
    assert rep["tets"] == mesh.num_tets > 100
    assert rep["output"] == str(tmp_path / "py.vtu")
    assert mesh.info()["total_volume"] == pytest.approx(1.0, rel=1e-9)
    assert set(mesh.fields) == {"radial", "lin"}
    np.testing.assert_allclose(mesh.fields["lin"], mesh.points.sum(axis=1) / 3, atol=1e-12)

    proc = run_tool("mesh2tet", off, tmp_path / "tool.vtu", "--max-volume", "0.01",
                    "--analytic", "radial", "--field", "lin=linear", "--no-preserve-surface", "--json")
    summary = json.loads(proc.stdout)
    assert summary["tets"] == rep["tets"] and summary["vertices"] == rep["vertices"]
    tool = tetcast.load(tmp_path / "tool.vtu")
    written = tetcast.load(tmp_path / "py.vtu")
    for m in (tool, written):
        assert np.array_equal(m.points, mesh.points)
        assert np.array_equal(m.tets, mesh.tets)
        for k in mesh.fields:
            assert np.array_equal(m.fields[k], mesh.fields[k])


@needs_mesh2tet
def test_mesh2tet_from_arrays_and_target(tmp_path):
    a = tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), max_volume=0.02, preserve_surface=False)
    b = tetcast.mesh2tet(write_off(tmp_path / "c.off", CUBE_POINTS, CUBE_TRIANGLES),
                         max_volume=0.02, preserve_surface=False)
    assert a.num_tets > 50
    assert np.array_equal(a.tets, b.tets) and np.array_equal(a.points, b.points)
    # Preserving the surface (the default), the cube stays 6 tets whatever the bound.
    assert tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), max_volume=0.02).num_tets == 6
    t = tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), target_tets=600, quality=2.0,
                         preserve_surface=False)
    assert 0.8 * 600 < t.num_tets < 1.2 * 600
    assert t.conversion_report["tetgen_runs"] >= 1
    assert not t.conversion_report["target_missed"]
    # The preserved cube cannot become 600 tets: the mesh comes back, with a warning.
    with pytest.warns(UserWarning, match="target of 600 tets not reached"):
        w = tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), target_tets=600)
    assert w.num_tets == 6 and w.conversion_report["target_missed"]


@needs_mesh2tet
def test_mesh2tet_repairs_winding_as_the_tool_does(tmp_path):
    flipped = CUBE_TRIANGLES.copy()
    flipped[::3] = flipped[::3, ::-1]  # every third triangle wound the other way
    mesh = tetcast.mesh2tet((CUBE_POINTS, flipped))
    rep = mesh.conversion_report["repairs"]
    assert rep["flipped_triangles"] == 4 and len(rep["notes"]) == 1
    assert mesh.info()["total_volume"] == pytest.approx(1.0, rel=1e-12)
    proc = run_tool("mesh2tet", write_off(tmp_path / "f.off", CUBE_POINTS, flipped),
                    tmp_path / "f.vtu", "--json")
    assert json.loads(proc.stdout)["repairs"] == rep


@needs_mesh2tet
def test_mesh2tet_errors(tmp_path):
    with pytest.raises(tetcast.ValueError, match="not closed"):
        tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES[:-1]))
    with pytest.raises(tetcast.IoError, match="missing.off"):
        tetcast.mesh2tet(tmp_path / "missing.off")
    with pytest.raises(tetcast.ValueError, match="quality must be >= 1"):
        tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), quality=0.5)
    with pytest.raises(tetcast.ValueError, match="unknown analytic field 'swirl'"):
        tetcast.mesh2tet((CUBE_POINTS, CUBE_TRIANGLES), analytic=["swirl"])
    with pytest.raises(tetcast.ValueError, match="out of range"):
        tetcast.mesh2tet((CUBE_POINTS, np.array([[0, 1, 99]])))


@needs_vdb2tet
def test_vdb2tet_file_matches_the_tool(tmp_path):
    vdb = tmp_path / "sphere.vdb"
    tetcast.example_vdb(vdb, "sphere", radius=1.0, voxel_size=0.15)
    assert any(g.startswith("sdf") for g in tetcast.list_vdb_grids(vdb))
    seen = []
    mesh = tetcast.vdb2tet(vdb, out=tmp_path / "py.vtu", grid="sdf", tolerance=0.05,
                           progress=seen.append)
    rep = mesh.conversion_report
    assert rep["grid"] == "sdf" and rep["region"] == "level set"
    assert rep["tets"] == mesh.num_tets > 100
    assert "sdf" in mesh.fields
    assert mesh.info()["total_volume"] == pytest.approx(4 / 3 * math.pi, rel=0.05)
    assert seen and all(0.0 <= f <= 1.0 for f in seen)
    summary = json.loads(run_tool("vdb2tet", vdb, tmp_path / "tool.vtu", "--grid", "sdf",
                                  "--tolerance", "0.05", "--json", "--quiet").stdout)
    assert summary["tets"] == rep["tets"]
    tool = tetcast.load(tmp_path / "tool.vtu")
    assert np.array_equal(tool.tets, mesh.tets) and np.array_equal(tool.points, mesh.points)


@needs_vdb2tet
def test_vdb2tet_tolerance_transfer_function_and_warning(tmp_path):
    vdb = tmp_path / "blobs.vdb"
    tetcast.example_vdb(vdb, "blobs", radius=1.0, voxel_size=0.08)
    vox = tetcast.vdb2tet(vdb, mode="voxels").conversion_report
    rel = tetcast.vdb2tet(vdb, tolerance="2%").conversion_report
    assert rel["tolerance_text"] == "2%" and rel["measure"] == "samples"
    assert rel["tets"] <= vox["tets"] == rel["voxel_split_tets"]
    assert rel["samples_over_tolerance"] == 0 and rel["max_error"] <= rel["tolerance"]
    absolute = tetcast.vdb2tet(vdb, tolerance=0.01).conversion_report
    assert absolute["tolerance"] == pytest.approx(0.01)
    scene = {"field": "density",
             "camera": {"eye": [4, 0, 0], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 40},
             "image": {"width": 8, "height": 8},
             "transfer_function": {"points": [[0.3, 0, 0, 0, 0], [0.8, 1, 1, 1, 10]]}}
    tf = tetcast.vdb2tet(vdb, transfer_function=scene).conversion_report
    assert tf["measure"] == "samples after the transfer function"
    # Like with like: auto runs the edge collapses only without a transfer function.
    assert tf["collapses"] == 0
    plain = tetcast.vdb2tet(vdb, tolerance="2%", collapse="off").conversion_report
    assert plain["collapses"] == 0 and rel["collapses"] > 0
    assert rel["tets"] < plain["tets"]
    assert tf["tets"] < plain["tets"]
    with pytest.raises(tetcast.ValueError, match="collapse"):
        tetcast.vdb2tet(vdb, collapse="sometimes")
    with pytest.warns(tetcast.ConversionWarning, match="max error"):
        capped = tetcast.vdb2tet(vdb, tolerance=1e-7, max_tets=500)
    assert capped.conversion_report["capped"]
    with pytest.raises(tetcast.ValueError, match="tolerance"):
        tetcast.vdb2tet(vdb, tolerance="1%%")


@needs_vdb2tet
def test_vdb2tet_takes_pyopenvdb_grids(tmp_path):
    vdb = pytest.importorskip("pyopenvdb")
    grid = vdb.createLevelSetSphere(radius=1.0, center=(0, 0, 0), voxelSize=0.15, halfWidth=3.0)
    grid.name = "ball"
    mesh = tetcast.vdb2tet(grid, tolerance=0.05)
    assert mesh.conversion_report["grid"] == "ball"
    assert "ball" in mesh.fields
    assert mesh.info()["total_volume"] == pytest.approx(4 / 3 * math.pi, rel=0.05)


@needs_vdb2tet
def test_vdb2tet_errors(tmp_path):
    vdb = tmp_path / "s.vdb"
    tetcast.example_vdb(vdb, "sphere", radius=1.0, voxel_size=0.2)
    with pytest.raises(tetcast.ValueError, match="nope"):
        tetcast.vdb2tet(vdb, grid="nope")
    with pytest.raises(tetcast.ValueError, match="mode 'fast'"):
        tetcast.vdb2tet(vdb, mode="fast")
    with pytest.raises(tetcast.IoError, match="missing.vdb"):
        tetcast.vdb2tet(tmp_path / "missing.vdb")

    def fail(fraction):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        tetcast.vdb2tet(vdb, progress=fail, out=tmp_path / "never.vtu")
    assert not (tmp_path / "never.vtu").exists()


def _flying_edges_sphere(vtk, n=16, iso=30.0):
    """An ellipsoid contoured by VTK's vtkFlyingEdges3D from integer values, so the iso value
    falls exactly on grid points: VTK then leaves coincident points and zero-area triangles."""
    img = vtk.vtkImageData()
    img.SetDimensions(n, n, n)
    values = vtk.vtkDoubleArray()
    c = (n - 1) / 2.0
    for k in range(n):
        for j in range(n):
            for i in range(n):
                values.InsertNextValue(float(round((i - c) ** 2 + (j - c) ** 2 + 1.3 * (k - c) ** 2)))
    img.GetPointData().SetScalars(values)
    contour = vtk.vtkFlyingEdges3D()
    contour.SetInputData(img)
    contour.SetValue(0, iso)
    contour.ComputeNormalsOff()
    contour.Update()
    return contour.GetOutput()


@needs_mesh2tet
def test_mesh2tet_repairs_what_vtk_writes(tmp_path):
    vtk = pytest.importorskip("vtk")
    surface = _flying_edges_sphere(vtk)
    for writer, name in ((vtk.vtkPLYWriter(), "fe.ply"), (vtk.vtkSTLWriter(), "fe.stl")):
        writer.SetFileName(str(tmp_path / name))
        writer.SetInputData(surface)
        assert writer.Write() == 1
    # The PLY keeps VTK's points as they are: without repairs it is refused.
    strict = run_tool("mesh2tet", tmp_path / "fe.ply", tmp_path / "strict.vtu", "--no-repair",
                      check=False)
    assert strict.returncode == 1 and "degenerate triangles" in strict.stderr
    volumes = {}
    for name in ("fe.ply", "fe.stl"):
        proc = run_tool("mesh2tet", tmp_path / name, tmp_path / (name + ".vtu"), "--json")
        summary = json.loads(proc.stdout)
        assert summary["volume_rel_error"] < 1e-9
        assert "turned the surface outward" in proc.stderr  # VTK winds this one inward
        volumes[name] = summary["volume"]
        if name == "fe.ply":
            rep = summary["repairs"]
            assert rep["merged_points"] > 0 and rep["collapsed_triangles"] > 0
            assert proc.stderr.count("mesh2tet: note:") == len(rep["notes"]) == 3
    # Both files hold the same surface (OpenMesh's STL reader merges points itself).
    assert volumes["fe.ply"] == pytest.approx(volumes["fe.stl"], rel=1e-6)
