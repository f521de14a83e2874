"""tetcast: volume rendering of tetrahedral grids.

The compiled extension (``tetcast.tetcast``) holds everything; this package re-exports it and
adds the Python-side helpers:

* ``TetMesh``: a tet grid whose ``points``, ``tets`` and ``fields`` are numpy views.
* ``render(scene, mesh=None)``: renders a scene (dict in the scene-file schema, or a path) to
  an (H, W, 4) float32 image and a statistics dict; ``Renderer`` renders one mesh many times.
* ``write_exr``, ``read_exr``: float OpenEXR images.
* ``mesh2tet``, ``vdb2tet``: surfaces and OpenVDB volumes to tet grids (when built).
* ``orbit_scene``: a scene dict for a turntable around a mesh.

Errors of the library are ``tetcast.Error`` subclasses: ``IoError`` (an ``OSError``),
``ValueError`` (a ``ValueError``), ``ConversionError``.
"""

import os as _os
import tempfile as _tempfile

from . import tetcast as _ext
from .tetcast import *  # noqa: F401,F403  (the documented API)
from .tetcast import (  # noqa: F401  (names that `import *` leaves out)
    __version__,
    HAVE_MESH2TET,
    HAVE_VDB2TET,
)

load = TetMesh.load  # noqa: F405


def _unavailable(name, what):
    def stub(*args, **kwargs):
        raise RuntimeError(f"tetcast.{name}: this tetcast was built without {what}")

    stub.__name__ = name
    stub.__doc__ = f"Unavailable: this tetcast was built without {what}."
    return stub


if not HAVE_MESH2TET:
    mesh2tet = _unavailable("mesh2tet", "the surface importer and TetGen bridge")

if HAVE_VDB2TET:

    def vdb2tet(vdb, out=None, *, grid="", sample=None, iso=None, cutoff=None, tolerance="1%",
                max_tets=2_000_000, adaptivity=0.0, mode="adaptive", threads=0, progress=None,
                transfer_function=None, collapse="auto"):
        """Converts one region of an OpenVDB volume to a tet grid, as `tetcast vdb2tet` does.

        Args:
            vdb: a .vdb file path, or a pyopenvdb grid (or a list of grids). Grids are written
                with pyopenvdb to a temporary .vdb file that is converted and then removed
                (tetcast's importer reads files; the grids' data is not shared in memory).
            out: if given, the mesh is also written there (.vtu, .vtk, .node), atomically.
            grid: the grid that defines the region ("" = the first float or double grid).
            sample: names of grids sampled onto the vertices, each a point field named after
                its grid ("" = the region grid); default just the region grid.
            iso: level sets: the region is phi < iso (default 0).
            cutoff: fog volumes: the region is value > cutoff (default > 0).
            tolerance: max |linear interpolation - voxel value| at the VDB's samples in each
                tet: a number (value units) or a string, "0.05" or "1%" (of each grid's value
                range); with transfer_function, opacity and premultiplied colour (a percentage:
                of the most a ray through one voxel cell sees).
            max_tets: cap on the number of tets.
            adaptivity: boundary mesh adaptivity in [0, 1].
            mode: 'adaptive' (as coarse as the tolerance allows, never more tets than the voxel
                split) or 'voxels' (5 per voxel cell: exact, the finest).
            threads: threads for sampling and error measurement (0 = all cores).
            progress: callable(fraction in [0, 1]) called as the conversion goes.
            transfer_function: a scene (dict or file path): measure the error after its
                transfer function on its field, at the samples and between them against the
                voxel split's interpolation, and end the region where it is transparent.
            collapse: 'auto' (edge collapses that stretch the adaptive mesh's tets along the
                field, without transfer_function, on a work budget), 'on' (every collapse,
                also with transfer_function) or 'off' (the bisection mesh), as the tool's
                --collapse.

        A conversion that hits max_tets or leaves samples over the tolerance warns
        (tetcast.ConversionWarning) with the achieved max error and the count; the report has
        both.

        Returns:
            The TetMesh; its conversion_report holds the summary `tetcast vdb2tet --json`
            prints.

        Raises:
            tetcast.IoError: missing or corrupt file. tetcast.ValueError: unknown grid, bad
            options, a region that is empty or unbounded. tetcast.ConversionError: meshing or
            TetGen failed.
        """
        opts = dict(grid=grid, sample=None if sample is None else list(sample), iso=iso,
                    cutoff=cutoff, tolerance=tolerance, max_tets=max_tets,
                    adaptivity=adaptivity, mode=mode, threads=threads, progress=progress,
                    transfer_function=transfer_function, collapse=collapse)
        if isinstance(vdb, (str, bytes, _os.PathLike)):
            return _warn_missed(_ext._vdb2tet_file(vdb, out, **opts))
        import pyopenvdb  # only needed for in-memory grids

        grids = list(vdb) if isinstance(vdb, (list, tuple)) else [vdb]
        fd, tmp = _tempfile.mkstemp(suffix=".vdb", prefix="tetcast-")
        _os.close(fd)
        try:
            pyopenvdb.write(tmp, grids=grids)
            mesh = _ext._vdb2tet_file(tmp, out, **opts)
        finally:
            _os.unlink(tmp)
        return _warn_missed(mesh)

    class ConversionWarning(UserWarning):
        """A conversion hit its tet cap or left samples over its tolerance."""

    def _warn_missed(mesh):
        r = mesh.conversion_report
        if r.get("capped") or r.get("samples_over_tolerance", 0) > 0:
            import warnings

            warnings.warn(
                f"vdb2tet: {r['samples_over_tolerance']} of {r['error_samples']} samples over "
                f"the tolerance {r['tolerance_text']} = {r['tolerance']:.4g}, max error "
                f"{r['max_error']:.4g}" + (" (stopped at the tet cap)" if r.get("capped") else ""),
                ConversionWarning, stacklevel=3)
        return mesh

else:
    vdb2tet = _unavailable("vdb2tet", "the OpenVDB importer")
    example_vdb = _unavailable("example_vdb", "the OpenVDB importer")
    list_vdb_grids = _unavailable("list_vdb_grids", "the OpenVDB importer")


def orbit_scene(mesh_path, field, *, count=36, radius=None, center=None, up=(0.0, 0.0, 1.0),
                elevation_deg=20.0, fov_y=30.0, width=256, height=256, transfer_function=None,
                bounds=None, render=None):
    """A scene dict (docs/render-model.md section 7) for a turntable orbit of `count` frames.

    Args:
        mesh_path: the mesh file (may contain a '#' frame pattern).
        field: the field to render.
        count: number of frames.
        radius, center: the orbit; by default the centre of `bounds` and 2.5 times the radius of
            its bounding sphere (so a 30 degree view sees all of it).
        up, elevation_deg, fov_y: as in the scene schema.
        width, height: image size.
        transfer_function: list of [value, r, g, b, sigma] control points; default a warm ramp
            from transparent at 0 to orange with density 4 at 1.
        bounds: ((x0, y0, z0), (x1, y1, z1)), e.g. TetMesh.bounds; needed unless both radius
            and center are given.
        render: dict of tetcast's own "render" options.
    """
    if center is None or radius is None:
        if bounds is None:
            raise ValueError("orbit_scene: give bounds, or both radius and center")
        lo, hi = bounds
        c = [(a + b) / 2 for a, b in zip(lo, hi)]
        r = 0.5 * sum((b - a) ** 2 for a, b in zip(lo, hi)) ** 0.5
        center = c if center is None else center
        radius = 2.5 * r if radius is None else radius
    scene = {
        "mesh": _os.fspath(mesh_path),
        "field": field,
        "image": {"width": int(width), "height": int(height)},
        "transfer_function": {
            "points": transfer_function
            or [[0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.6, 0.2, 4.0]]
        },
        "frames": {"orbit": {"center": list(center), "radius": float(radius), "count": int(count),
                              "up": list(up), "elevation_deg": float(elevation_deg),
                              "fov_y": float(fov_y)}},
    }
    if render:
        scene["render"] = dict(render)
    return scene
