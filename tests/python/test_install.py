"""The module imports and works from an install tree (cmake --install --component python)."""

import os
import subprocess
import sys

import pytest

SCRIPT = """
import numpy as np, tetcast
m = tetcast.TetMesh.box_grid(2, 2, 2, lo=(-1, -1, -1), hi=(1, 1, 1))
m.add_field("d", np.full(m.num_points, 0.5))
img, stats = tetcast.render({"field": "d", "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
                             "image": {"width": 9, "height": 9},
                             "transfer_function": {"points": [[0, 1, 1, 1, 1]]}}, mesh=m)
assert img[4, 4, 3] > 0.8, img[4, 4]
print(tetcast.__file__)
"""


def test_import_from_install_tree(tmp_path):
    build = os.environ.get("TETCAST_BUILD_DIR")
    cmake = os.environ.get("TETCAST_CMAKE")
    if not build or not cmake:
        pytest.skip("TETCAST_BUILD_DIR / TETCAST_CMAKE not set (run through ctest)")
    prefix = tmp_path / "prefix"
    subprocess.run([cmake, "--install", build, "--prefix", str(prefix), "--component", "python"],
                   check=True, capture_output=True, timeout=120)
    site = prefix / os.environ["TETCAST_PYTHON_INSTALL_DIR"]
    assert (site / "tetcast" / "__init__.py").is_file()
    env = dict(os.environ, PYTHONPATH=str(site))
    proc = subprocess.run([sys.executable, "-c", SCRIPT], env=env, cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().startswith(str(site))
