#!/usr/bin/python3
"""Time to the first image, as the user sees it: the whole `tetcast render` process against a
VTK 9.1 process that reads the same .vtu and casts its first frame, side by side.

The grid is `tetcast bench`'s box grid (Kuhn split, field "f", written by the tetcast module as
raw appended .vtu), the camera and transfer function those of vtk_baseline.py. Each mode runs in
its own process under /usr/bin/time -v (wall time and peak RSS of the whole process), modes
alternate. tetcast's split (read, validate, topology, reorder, renderer build, render, write)
comes from `tetcast render --stats`; VTK's (read, first frame) from its own timers.

Needs Debian's python3-vtk9 and xvfb for the VTK mode, the tetcast binary and Python module
(build/). Not run by ctest.

    PYTHONPATH=build/python xvfb-run -a /usr/bin/python3 bench/vtk/first_image.py \
        --tets 4000000 --size 1024 --runs 3
    # tetcast alone (VTK would need more than 8 GB at 40M tets):
    PYTHONPATH=build/python /usr/bin/python3 bench/vtk/first_image.py --tets 40000000 \
        --modes tetcast --runs 1
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vtk_baseline  # noqa: E402  (the grid, the view, the transfer function)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def timed(cmd, env=None):
    """Runs cmd under /usr/bin/time -v: (wall s, peak RSS MiB, stdout, CPU s)."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"{cmd[0]} failed: {p.stderr[-2000:]}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    cpu = sum(float(re.search(k + r" time \(seconds\): ([\d.]+)", p.stderr).group(1))
              for k in ("User", "System"))
    return wall, rss / 1024, p.stdout, cpu


def grid_info(path):
    import tetcast

    m = tetcast.load(path)
    f = m.fields["f"]
    return (m.points.min(axis=0).tolist(), m.points.max(axis=0).tolist(), float(f.min()),
            float(f.max()), len(m.tets))


def run_tetcast(args, tmp, info):
    lo, hi, a, b, _ = info
    c, eye, r = vtk_baseline.view(lo, hi)
    scene = {"mesh": os.path.abspath(args.grid), "field": "f",
             "camera": {"eye": eye, "target": c, "up": [0, 0, 1], "fov_y": 28.0},
             "image": {"width": args.size, "height": args.size},
             "transfer_function": {"points": vtk_baseline.tf_points(a, b, r)},
             "render": {"method": "lanes", "threads": args.threads}}
    sp = os.path.join(tmp, "scene.json")
    with open(sp, "w") as f:
        json.dump(scene, f)
    st = os.path.join(tmp, "stats.json")
    wall, rss, _, cpu = timed([args.tetcast, "render", sp, "-o", os.path.join(tmp, "out.exr"),
                          "--stats", st, "--quiet"])
    with open(st) as f:
        s = json.load(f)
    split = s["time_split"]
    return {"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss,
            "render_s": split["render_seconds"], "split": split}


def run_vtk(args, tmp):
    child = os.path.join(tmp, "vtk_child.py")
    with open(child, "w") as f:
        f.write(
            "import sys, time, json, argparse\n"
            f"sys.path.insert(0, {os.path.dirname(os.path.abspath(__file__))!r})\n"
            "t0 = time.perf_counter()\n"
            "import vtk_baseline\n"
            "a = argparse.Namespace(grid=sys.argv[1], size=int(sys.argv[2]),\n"
            "                       threads=int(sys.argv[3]), repeat=0, vtk_integrator='default')\n"
            "res = vtk_baseline.child_vtk(a)\n"
            "res['process_s'] = time.perf_counter() - t0\n"
            "print(json.dumps(res))\n")
    wall, rss, out, cpu = timed(["/usr/bin/python3", child, args.grid, str(args.size),
                            str(args.threads)])
    res = json.loads(out.strip().splitlines()[-1])
    # child_vtk's first frame is the mapper's set-up and cast; the rest of the process before it
    # is Python, VTK's import, the reader and the window.
    return {"wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, "render_s": res["first_frame_s"],
            "split": {"read_and_window_seconds": res["process_s"] - res["first_frame_s"],
                      "first_frame_seconds": res["first_frame_s"]}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--tets", type=int, default=4_000_000, help="box grid size (about)")
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--modes", default="tetcast,vtk")
    ap.add_argument("--grid", help="use this .vtu (field 'f') instead of generating one")
    ap.add_argument("--tetcast", default=os.path.join(ROOT, "build/tools/tetcast/tetcast"))
    ap.add_argument("--json", help="also write the results here")
    args = ap.parse_args()
    modes = args.modes.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        if not args.grid:
            args.grid = os.path.join(tmp, f"box_{args.tets}.vtu")
            vtk_baseline.make_grid(args.grid, args.tets)
        info = grid_info(args.grid)
        nt = info[4]
        rows = {m: [] for m in modes}
        for run in range(args.runs):
            for m in modes:
                res = run_tetcast(args, tmp, info) if m == "tetcast" else run_vtk(args, tmp)
                rows[m].append(res)
                print(f"run {run + 1} {m}: {json.dumps(res)}", file=sys.stderr, flush=True)
    print("| process | wall s | CPU s | render s | wall / render | peak RSS MiB | peak RSS B/tet "
          "| split (medians, s) |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for m in modes:
        rs = rows[m]
        wall = statistics.median(r["wall_s"] for r in rs)
        cpu = statistics.median(r["cpu_s"] for r in rs)
        ren = statistics.median(r["render_s"] for r in rs)
        ratio = statistics.median(r["wall_s"] / r["render_s"] for r in rs)
        rss = statistics.median(r["peak_rss_mib"] for r in rs)
        split = ", ".join(f"{k.replace('_seconds', '')} {statistics.median(r['split'][k] for r in rs):.3f}"
                          for k in rs[0]["split"])
        print(f"| {m} | {wall:.2f} | {cpu:.2f} | {ren:.2f} | {ratio:.2f}x | {rss:.0f} | "
              f"{rss * 1048576 / nt:.1f} | {split} |")
    print(f"\n{nt} tets, {args.size}x{args.size}, {args.threads} threads, medians of "
          f"{args.runs} alternating runs; wall / render is the median of per-run ratios.")
    if args.json:
        with open(args.json + ".tmp", "w") as f:
            json.dump({"args": vars(args), "runs": rows}, f, indent=2)
        os.replace(args.json + ".tmp", args.json)


if __name__ == "__main__":
    main()
