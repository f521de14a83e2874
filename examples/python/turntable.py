#!/usr/bin/python3
"""Turntable of a fog torus: pyopenvdb volume -> tetcast.vdb2tet -> 36 EXR frames.

    export PYTHONPATH=<build>/python          # or an installed tetcast
    /usr/bin/python3 examples/python/turntable.py --out-dir turntable
    /usr/bin/python3 examples/python/turntable.py --size 512 --voxel-size 0.03 --count 72

Writes OUT/torus.vdb (the volume), OUT/torus.vtu (the tet grid) and OUT/torus.0001.exr ...
(float RGBA, premultiplied). The same frames come from the command line tool with
`tetcast render OUT/turntable.json -o OUT/torus.####.exr`; the scene file is written too.
Without the VDB importer (tetcast.HAVE_VDB2TET false) the density is sampled at the
vertices of a box grid instead.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

import tetcast

MAJOR, MINOR = 1.0, 0.4  # torus radii (world units), around the z axis


def torus_density(x, y, z):
    """Fog density: 1 on the tube's centre circle, falling smoothly to 0 at its surface."""
    d = np.sqrt((np.sqrt(x * x + y * y) - MAJOR) ** 2 + z * z) / MINOR
    return np.clip(1.0 - d * d, 0.0, None) ** 2


def make_vdb(voxel_size):
    """A pyopenvdb FloatGrid "density" (fog volume) of the torus, in world space."""
    import pyopenvdb as vdb

    half = int(np.ceil((MAJOR + MINOR) / voxel_size)) + 2
    zhalf = int(np.ceil(MINOR / voxel_size)) + 2
    i = np.arange(-half, half + 1) * voxel_size
    k = np.arange(-zhalf, zhalf + 1) * voxel_size
    x, y, z = np.meshgrid(i, i, k, indexing="ij")  # array[i, j, k] is voxel (i, j, k)
    grid = vdb.FloatGrid()
    grid.copyFromArray(torus_density(x, y, z).astype(np.float32), ijk=(-half, -half, -zhalf))
    grid.transform = vdb.createLinearTransform(voxelSize=voxel_size)
    grid.gridClass = vdb.GridClass.FOG_VOLUME
    grid.name = "density"
    return grid


def box_fallback(voxel_size):
    """Without the VDB importer: a box grid around the torus with the density at its vertices."""
    n = int(np.ceil(2 * (MAJOR + MINOR) / voxel_size))
    nz = int(np.ceil(2 * MINOR / voxel_size))
    e, ez = MAJOR + MINOR, MINOR
    mesh = tetcast.TetMesh.box_grid(n, n, nz, lo=(-e, -e, -ez), hi=(e, e, ez))
    p = mesh.points
    mesh.add_field("density", torus_density(p[:, 0], p[:, 1], p[:, 2]))
    return mesh


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default="turntable", help="output folder (created)")
    ap.add_argument("--count", type=int, default=36, help="frames in the orbit")
    ap.add_argument("--size", type=int, default=128, help="image width and height in pixels")
    ap.add_argument("--voxel-size", type=float, default=0.08, help="VDB voxel edge (world units)")
    ap.add_argument("--tolerance", type=float, default=0.02,
                    help="vdb2tet: max |linear interpolation - VDB| inside each tet")
    ap.add_argument("--threads", type=int, default=0, help="threads (0 = all cores)")
    args = ap.parse_args(argv)
    os.makedirs(args.out_dir, exist_ok=True)
    out = lambda name: os.path.join(args.out_dir, name)  # noqa: E731

    t0 = time.monotonic()
    if tetcast.HAVE_VDB2TET:
        # 1. The volume, made with pyopenvdb and kept as a file for other tools.
        import pyopenvdb as vdb

        grid = make_vdb(args.voxel_size)
        vdb.write(out("torus.vdb"), grids=[grid])
        # 2. Tets sized by how fast the density varies (the grid goes through a temp file).
        mesh = tetcast.vdb2tet(grid, out=out("torus.vtu"), tolerance=args.tolerance,
                               threads=args.threads)
        rep = mesh.conversion_report
        print(f"vdb2tet: {rep['tets']} tets, max interpolation error {rep['max_error']:.3g}, "
              f"{time.monotonic() - t0:.1f} s")
    else:
        print("tetcast was built without the VDB importer: sampling a box grid instead",
              file=sys.stderr)
        mesh = box_fallback(args.voxel_size)
        mesh.save(out("torus.vtu"))

    # 3. The orbit: a scene dict in the scene-file schema, also saved for `tetcast render`.
    # The orbit turns about y, so the torus (axis z) is seen edge-on and face-on in turn.
    scene = tetcast.orbit_scene(
        "torus.vtu", "density", count=args.count, bounds=mesh.bounds, up=(0, 1, 0),
        elevation_deg=25.0, width=args.size, height=args.size,
        transfer_function=[[0.0, 0.0, 0.0, 0.0, 0.0], [0.3, 0.9, 0.3, 0.1, 2.0],
                           [1.0, 1.0, 0.9, 0.6, 8.0]],
        render={"threads": args.threads})
    with open(out("turntable.json"), "w") as f:
        json.dump(scene, f, indent=2)

    # 4. Render every frame from one Renderer (validation and adjacency once), written atomically.
    renderer = tetcast.Renderer(mesh, threads=args.threads)
    t1 = time.monotonic()
    first = scene.get("first_frame", 1)
    for frame in range(first, first + args.count):
        image, stats = renderer.render(scene, frame=frame)
        path = out(tetcast.apply_frame_pattern("torus.####.exr", frame))
        tetcast.write_exr(path, image, attributes={"tetcast:frame": frame,
                                                   "tetcast:field": "density"})
        print(f"\r{path}: {stats['crossings']} crossings, {stats['cast_seconds']:.3f} s",
              end="", flush=True)
    print(f"\n{args.count} frames in {time.monotonic() - t1:.1f} s -> {args.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
