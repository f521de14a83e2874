#!/usr/bin/python3
"""The image of a curvilinear hex grid (Blunt-Fin-like, written by VTK as .vts) read by tetcast,
against the image of the same grid tetrahedralized by VTK's vtkDataSetTriangleFilter. The two
choose other diagonals, so they interpolate a little differently: this prints by how much.

Usage (from the build tree): PYTHONPATH=python /usr/bin/python3 \
    ../bench/hex_read/compare_vtk_triangle_filter.py [size=256] [scratch=/tmp]
"""
import os
import sys

import numpy as np
import vtk
from vtk.util import numpy_support as ns

import tetcast

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "tests", "python"))
from test_vtk_corpus import curvilinear_grid, scene_for, write_xml  # noqa: E402

size = int(sys.argv[1]) if len(sys.argv) > 1 else 256
tmp = sys.argv[2] if len(sys.argv) > 2 else "/tmp"
g = curvilinear_grid(48, 32, 24)
w = vtk.vtkXMLStructuredGridWriter()
w.SetInputData(g)
w.SetFileName(os.path.join(tmp, "fin.vts"))
assert w.Write() == 1
tf = vtk.vtkDataSetTriangleFilter()
tf.SetInputData(g)
tf.Update()
write_xml(tf.GetOutput(), os.path.join(tmp, "fin_vtk_tets.vtu"), "appended", True)
ours = tetcast.TetMesh.load(os.path.join(tmp, "fin.vts"))
theirs = tetcast.TetMesh.load(os.path.join(tmp, "fin_vtk_tets.vtu"))
print(f"grid {g.GetDimensions()}: {g.GetNumberOfCells()} hexes; tetcast {len(ours.tets)} tets "
      f"({ours.read_report['steiner_points']} Steiner points), VTK {len(theirs.tets)} tets")
for field in ["density", "momentum"]:
    lo, hi = (0.0, 1.0) if field == "density" else (0.0, 4.0)
    scene = scene_for(ours.bounds, field, size, lo, hi)
    a, sa = tetcast.render(scene, mesh=ours)
    b, sb = tetcast.render(scene, mesh=theirs)
    ca, cb = a[..., 3] > 1e-4, b[..., 3] > 1e-4
    iou = np.sum(ca & cb) / max(1, np.sum(ca | cb))
    d = np.abs(a - b)
    print(f"{field:9s} {size}^2: lost rays {sa['lost_rays']} / {sb['lost_rays']}, covered IoU "
          f"{iou:.4f}; |alpha diff| max {d[..., 3].max():.2e} mean {d[..., 3][ca].mean():.2e}; "
          f"|RGB diff| max {d[..., :3].max():.2e} mean {d[..., :3][ca].mean():.2e} "
          f"(alpha mean {a[..., 3][ca].mean():.3f})")
