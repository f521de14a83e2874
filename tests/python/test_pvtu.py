"""Partitioned grids (.pvtu) from tetcast's side and from VTK's: `tetcast partition` writes
them, the module loads and renders them as the whole grid, and VTK's
vtkXMLPUnstructuredGridReader opens them with every cell and field."""

import json
import os
import subprocess

import numpy as np
import pytest

import tetcast
from conftest import TOOL, assert_same_mesh, box_mesh, box_scene


def partition(tmp_path, pieces=4):
    m = box_mesh(5)
    rng = np.random.default_rng(7)
    m.add_field("cellv", rng.random(m.num_tets))
    m.save(tmp_path / "box.vtu")
    if not TOOL:
        pytest.skip("the tetcast tool is not built")
    subprocess.run([TOOL, "partition", str(tmp_path / "box.vtu"), str(tmp_path / "box4.pvtu"),
                    "--pieces", str(pieces), "--quiet"], check=True)
    return m, tmp_path / "box4.pvtu"


def test_module_loads_and_renders_a_pvtu_as_the_whole_grid(tmp_path):
    m, pvtu = partition(tmp_path)
    back = tetcast.load(str(pvtu))
    assert_same_mesh(back, m)
    whole, _ = tetcast.render(box_scene(), mesh=m)
    scene = box_scene(mesh=str(pvtu))
    (tmp_path / "s.json").write_text(json.dumps(scene))
    joined, stats = tetcast.render(str(tmp_path / "s.json"))
    assert stats["lost_rays"] == 0
    np.testing.assert_array_equal(whole, joined)  # the same grid: the same bits


def test_vtk_reads_every_cell_and_field(tmp_path):
    vtk = pytest.importorskip("vtkmodules.vtkIOXML",
                              reason="VTK (Debian python3-vtk9) is missing")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    m, pvtu = partition(tmp_path, pieces=3)
    r = vtk.vtkXMLPUnstructuredGridReader()
    r.SetFileName(str(pvtu))
    r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfCells() == m.num_tets
    cd, pd = g.GetCellData(), g.GetPointData()
    cell_ids = vtk_to_numpy(cd.GetArray("GlobalCellIds"))
    point_ids = vtk_to_numpy(pd.GetArray("GlobalIds"))
    assert pd.GetGlobalIds() is not None  # marked as VTK's global point ids
    assert sorted(cell_ids.tolist()) == list(range(m.num_tets))
    # Every field, value for value, through the ids.
    np.testing.assert_array_equal(vtk_to_numpy(cd.GetArray("cellv")), m.fields["cellv"][cell_ids])
    np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("density")),
                                  m.fields["density"][point_ids])
    np.testing.assert_array_equal(vtk_to_numpy(g.GetPoints().GetData()), m.points[point_ids])
    # Every cell is a tet with the grid's corners.
    conn = vtk_to_numpy(g.GetCells().GetConnectivityArray()).reshape(-1, 4)
    types = vtk_to_numpy(g.GetCellTypesArray())
    assert (types == 10).all()
    np.testing.assert_array_equal(point_ids[conn], m.tets[cell_ids])
