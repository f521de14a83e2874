"""Shared helpers of the Python module's tests: generated meshes, scenes and the tool."""

import json
import os
import subprocess

import numpy as np
import pytest

import tetcast

TOOL = os.environ.get("TETCAST_TOOL", "")
SOURCE_DIR = os.environ.get(
    "TETCAST_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))

# The box grid's field: linear, so every tet split reproduces it exactly and mirrored rays see
# the same values (the image is mirror symmetric up to rounding).
def linear_field(points):
    return 0.5 + 0.25 * points[:, 2]


def box_mesh(n=4, field="density"):
    """[-1, 1]^3 as an n^3 Kuhn grid with the point field 0.5 + 0.25 z."""
    m = tetcast.TetMesh.box_grid(n, n, n, lo=(-1, -1, -1), hi=(1, 1, 1))
    m.add_field(field, linear_field(m.points))
    return m


def box_scene(mesh="box.vtu", width=33, height=33, **render):
    """A camera on +z looking at the box along -z; with an odd size the centre pixel's ray is
    the z axis."""
    scene = {
        "mesh": mesh,
        "field": "density",
        "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y": 30.0},
        "image": {"width": width, "height": height},
        "transfer_function": {"points": [[0.0, 0, 0, 0, 0.0], [1.0, 1.0, 0.6, 0.2, 4.0]]},
    }
    if render:
        scene["render"] = render
    return scene


def assert_same_mesh(back, m):
    """`back` (a mesh read back) holds m's points, tets and fields, bit for bit."""
    np.testing.assert_array_equal(back.points, m.points)
    np.testing.assert_array_equal(back.tets, m.tets)
    assert back.field_associations == m.field_associations
    for k in m.fields:
        np.testing.assert_array_equal(back.fields[k], m.fields[k])


def write_scene(path, scene):
    with open(path, "w") as f:
        json.dump(scene, f)
    return str(path)


def run_tool(*args, check=True):
    """Runs the `tetcast` tool; returns the CompletedProcess."""
    if not TOOL:
        pytest.skip("TETCAST_TOOL not set (the tool is not built)")
    proc = subprocess.run([TOOL, *map(str, args)], capture_output=True, text=True, timeout=120)
    if check and proc.returncode != 0:
        raise AssertionError(f"tetcast {' '.join(map(str, args))} failed ({proc.returncode}):\n"
                             f"{proc.stdout}{proc.stderr}")
    return proc


@pytest.fixture
def box():
    return box_mesh()
