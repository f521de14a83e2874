"""TetMesh: numpy round trips without copies, fields, load/save, validate, info, errors."""

import gc

import numpy as np
import pytest

import tetcast
from conftest import assert_same_mesh, box_mesh


def test_numpy_round_trip_and_views_share_memory():
    rng = np.random.default_rng(1)
    src = tetcast.TetMesh.box_grid(2, 3, 1)
    points = src.points.copy() + rng.normal(scale=1e-3, size=src.points.shape)
    tets = src.tets.astype(np.int64)
    values = rng.random(len(points))
    cells = rng.random(len(tets))
    m = tetcast.TetMesh(points, tets, {"v": values, "c": cells})

    assert m.num_points == len(points) and m.num_tets == len(tets)
    assert m.points.dtype == np.float64 and m.points.shape == points.shape
    assert m.tets.dtype == np.int32 and m.tets.shape == tets.shape
    np.testing.assert_array_equal(m.points, points)
    np.testing.assert_array_equal(m.tets, tets)
    np.testing.assert_array_equal(m.fields["v"], values)
    np.testing.assert_array_equal(m.fields["c"], cells)
    assert m.field_associations == {"v": "point", "c": "cell"}

    # The constructor copies; the properties are views of the mesh's storage.
    assert not np.shares_memory(m.points, points)
    p1, p2 = m.points, m.points
    assert np.shares_memory(p1, p2)
    assert np.shares_memory(m.tets, m.tets)
    assert np.shares_memory(m.fields["v"], m.fields["v"])
    assert p1.base is not None
    p1[0, 0] = 42.0
    assert m.points[0, 0] == 42.0
    m.fields["c"][3] = -7.0
    assert m.fields["c"][3] == -7.0


def test_views_keep_the_mesh_alive():
    m = box_mesh(3)
    expected = m.points.copy()
    field = m.fields["density"]
    pts = m.points
    del m
    gc.collect()
    np.testing.assert_array_equal(pts, expected)
    np.testing.assert_array_equal(field, 0.5 + 0.25 * expected[:, 2])


def test_replaced_and_removed_fields_leave_old_views_intact():
    m = box_mesh(2)
    old = m.fields["density"]
    before = old.copy()
    # Same length: written in place, the old view sees the new values.
    m.add_field("density", np.full(m.num_points, 3.0))
    assert np.all(old == 3.0)
    # Other length (a cell field): a new buffer; the old view still reads the old one.
    m.add_field("density", np.arange(m.num_tets, dtype=float), association="cell")
    assert m.field_associations["density"] == "cell"
    assert np.all(old == 3.0)
    kept = m.fields["density"]
    m.remove_field("density")
    assert "density" not in m.fields
    np.testing.assert_array_equal(kept, np.arange(m.num_tets))
    assert before.shape == (m.num_points,)


def test_field_association_inference_and_errors():
    m = tetcast.TetMesh(np.zeros((6, 3)), np.zeros((6, 4), dtype=np.int32))
    with pytest.raises(tetcast.ValueError, match="fit both"):
        m.add_field("a", np.zeros(6))
    m.add_field("a", (np.zeros(6), "cell"))
    assert m.field_associations["a"] == "cell"
    with pytest.raises(tetcast.ValueError, match=r"field 'b': 5 values, expected 6"):
        m.add_field("b", np.zeros(5))
    with pytest.raises(tetcast.ValueError, match="association 'edge'"):
        m.add_field("c", np.zeros(6), association="edge")


def test_bad_arrays_are_errors():
    with pytest.raises(tetcast.ValueError, match=r"points: expected shape \(N, 3\)"):
        tetcast.TetMesh(np.zeros((4, 2)), np.zeros((1, 4), dtype=int))
    with pytest.raises(tetcast.ValueError, match="integer array"):
        tetcast.TetMesh(np.zeros((4, 3)), np.zeros((1, 4)))
    with pytest.raises(tetcast.ValueError, match="32-bit"):
        tetcast.TetMesh(np.zeros((4, 3)), np.array([[0, 1, 2, 2**40]]))
    # Library errors are Python exceptions of the right kind, with the library's message.
    m = tetcast.TetMesh(np.eye(4, 3), np.array([[0, 1, 2, 9]]))
    with pytest.raises(ValueError, match=r"tet 0 has vertex 9 out of range \[0, 4\)") as e:
        m.validate(name="bad.vtu")
    assert isinstance(e.value, tetcast.Error) and "bad.vtu" in str(e.value)


def test_validate_fixes_inverted_tets():
    m = tetcast.TetMesh.box_grid(1, 1, 1)
    tets = m.tets
    tets[0, [0, 1]] = tets[0, [1, 0]]
    report = m.validate()
    assert report["inverted_fixed"] == 1
    assert m.validate()["inverted_fixed"] == 0


@pytest.mark.parametrize("name,kw", [
    ("m.vtu", {}), ("m_ascii.vtu", {"encoding": "ascii"}), ("m_bin.vtu", {"encoding": "binary",
                                                                         "compress": False}),
    ("m.vtk", {}), ("m.node", {}),
])
def test_save_load_round_trip(tmp_path, name, kw):
    m = box_mesh(3)
    rng = np.random.default_rng(2)
    m.add_field("cellv", rng.random(m.num_tets))
    m.points[:] += rng.normal(scale=1e-3, size=m.points.shape)
    path = tmp_path / name
    m.save(path, **kw)
    back = tetcast.load(str(path))
    assert_same_mesh(back, m)


def test_load_errors_are_io_errors(tmp_path):
    missing = tmp_path / "missing.vtu"
    with pytest.raises(tetcast.IoError) as e:
        tetcast.TetMesh.load(missing)
    assert isinstance(e.value, OSError) and str(missing) in str(e.value)
    bad = tmp_path / "bad.vtu"
    bad.write_text("<VTKFile type='UnstructuredGrid'>")
    with pytest.raises(OSError, match="bad.vtu"):
        tetcast.load(bad)
    with pytest.raises(tetcast.IoError):
        box_mesh(1).save(tmp_path / "no_dir" / "m.vtu")
    assert not (tmp_path / "no_dir").exists()


def test_info_matches_the_grid():
    n = 3
    info = box_mesh(n).info()
    assert info["vertices"] == (n + 1) ** 3
    assert info["tets"] == 6 * n ** 3
    assert info["boundary_faces"] == 6 * 2 * n * n
    assert info["components"] == 1
    assert info["total_volume"] == pytest.approx(8.0, rel=1e-12)
    assert info["inverted_tets"] == 0
    assert info["bounds"] == ((-1, -1, -1), (1, 1, 1))
    (f,) = info["fields"]
    assert f["name"] == "density" and f["association"] == "point"
    assert f["min"] == pytest.approx(0.25) and f["max"] == pytest.approx(0.75)


def test_copy_and_repr():
    m = box_mesh(1)
    c = m.copy()
    c.points[0, 0] = 99
    assert m.points[0, 0] != 99
    assert "8 points, 6 tets" in repr(m) and "'density' (point)" in repr(m)
    assert m.conversion_report is None
