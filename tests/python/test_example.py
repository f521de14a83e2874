"""examples/python/turntable.py runs end to end (few frames, tiny images)."""

import os
import subprocess
import sys

import numpy as np

import tetcast
from conftest import SOURCE_DIR

SCRIPT = os.path.join(SOURCE_DIR, "examples", "python", "turntable.py")


def test_turntable_example(tmp_path):
    out = tmp_path / "tt"
    proc = subprocess.run([sys.executable, SCRIPT, "--out-dir", str(out), "--count", "4",
                           "--size", "24", "--voxel-size", "0.12", "--tolerance", "0.05"],
                          capture_output=True, text=True, timeout=170)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    frames = sorted(p.name for p in out.glob("torus.*.exr"))
    assert frames == [f"torus.000{k}.exr" for k in range(1, 5)]
    assert (out / "turntable.json").is_file() and (out / "torus.vtu").is_file()
    if tetcast.HAVE_VDB2TET:
        assert (out / "torus.vdb").is_file()
    images = [tetcast.read_exr(out / f)[0] for f in frames]
    for img in images:
        assert img.shape == (24, 24, 4) and 0.2 < img[..., 3].max() <= 1.0
    # The orbit turns about y: frame 1 sees the torus (axis z) edge-on from +x, frame 2 face-on
    # from +z, covering much more of the image.
    coverage = [float((img[..., 3] > 0.05).mean()) for img in images]
    assert coverage[1] > coverage[0] + 0.1, coverage
