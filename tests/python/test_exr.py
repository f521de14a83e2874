"""write_exr / read_exr: exact float round trips, attributes, channels, atomicity, errors."""

import numpy as np
import pytest

import tetcast


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(3)
    img = rng.random((7, 11, 4), dtype=np.float32)
    z = rng.random((7, 11), dtype=np.float32)
    path = tmp_path / "a.exr"
    tetcast.write_exr(path, img, attributes={"note": "hello", "n": 3}, channels={"Z": z})
    back, attrs, channels = tetcast.read_exr(path)
    assert back.dtype == np.float32 and back.shape == (7, 11, 4)
    assert np.array_equal(back, img)
    assert np.array_equal(channels["Z"], z)
    assert attrs["note"] == "hello" and attrs["n"] == "3"
    assert tetcast.is_complete_exr(path)


def test_float64_input_is_converted(tmp_path):
    img = np.zeros((2, 3, 4))
    img[1, 2] = [0.25, 0.5, 0.75, 1.0]
    tetcast.write_exr(str(tmp_path / "b.exr"), img)
    back, _, channels = tetcast.read_exr(tmp_path / "b.exr")
    assert channels == {}
    assert back[1, 2].tolist() == [0.25, 0.5, 0.75, 1.0] and back[0].max() == 0


def test_bad_input_is_an_error_and_leaves_no_file(tmp_path):
    with pytest.raises(tetcast.ValueError, match=r"shape \(H, W, 4\)"):
        tetcast.write_exr(tmp_path / "c.exr", np.zeros((4, 4, 3)))
    with pytest.raises(tetcast.ValueError, match="'Z' must be an"):
        tetcast.write_exr(tmp_path / "c.exr", np.zeros((4, 4, 4)), channels={"Z": np.zeros((3, 4))})
    with pytest.raises(tetcast.ValueError, match="'A' is not a valid"):
        tetcast.write_exr(tmp_path / "c.exr", np.zeros((4, 4, 4)), channels={"A": np.zeros((4, 4))})
    assert not (tmp_path / "c.exr").exists()
    with pytest.raises(tetcast.IoError):
        tetcast.write_exr(tmp_path / "missing_dir" / "c.exr", np.zeros((4, 4, 4)))
    assert list(tmp_path.iterdir()) == []


def test_truncated_and_missing_files(tmp_path):
    path = tmp_path / "t.exr"
    tetcast.write_exr(path, np.ones((64, 64, 4), dtype=np.float32) * 0.5)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    assert not tetcast.is_complete_exr(path)
    with pytest.raises(tetcast.IoError, match="t.exr"):
        tetcast.read_exr(path)
    with pytest.raises(OSError, match="none.exr"):
        tetcast.read_exr(tmp_path / "none.exr")
    assert not tetcast.is_complete_exr(tmp_path / "none.exr")


def test_png_preview(tmp_path):
    img = np.zeros((5, 6, 4), dtype=np.float32)
    img[..., 0] = img[..., 3] = 1
    tetcast.write_png_preview(tmp_path / "p.png", img, exposure=2.0)
    assert (tmp_path / "p.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
