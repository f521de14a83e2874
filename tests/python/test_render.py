"""tetcast.render and tetcast.Renderer: known properties of a generated box, equality with the
`tetcast render` tool, thread independence, scenes as dicts and files, errors."""

import numpy as np
import pytest

import tetcast
from conftest import box_mesh, box_scene, run_tool, write_scene


def centre_ray_reference():
    """R and A of the ray along the z axis through [-1, 1]^3 with v = 0.5 + 0.25 z, TF
    c = (v, 0.6 v, 0.2 v), sigma = 4 v, by quadrature of the render model's integral
    (docs/render-model.md section 4)."""
    s = np.linspace(0.0, 2.0, 200001)         # distance into the box from z = 1
    v = 0.5 + 0.25 * (1.0 - s)
    sigma = 4.0 * v
    tau = np.concatenate([[0.0], np.cumsum(0.5 * (sigma[1:] + sigma[:-1]) * np.diff(s))])
    integrand = v * sigma * np.exp(-tau)
    red = np.trapz(integrand, s)
    return red, 1.0 - np.exp(-tau[-1])


def test_image_properties(box):
    img, stats = tetcast.render(box_scene(), mesh=box)
    assert img.shape == (33, 33, 4) and img.dtype == np.float32
    assert img.flags.c_contiguous
    alpha = img[..., 3]
    assert alpha.min() >= 0.0 and alpha.max() <= 1.0
    # Colour is premultiplied and the TF's colour is at most 1 in each channel.
    assert np.all(img[..., :3] <= alpha[..., None] + 1e-6)
    # The corners' rays miss the box; the centre's crosses it.
    assert np.all(img[0, 0] == 0) and np.all(img[-1, -1] == 0)
    red, a = centre_ray_reference()
    assert alpha[16, 16] == pytest.approx(1.0 - np.exp(-4.0), abs=1e-5)
    assert a == pytest.approx(1.0 - np.exp(-4.0), abs=1e-9)
    assert img[16, 16, 0] == pytest.approx(red, rel=1e-5)
    assert img[16, 16, 1] == pytest.approx(0.6 * red, rel=1e-5)
    # The statistics keys of docs/render-model.md section 6.
    for key in ["rays", "crossings", "lost_rays", "nan_pixels", "threads", "method",
                "setup_seconds", "cast_seconds", "vdfi_bytes", "vdfi_bytes_full",
                "peak_rss_bytes"]:
        assert key in stats, key
    assert stats["rays"] == 33 * 33
    assert stats["lost_rays"] == 0 and stats["nan_pixels"] == 0
    assert stats["crossings"] > stats["rays"] // 2
    assert stats["frame"] == 1 and stats["channels"] == {}


def test_symmetric_scene_gives_symmetric_image(box):
    img, _ = tetcast.render(box_scene(width=32, height=24), mesh=box)
    # Mirror planes x = 0 and y = 0 of box, field and camera: left-right and (the field being
    # independent of y) top-bottom symmetric, up to the rounding of different tet splits.
    np.testing.assert_allclose(img, img[:, ::-1], rtol=0, atol=2e-6)
    np.testing.assert_allclose(img, img[::-1, :], rtol=0, atol=2e-6)
    assert img[..., 3].max() > 0.9


def test_same_image_as_the_tool_bit_for_bit(tmp_path, box):
    box.save(tmp_path / "box.vtu")
    scene = box_scene(width=40, height=30, method="group", threads=2)
    path = write_scene(tmp_path / "scene.json", scene)
    run_tool("render", path, "-o", tmp_path / "tool.exr", "--quiet")
    tool, attrs, _ = tetcast.read_exr(tmp_path / "tool.exr")
    assert attrs["tetcast:field"] == "density"
    from_file, _ = tetcast.render(path)
    from_memory, _ = tetcast.render(scene, mesh=box)
    assert np.array_equal(from_file, tool)
    assert np.array_equal(from_memory, tool)
    assert tool[..., 3].max() > 0.5


def test_output_is_the_exr_the_tool_writes(tmp_path, box):
    box.save(tmp_path / "box.vtu")
    scene = box_scene(width=40, height=30, aov_depth=True)
    path = write_scene(tmp_path / "scene.json", scene)
    run_tool("render", path, "-o", tmp_path / "tool.exr", "--quiet")
    tool, tool_attrs, tool_channels = tetcast.read_exr(tmp_path / "tool.exr")
    img, stats = tetcast.render(path, output=tmp_path / "py.exr")
    img2, _ = tetcast.Renderer(box).render(scene, output=str(tmp_path / "py2.exr"))
    for name, want in [("py.exr", img), ("py2.exr", img2)]:
        got, attrs, channels = tetcast.read_exr(tmp_path / name)
        assert np.array_equal(got, want) and np.array_equal(got, tool)
        assert set(channels) == set(tool_channels) == {"Z"}
        assert np.array_equal(channels["Z"], tool_channels["Z"])
        # One function writes both headers; only the time differs.
        assert set(attrs) == set(tool_attrs)
        for key in tool_attrs:
            if key != "tetcast:renderSeconds":
                assert attrs[key] == tool_attrs[key], key
    assert attrs["tetcast:method"] == stats["method"] == "lanes"
    assert attrs["tetcast:isa"] == stats["isa"]
    assert attrs["tetcast:camera"].startswith("eye ")


@pytest.mark.parametrize("method", ["bunyk", "vf", "index", "group", "lanes"])
def test_threads_and_methods_agree(box, method):
    one, _ = tetcast.render(box_scene(method=method, threads=1), mesh=box)
    two, stats = tetcast.render(box_scene(method=method, threads=2), mesh=box)
    assert stats["method"] == method and stats["threads"] == 2
    assert np.array_equal(one, two)


def test_renderer_reuses_one_mesh_and_ignores_later_edits(box):
    r = tetcast.Renderer(box)
    scene = box_scene()
    del scene["mesh"]
    a, _ = r.render(scene)
    box.fields["density"][:] = 0.0        # the renderer holds its own copy
    b, _ = r.render(scene)
    assert np.array_equal(a, b)
    c, _ = tetcast.render(scene, mesh=box)
    assert c[..., 3].max() == 0.0
    assert r.memory_bytes > r.mesh.memory_bytes


def test_sequence_frames_and_aov_channels(box):
    scene = box_scene(aov_depth=True)
    del scene["camera"]
    scene["frames"] = {"orbit": {"center": [0, 0, 0], "radius": 5, "count": 4,
                                 "up": [0, 0, 1], "elevation_deg": 0, "fov_y": 30}}
    scene["first_frame"] = 10
    assert tetcast.frame_count(scene) == 4
    first, s1 = tetcast.render(scene, mesh=box)
    third, s3 = tetcast.render(scene, mesh=box, frame=12)
    assert s1["frame"] == 10 and s3["frame"] == 12
    # Frames 10 and 12 look from opposite sides along x: the field depends only on z, so the
    # images are mirror images of each other.
    np.testing.assert_allclose(first, third[:, ::-1], atol=2e-6)
    z = s1["channels"]["Z"]
    assert z.shape == (33, 33) and z.dtype == np.float32
    assert np.isfinite(z[16, 16]) and 4.0 <= z[16, 16] <= 6.0
    with pytest.raises(tetcast.ValueError, match="frame 14: the scene has frames 10-13"):
        tetcast.render(scene, mesh=box, frame=14)
    assert tetcast.apply_frame_pattern("out.####.exr", 12) == "out.0012.exr"


def test_scene_dict_relative_mesh_and_numpy_values(tmp_path, box, monkeypatch):
    box.save(tmp_path / "box.vtu")
    scene = box_scene()
    scene["camera"]["eye"] = np.array([0.0, 0.0, 5.0])
    scene["image"]["width"] = np.int64(33)
    a, _ = tetcast.render(scene, base_dir=tmp_path)
    monkeypatch.chdir(tmp_path)
    b, _ = tetcast.render(scene)
    assert np.array_equal(a, b) and a[..., 3].max() > 0.5


def test_scene_errors_carry_the_library_message(tmp_path, box):
    scene = box_scene()
    del scene["field"]
    with pytest.raises(tetcast.ValueError, match="missing key 'field'"):
        tetcast.render(scene, mesh=box)
    scene = box_scene()
    scene["colour"] = 1
    with pytest.raises(ValueError, match="unknown key 'colour'"):
        tetcast.render(scene, mesh=box)
    scene = box_scene()
    scene["field"] = "nope"
    with pytest.raises(tetcast.ValueError, match="nope"):
        tetcast.render(scene, mesh=box)
    scene = box_scene()
    scene["termination"] = float("nan")
    with pytest.raises(ValueError):
        tetcast.render(scene, mesh=box)
    with pytest.raises(tetcast.IoError, match="missing.vtu"):
        tetcast.render(box_scene(mesh="missing.vtu"), base_dir=tmp_path)
    with pytest.raises(OSError, match="nope.json"):
        tetcast.render(tmp_path / "nope.json")
    bad = tetcast.TetMesh(np.eye(4, 3), np.array([[0, 1, 2, 7]]), {"density": np.zeros(4)})
    with pytest.raises(tetcast.ValueError, match="out of range"):
        tetcast.render(box_scene(), mesh=bad)


def test_scene_without_a_mesh_says_so(box):
    scene = box_scene()
    del scene["mesh"]
    with pytest.raises(tetcast.ValueError, match='the scene has no "mesh"'):
        tetcast.render(scene)
    # Rendering with a mesh leaves the caller's dict as it was.
    tetcast.render(scene, mesh=box)
    assert "mesh" not in scene
    with pytest.raises(tetcast.ValueError, match='the scene has no "mesh"'):
        tetcast.render(scene)


def test_field_added_after_the_renderer_was_built_is_named(box):
    r = tetcast.Renderer(box)
    box.add_field("later", box.fields["density"] * 2)
    scene = box_scene()
    scene["field"] = "later"
    with pytest.raises(tetcast.ValueError, match="added to the mesh after this Renderer was built"):
        r.render(scene)
    scene["field"] = "missing"
    with pytest.raises(tetcast.ValueError, match="'missing' is not in the mesh"):
        r.render(scene)
    # A new Renderer sees it.
    img, _ = tetcast.Renderer(box).render(dict(scene, field="later"))
    assert img[..., 3].max() > 0


def test_vector_field_magnitude_and_components(box, tmp_path):
    p = box.points
    box.add_field("velocity", np.column_stack([p[:, 2] * 0.5 + 0.5, 0 * p[:, 0], 0 * p[:, 0]]))
    assert box.fields["velocity"].shape == (len(p), 3)
    scene = box_scene()
    box.add_field("vx", p[:, 2] * 0.5 + 0.5)
    ref, _ = tetcast.render(dict(scene, field="vx"), mesh=box)
    for name in ["velocity", "velocity:magnitude", "velocity:x", "velocity:0"]:
        img, st = tetcast.render(dict(scene, field=name), mesh=box)
        assert st["lost_rays"] == 0
        # |v| = v_x = 0.5 + 0.5 z >= 0: the image of the scalar with those values.
        assert np.array_equal(img, ref)
    with pytest.raises(tetcast.ValueError, match="component 3 of 'velocity'"):
        tetcast.render(dict(scene, field="velocity:3"), mesh=box)
    # Saved and loaded, the vector keeps its components.
    box.save(tmp_path / "v.vtu")
    back = tetcast.TetMesh.load(tmp_path / "v.vtu")
    np.testing.assert_array_equal(back.fields["velocity"], box.fields["velocity"])


def test_tool_renders_a_vector_component_as_python_does(tmp_path, box):
    p = box.points
    box.add_field("velocity", np.column_stack([0 * p[:, 0], p[:, 2] * 0.25 + 0.5, p[:, 0]]))
    box.save(tmp_path / "box.vtu")
    scene = box_scene(mesh="box.vtu")
    scene["field"] = "velocity:y"
    path = write_scene(tmp_path / "scene.json", scene)
    run_tool("render", path, "-o", tmp_path / "out.exr", "--quiet")
    tool, attrs, _ = tetcast.read_exr(tmp_path / "out.exr")
    assert attrs["tetcast:field"] == "velocity:y"
    from_python, _ = tetcast.render(path)
    assert np.array_equal(tool, from_python) and tool[..., 3].max() > 0
