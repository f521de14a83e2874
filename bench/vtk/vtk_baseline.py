#!/usr/bin/python3
"""VTK 9.1's Bunyk ray caster against tetcast, on the same grid, view and transfer function.

tetcast's speed and memory are measured against VTK's
vtkUnstructuredGridVolumeRayCastMapper on this machine. This script measures that baseline here
instead of quoting it: the grid is `tetcast bench`'s generated box grid (Kuhn split, field "f"),
the camera and transfer function are `tetcast bench`'s, and every mode runs in its own process,
alternating, so the figures are side by side.

Per run and mode it reports the render's wall time (VTK: the mapper's own TimeToDraw, which
is the ray cast without the window's blit), crossings per second (the crossings are tetcast's
count for the same rays: a property of the grid and the view), and render-time memory: the
peak RSS during the renders minus the RSS once the grid is loaded and VTK's window is up. VTK's
face tables and pre-integration table, and tetcast's adjacency, orientation bits and buffers, all
count as render-time; the copy of the grid that tetcast.Renderer keeps does not.

Needs Debian's python3-vtk9 and xvfb (VTK 9.1 opens an X window even off screen), and the
tetcast Python module (build/python). Not run by ctest: it takes minutes.

    xvfb-run -a /usr/bin/python3 bench/vtk/vtk_baseline.py --tets 4000000 --size 1024 --runs 3
"""
import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time


def rss_kib(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def reset_peak():
    # Linux: writing 5 resets VmHWM to the current RSS.
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


def grid_k(n):
    return max(1, round((n / 6.0) ** (1.0 / 3.0)))


def make_grid(path, n):
    import numpy as np
    import tetcast

    k = grid_k(n)
    m = tetcast.TetMesh.box_grid(k, k, k, lo=(-1, -1, -1), hi=(1, 1, 1), split="six")
    p = m.points
    m.add_field("f", 0.5 + 0.25 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1]) + 0.2 * p[:, 2])
    m.save(path)


def view(lo, hi):
    """tetcast bench's camera and transfer function for a grid with these bounds and field range."""
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    r = math.dist(lo, hi)
    eye = [c[0] + 0.9 * r, c[1] - 1.3 * r, c[2] + 0.7 * r]
    return c, eye, r


def tf_points(a, b, r):
    s = 2.0 / r
    return [[a, 0.1, 0.3, 0.9, 0.5 * s], [a + 0.5 * (b - a), 0.9, 0.7, 0.2, 1.5 * s],
            [b, 1.0, 0.2, 0.1, 2.5 * s]]


def child_vtk(args):
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    from vtkmodules.vtkRenderingCore import (vtkColorTransferFunction, vtkRenderWindow,
                                             vtkRenderer, vtkVolume, vtkVolumeProperty)
    from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
    from vtkmodules.vtkRenderingVolume import (vtkUnstructuredGridVolumeRayCastMapper,
                                               vtkUnstructuredGridPreIntegration,
                                               vtkUnstructuredGridPartialPreIntegration,
                                               vtkUnstructuredGridLinearRayIntegrator)
    from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter
    from vtkmodules.util import numpy_support
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the window's implementation)
    import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401

    reader = vtkXMLUnstructuredGridReader()
    reader.SetFileName(args.grid)
    reader.Update()
    ug = reader.GetOutput()
    ug.GetPointData().SetActiveScalars("f")
    a, b = ug.GetPointData().GetArray("f").GetRange()
    bds = ug.GetBounds()
    lo, hi = bds[0::2], bds[1::2]

    c, eye, r = view(lo, hi)
    color, opacity = vtkColorTransferFunction(), vtkPiecewiseFunction()
    for v, cr, cg, cb, sigma in tf_points(a, b, r):
        color.AddRGBPoint(v, cr, cg, cb)
        # VTK's opacity is per ScalarOpacityUnitDistance of length: with unit distance 1 the
        # integrators read it as the extinction coefficient (up to their approximations).
        opacity.AddPoint(v, sigma)
    prop = vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()

    mapper = vtkUnstructuredGridVolumeRayCastMapper()
    mapper.SetInputData(ug)
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetImageSampleDistance(1.0)
    mapper.SetNumberOfThreads(args.threads)
    integrators = {"default": None, "preintegration": vtkUnstructuredGridPreIntegration,
                   "partial": vtkUnstructuredGridPartialPreIntegration,
                   "linear": vtkUnstructuredGridLinearRayIntegrator}
    if integrators[args.vtk_integrator]:
        mapper.SetRayIntegrator(integrators[args.vtk_integrator]())
    vol = vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)

    ren = vtkRenderer()
    ren.AddVolume(vol)
    ren.SetBackground(0, 0, 0)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(args.size, args.size)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    cam.SetPosition(*eye)
    cam.SetFocalPoint(*c)
    cam.SetViewUp(0, 0, 1)
    cam.SetViewAngle(28.0)
    ren.ResetCameraClippingRange()

    # The window and its OpenGL libraries are not the mapper's memory: a frame without the
    # volume sets them up before the baseline is taken.
    vol.VisibilityOff()
    win.Render()
    vol.VisibilityOn()
    load_rss = rss_kib("VmRSS")
    reset_peak()
    t0 = time.perf_counter()
    win.Render()  # first frame: the mapper builds its face tables
    first = time.perf_counter() - t0
    times, walls = [], []
    for _ in range(args.repeat):
        # A camera change forces a new ray cast (an unchanged scene would reuse the image).
        cam.Modified()
        t0 = time.perf_counter()
        win.Render()
        walls.append(time.perf_counter() - t0)
        times.append(mapper.GetTimeToDraw())
    peak = rss_kib("VmHWM")
    grab = vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.SetInputBufferTypeToRGB()
    grab.Update()
    rgb = numpy_support.vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())
    return {"mode": "vtk-" + args.vtk_integrator, "first_frame_s": first,
            "render_s": statistics.median(times) if times else first,
            "render_wall_s": statistics.median(walls) if walls else first,
            "load_rss_mib": load_rss / 1024, "render_mib": (peak - load_rss) / 1024,
            "peak_rss_mib": peak / 1024, "mean_rgb": float(rgb.mean()) / 255.0,
            "covered": float((rgb.max(axis=1) > 0).mean())}


def child_tetcast(args, method):
    import tetcast

    m = tetcast.load(args.grid)
    f = m.fields["f"]
    a, b = float(f.min()), float(f.max())
    lo, hi = m.points.min(axis=0).tolist(), m.points.max(axis=0).tolist()
    load_rss = rss_kib("VmRSS")
    c, eye, r = view(lo, hi)
    scene = {"field": "f",
             "camera": {"eye": eye, "target": c, "up": [0, 0, 1], "fov_y": 28.0},
             "image": {"width": args.size, "height": args.size},
             "transfer_function": {"points": tf_points(a, b, r)},
             "render": {"method": method, "threads": args.threads}}
    # tetcast.Renderer keeps its own copy of the mesh (a TetMesh can change from Python): that is
    # the grid again, not render-time data, so it is not counted.
    copy_kib = (m.points.nbytes + m.tets.nbytes + sum(a.nbytes for a in m.fields.values())) / 1024
    reset_peak()
    t0 = time.perf_counter()
    renderer = tetcast.Renderer(m)
    _, st = renderer.render(scene)
    first = time.perf_counter() - t0
    times, walls, stats = [], [], None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        image, stats = renderer.render(scene)
        walls.append(time.perf_counter() - t0)
        times.append(stats["setup_seconds"] + stats["cast_seconds"])
    peak = rss_kib("VmHWM")
    # As VTK's window shows it: premultiplied colour over black, clamped to [0, 1].
    rgb = image[:, :, :3].clip(0, 1)
    return {"mode": "tetcast-" + method, "first_frame_s": first,
            "render_s": statistics.median(times), "render_wall_s": statistics.median(walls),
            "crossings": stats["crossings"], "load_rss_mib": load_rss / 1024,
            "render_mib": (peak - load_rss - copy_kib) / 1024, "peak_rss_mib": peak / 1024,
            "mean_rgb": float(rgb.mean()), "covered": float((rgb.max(axis=2) > 0.5 / 255).mean())}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tets", type=int, default=4_000_000, help="box grid size (about)")
    ap.add_argument("--size", type=int, default=1024, help="image edge, pixels")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3, help="alternating runs of every mode")
    ap.add_argument("--repeat", type=int, default=1, help="timed frames per run, after one")
    ap.add_argument("--modes", default="vtk-default,tetcast-lanes,tetcast-group",
                    help="comma-separated: vtk-default, vtk-preintegration, ..., tetcast-METHOD")
    ap.add_argument("--vtk-integrator", default="default",
                    choices=["default", "preintegration", "partial", "linear"])
    ap.add_argument("--grid", help="use this .vtu (field 'f') instead of generating one")
    ap.add_argument("--json", help="also write the results here")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()

    if args.child:
        if args.child.startswith("vtk-"):
            args.vtk_integrator = args.child[4:]
            res = child_vtk(args)
        else:
            res = child_tetcast(args, args.child[len("tetcast-"):])
        print(json.dumps(res))
        return

    with tempfile.TemporaryDirectory() as tmp:
        if not args.grid:
            args.grid = os.path.join(tmp, f"box_{args.tets}.vtu")
            make_grid(args.grid, args.tets)
        modes = args.modes.split(",")
        rows = {m: [] for m in modes}
        for run in range(args.runs):
            for m in modes:
                cmd = [sys.executable, __file__, "--child", m, "--grid", args.grid, "--size",
                       str(args.size), "--threads", str(args.threads), "--repeat",
                       str(args.repeat)]
                out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
                res = json.loads(out.strip().splitlines()[-1])
                rows[m].append(res)
                print(f"run {run + 1} {m}: {res['render_s']:.2f} s, render memory "
                      f"{res['render_mib']:.0f} MiB", file=sys.stderr, flush=True)

    crossings = next((r["crossings"] for m in modes for r in rows[m] if "crossings" in r), None)
    med = {m: {k: statistics.median(r[k] for r in rows[m])
               for k in ("render_s", "render_wall_s", "first_frame_s", "render_mib",
                         "load_rss_mib", "peak_rss_mib", "mean_rgb", "covered")} for m in modes}
    ref = next((m for m in modes if m.startswith("vtk-")), modes[0])
    print(f"| mode | frame s | first frame s | M crossings/s | speed / {ref} | render MiB "
          f"| memory / {ref} | peak RSS MiB | mean RGB | pixels covered |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for m in modes:
        d = med[m]
        rate = crossings / d["render_s"] / 1e6 if crossings else float("nan")
        speed = statistics.median(rr["render_s"] / r["render_s"]
                                  for r, rr in zip(rows[m], rows[ref]))
        memr = d["render_mib"] / max(med[ref]["render_mib"], 1e-9)
        print(f"| {m} | {d['render_s']:.2f} | {d['first_frame_s']:.2f} | {rate:.1f} | "
              f"{speed:.2f}x | {d['render_mib']:.0f} | {memr:.3f} | {d['peak_rss_mib']:.0f} | "
              f"{d['mean_rgb']:.4f} | {d['covered']:.3f} |")
    print(f"\n{crossings} crossings (tetcast's count), {args.size}x{args.size}, "
          f"{args.threads} threads, medians of {args.runs} alternating runs; speed ratios are "
          "medians of per-run ratios.")
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            json.dump({"args": vars(args), "runs": rows, "medians": med,
                       "crossings": crossings}, f, indent=2)
        os.replace(args.json + ".tmp", args.json)


if __name__ == "__main__":
    main()
