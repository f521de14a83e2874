#!/usr/bin/python3
"""Writes the small VTK files of tests/data/io with real VTK (Debian's python3-vtk9) and
expected.json, the values the tests compare against.

Run from anywhere: /usr/bin/python3 tests/data/io/make_vtk_files.py
Needs `apt-get install -y python3-vtk9` (not part of scripts/setup.sh: only to regenerate).
"""
import json
import os

import numpy as np
import vtk
from vtk.util import numpy_support as ns

HERE = os.path.dirname(os.path.abspath(__file__))
N = 3  # cubes per side: 64 points, 162 tets


def box_grid(float32_points, int32_ids):
    """A Kuhn-split box grid with fields of several types."""
    idx = lambda i, j, k: (k * (N + 1) + j) * (N + 1) + i
    pts = np.array([(0.1 * i + 1.0 / 3.0, 0.2 * j - 0.7, 0.05 * k * k)
                    for k in range(N + 1) for j in range(N + 1) for i in range(N + 1)], dtype=np.float64)
    paths = [(0, 1, 3, 7), (0, 1, 5, 7), (0, 2, 3, 7), (0, 2, 6, 7), (0, 4, 5, 7), (0, 4, 6, 7)]
    tets = []
    for k in range(N):
        for j in range(N):
            for i in range(N):
                c = [idx(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1)) for b in range(8)]
                tets += [[c[p] for p in path] for path in paths]
    tets = np.array(tets, dtype=np.int64)
    grid = vtk.vtkUnstructuredGrid()
    points = vtk.vtkPoints()
    points.SetData(ns.numpy_to_vtk(pts.astype(np.float32 if float32_points else np.float64), deep=1))
    grid.SetPoints(points)
    cells = vtk.vtkCellArray()
    offsets = np.arange(0, 4 * len(tets) + 1, 4, dtype=np.int64)
    cells.SetData(ns.numpy_to_vtkIdTypeArray(offsets, deep=1), ns.numpy_to_vtkIdTypeArray(tets.ravel(), deep=1))
    if int32_ids:
        cells.ConvertTo32BitStorage()
    grid.SetCells(vtk.VTK_TETRA, cells)
    fields = {
        "temperature": (np.sin(pts[:, 0] * 3.0) + pts[:, 1] * pts[:, 2] / 7.0, "point"),
        "pressure32": (np.float32(pts[:, 2] * 1.1 - 0.3).astype(np.float32), "point"),
        "label": (np.arange(len(pts), dtype=np.int32) * 3 - 50, "point"),
        "density": (np.cos(np.arange(len(tets)) * 0.37) * 1e3, "cell"),
        "region": (np.arange(len(tets), dtype=np.uint8) % 5, "cell"),
    }
    for name, (values, assoc) in fields.items():
        arr = ns.numpy_to_vtk(values, deep=1)
        arr.SetName(name)
        (grid.GetPointData() if assoc == "point" else grid.GetCellData()).AddArray(arr)
    vec = ns.numpy_to_vtk(pts.copy(), deep=1)  # 3 components: read as a vector field
    vec.SetName("velocity")
    grid.GetPointData().AddArray(vec)
    used = pts.astype(np.float32).astype(np.float64) if float32_points else pts
    expected = {
        "points": used.ravel().tolist(),
        "tets": tets.ravel().tolist(),
        "fields": {name: {"association": assoc, "values": np.asarray(values, dtype=np.float64).tolist()}
                   for name, (values, assoc) in fields.items()},
    }
    return grid, expected


def write_vtu(grid, name, mode, compress, header64, encode_appended=False):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetInputData(grid)
    w.SetFileName(os.path.join(HERE, name))
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    w.SetEncodeAppendedData(1 if encode_appended else 0)
    if compress:
        w.SetCompressorTypeToZLib()
        w.SetBlockSize(1024)  # several blocks even for a tiny file
    else:
        w.SetCompressorTypeToNone()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    assert w.Write() == 1


def main():
    files = {}
    g64, e64 = box_grid(False, False)
    g32, e32 = box_grid(True, True)
    datasets = {"f64_i64": e64, "f32_i32": e32}
    vtu = [
        ("vtk_ascii.vtu", g64, "f64_i64", "ascii", False, False, False),
        ("vtk_binary_u32.vtu", g64, "f64_i64", "binary", False, False, False),
        ("vtk_binary_zlib_u64.vtu", g64, "f64_i64", "binary", True, True, False),
        ("vtk_appended_raw_u64.vtu", g64, "f64_i64", "appended", False, True, False),
        ("vtk_appended_raw_zlib_u32.vtu", g64, "f64_i64", "appended", True, False, False),
        ("vtk_appended_base64_u64.vtu", g64, "f64_i64", "appended", False, True, True),
        ("vtk_appended_base64_zlib_u32.vtu", g64, "f64_i64", "appended", True, False, True),
        ("vtk_f32_i32_appended_raw.vtu", g32, "f32_i32", "appended", False, False, False),
        ("vtk_f32_i32_binary_zlib.vtu", g32, "f32_i32", "binary", True, True, False),
        ("vtk_f32_i32_ascii.vtu", g32, "f32_i32", "ascii", False, True, False),
    ]
    for name, g, e, mode, comp, h64, enc in vtu:
        write_vtu(g, name, mode, comp, h64, enc)
        files[name] = {"dataset": e, "tolerance": 0.0}
    for name, binary, g, e in [("vtk_legacy_binary.vtk", True, g64, "f64_i64"),
                               ("vtk_legacy_ascii.vtk", False, g32, "f32_i32")]:
        w = vtk.vtkUnstructuredGridWriter()
        w.SetInputData(g)
        w.SetFileName(os.path.join(HERE, name))
        w.SetFileTypeToBinary() if binary else w.SetFileTypeToASCII()
        assert w.Write() == 1
        # VTK's legacy ASCII writer prints 6 significant digits.
        files[name] = {"dataset": e, "tolerance": 0.0 if binary else 1e-5}
    w = vtk.vtkUnstructuredGridWriter()  # the classic CELLS layout of VTK < 9
    w.SetInputData(g64)
    w.SetFileName(os.path.join(HERE, "vtk_legacy42_binary.vtk"))
    w.SetFileVersion(42)
    w.SetFileTypeToBinary()
    assert w.Write() == 1
    files["vtk_legacy42_binary.vtk"] = {"dataset": "f64_i64", "tolerance": 0.0}

    # A grid with one hexahedron among tets: readers split it into tets.
    hexgrid = vtk.vtkUnstructuredGrid()
    pts = vtk.vtkPoints()
    for p in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (2, 0, 0)]:
        pts.InsertNextPoint(p)
    hexgrid.SetPoints(pts)
    hexgrid.InsertNextCell(vtk.VTK_TETRA, 4, [1, 8, 2, 5])
    hexgrid.InsertNextCell(vtk.VTK_HEXAHEDRON, 8, [0, 1, 2, 3, 4, 5, 6, 7])
    write_vtu(hexgrid, "vtk_hexahedron.vtu", "appended", False, True)
    w = vtk.vtkUnstructuredGridWriter()
    w.SetInputData(hexgrid)
    w.SetFileName(os.path.join(HERE, "vtk_hexahedron.vtk"))
    assert w.Write() == 1

    with open(os.path.join(HERE, "expected.json"), "w") as f:
        json.dump({"vtk_version": vtk.vtkVersion.GetVTKVersion(), "datasets": datasets, "files": files}, f,
                  indent=None)
        f.write("\n")


if __name__ == "__main__":
    main()
