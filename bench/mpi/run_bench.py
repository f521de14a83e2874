#!/usr/bin/python3
"""bench/mpi: the distributed render (tetcast::mpi) on this machine.

For each grid, split into 1, 2 and 4 pieces (`tetcast partition`), renders the same camera
with `mpirun -np R tetcast render` for R ranks <= pieces, and the unpartitioned grid with one
plain process (2 threads): time per frame (median of the frames of one process, the mesh loaded
once), each rank's peak RSS, fragment bytes exchanged, compositing's share of the frame, and the
image's max abs difference from the single process. Writes results.json and results.md here.

Usage (from the repository root, after building with MPI):
    /usr/bin/python3 bench/mpi/run_bench.py [--quick] [--large] [--frames N]
  --quick   a 200K-tet box grid only, 256^2 (a minute)
  --large   also the 41.8M-tet box grid (4 pieces, 4 ranks against 1 process; about 8 GB
            at peak: partition, then each run alone)
  --only matrix|pairs|large|knot   one part of it, written to results_<part>.json
  --knot SURFACE   for --only knot: a closed surface (the shared knot1.off) made into a
            ~400K-tet grid with `tetcast mesh2tet` (strongly non-convex: 4 pieces, 4 ranks)
Grids: d1 = bench_paper's 3.77M-tet Delaunay ball (560K points, seed 2017, Morton order;
generated once into $CACHE, default /tmp/tetcast-bench-mpi); box41 = a 191^3 Kuhn box grid.
Environment: BUILD (default build), CACHE.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("BUILD", os.path.join(ROOT, "build"))
CACHE = os.environ.get("CACHE", "/tmp/tetcast-bench-mpi")
TOOL = os.path.join(BUILD, "tools", "tetcast", "tetcast")
sys.path.insert(0, os.path.join(BUILD, "python"))
import numpy as np  # noqa: E402
import tetcast  # noqa: E402

ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_btl="self,vader", OMPI_MCA_btl_vader_single_copy_mechanism="none")

# bench_paper's camera and transfer function (sees the unit ball from a generic direction).
DIR = np.array([0.62, -0.71, 0.33]) / np.linalg.norm([0.62, -0.71, 0.33])
EYE = (DIR * 1.08 / np.sin(np.radians(15.0))).tolist()
TF = [[0.0, 0.05, 0.1, 0.6, 0.4], [0.35, 0.2, 0.7, 0.4, 0.9], [0.6, 0.9, 0.8, 0.2, 1.6],
      [1.0, 1.0, 0.3, 0.1, 0.8]]


def sh(cmd, env=None):
    r = subprocess.run(cmd, env=env or ENV, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stdout}{r.stderr}")
    return r


def scene(mesh, size, frames, threads, path):
    cam = {"eye": EYE, "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 30.0}
    s = {"mesh": mesh, "field": "f", "image": {"width": size, "height": size},
         "transfer_function": {"points": TF}, "render": {"threads": threads}}
    if frames > 1:
        s["frames"] = [cam] * frames
    else:
        s["camera"] = cam
    with open(path, "w") as f:
        json.dump(s, f)
    return path


def grid_d1():
    path = os.path.join(CACHE, "ball_560000_seed2017_morton.vtu")
    if not os.path.exists(path):
        sh([os.path.join(BUILD, "bench", "paper", "bench_paper"), "--grid", "d1", "--points",
            "560000", "--order", "morton", "--cache", CACHE, "--experiment", "generate"])
    return path


def grid_box(n, name):
    path = os.path.join(CACHE, f"{name}.vtu")
    if not os.path.exists(path):
        m = tetcast.TetMesh.box_grid(n, n, n, lo=(-0.8, -0.8, -0.8), hi=(0.8, 0.8, 0.8))
        p = m.points
        m.add_field("f", 0.5 + 0.3 * np.sin(3 * p[:, 0]) * p[:, 1] + 0.2 * p[:, 2])
        m.save(path)
        del m
    return path


def partition(vtu, pieces):
    out = vtu[:-4] + f"_p{pieces}.pvtu"
    if not os.path.exists(out):
        sh([TOOL, "partition", vtu, out, "--pieces", str(pieces), "--quiet"])
    return out


def run_single(vtu, size, frames, threads, tag):
    d = os.path.join(CACHE, "out")
    os.makedirs(d, exist_ok=True)
    sp = scene(vtu, size, frames, threads, os.path.join(d, f"{tag}.json"))
    st = os.path.join(d, f"{tag}.stats.json")
    out = os.path.join(d, f"{tag}.####.exr" if frames > 1 else f"{tag}.exr")
    t0 = time.time()
    sh(["/usr/bin/time", "-v", TOOL, "render", sp, "-o", out, "--stats", st, "--quiet"])
    wall = time.time() - t0
    js = json.load(open(st))
    fr = js["frames"] if "frames" in js else [js]
    secs = [f["setup_seconds"] + f["cast_seconds"] for f in fr]
    return {"frame_seconds": statistics.median(secs), "frame_seconds_all": secs,
            "peak_rss_bytes": fr[-1]["peak_rss_bytes"], "crossings": fr[-1]["crossings"],
            "lost_rays": fr[-1]["lost_rays"], "wall_seconds": wall,
            "image": out.replace("####", f"{frames:04d}") if frames > 1 else out}


def run_mpi(pvtu, size, frames, ranks, threads, tag, mode="pieces"):
    d = os.path.join(CACHE, "out")
    sp = scene(pvtu, size, frames, threads, os.path.join(d, f"{tag}.json"))
    st = os.path.join(d, f"{tag}.stats.json")
    out = os.path.join(d, f"{tag}.####.exr" if frames > 1 else f"{tag}.exr")
    t0 = time.time()
    # --bind-to none: mpirun binds a rank to one core by default, where its threads would
    # share that core (and a loaded machine cannot move it).
    sh(["mpirun", "--oversubscribe", "--bind-to", "none", "-np", str(ranks), TOOL, "render",
        sp, "-o", out, "--mpi-mode", mode, "--stats", st, "--quiet"])
    wall = time.time() - t0
    js = json.load(open(st))
    fr = js["frames"] if "frames" in js else [js]
    secs = [f["frame_seconds"] for f in fr]
    last = fr[-1]
    ranks_js = last["per_rank"]
    r = {"mode": js["mpi"]["mode"], "frame_seconds": statistics.median(secs),
         "frame_seconds_all": secs,
         "rank_peak_rss_bytes": [r["peak_rss_bytes"] for r in ranks_js],
         "rank_render_seconds": [r["render_seconds"] for r in ranks_js],
         "rank_cast_seconds": [r["cast_seconds"] for r in ranks_js],
         "rank_crossings": [r["crossings"] for r in ranks_js],
         "compositing_share": statistics.median(f["compositing_share"] for f in fr),
         "crossings": last["crossings"], "lost_rays": last["lost_rays"],
         "wall_seconds": wall,
         "image": out.replace("####", f"{frames:04d}") if frames > 1 else out}
    # Sort-last's fragments, or image space's tiles and gather.
    for k in ("fragments", "fragment_bytes_exchanged", "exchange_seconds_max",
              "composite_seconds_max", "tiles", "gather_seconds_max"):
        if k in last:
            r[k] = last[k]
    return r


def max_diff(a, b):
    ia, ib = tetcast.read_exr(a)[0], tetcast.read_exr(b)[0]
    return float(np.max(np.abs(ia.astype(np.float64) - ib.astype(np.float64))))


def bench_grid(name, vtu, size, frames, combos, results):
    print(f"[mpi bench] {name}: single process, 2 threads, {size}^2", flush=True)
    base = run_single(vtu, size, frames, 2, f"{name}_single")
    results.append({"grid": name, "size": size, "pieces": 0, "ranks": 1, "threads": 2, **base})
    for pieces, ranks in combos:
        pvtu = partition(vtu, pieces)
        threads = max(1, 2 // ranks)
        print(f"[mpi bench] {name}: {pieces} pieces, {ranks} ranks x {threads} threads",
              flush=True)
        r = run_mpi(pvtu, size, frames, ranks, threads, f"{name}_p{pieces}_r{ranks}")
        r["max_abs_diff"] = max_diff(r["image"], base["image"])
        r["speed_vs_single"] = base["frame_seconds"] / r["frame_seconds"]
        results.append({"grid": name, "size": size, "pieces": pieces, "ranks": ranks,
                        "threads": threads, **r})


def speed_pairs(name, vtu, size, frames, pairs, results):
    """The 0.85x target: 2 ranks x 1 thread on 2 pieces against 1 process x 2 threads,
    alternated, median of the per-pair ratios; the 2 ranks in image space (what auto picks
    for this grid) and in pieces (sort-last)."""
    pvtu = partition(vtu, 2)
    for mode in ("image", "pieces"):
        ratios = []
        for i in range(pairs):
            a = run_single(vtu, size, frames, 2, f"{name}_pair_single")
            b = run_mpi(pvtu, size, frames, 2, 1, f"{name}_pair_mpi_{mode}", mode)
            ratios.append(a["frame_seconds"] / b["frame_seconds"])
            print(f"[mpi bench] {mode} pair {i}: single {a['frame_seconds']:.3f} s, 2 ranks "
                  f"{b['frame_seconds']:.3f} s, ratio {ratios[-1]:.3f}", flush=True)
        results.append({"grid": name, "size": size, "experiment": "speed_pairs", "mode": mode,
                        "ratios": ratios, "median_ratio": statistics.median(ratios),
                        "rank_crossings": b["rank_crossings"]})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--large", action="store_true")
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--knot", help="a closed surface (e.g. knot1.off) for --only knot")
    ap.add_argument("--only", choices=["matrix", "pairs", "large", "knot"],
                    help="one part (results_<part>.json), to keep each run a few minutes")
    a = ap.parse_args()
    if a.only == "large":
        a.large = True
    os.makedirs(CACHE, exist_ok=True)
    results = []
    combos = [(1, 1), (2, 1), (2, 2), (4, 1), (4, 2), (4, 4)]
    if a.quick:
        bench_grid("box200k", grid_box(32, "box200k"), 256, a.frames, combos, results)
    elif a.only == "knot":
        if not a.knot:
            ap.error("--only knot needs --knot SURFACE")
        vtu = os.path.join(CACHE, "knot.vtu")
        if not os.path.exists(vtu):
            sh([TOOL, "mesh2tet", a.knot, vtu, "--target-tets", "400000", "--field", "f=noise",
                "--quiet"])
        bench_grid("knot", vtu, 512, a.frames, [(4, 4)], results)
    elif a.only != "large":
        d1 = grid_d1()
        if a.only in (None, "matrix"):
            bench_grid("d1", d1, 512, a.frames, combos, results)
        if a.only in (None, "pairs"):
            speed_pairs("d1", d1, 1024, a.frames, a.pairs, results)
    if a.large:
        box = grid_box(191, "box41m")
        bench_grid("box41m", box, 256, 1, [(4, 4)], results)
    out = os.path.join(os.path.dirname(__file__),
                       f"results_{a.only}.json" if a.only else "results.json")
    if a.quick:
        out = os.path.join(CACHE, "results_quick.json")
    with open(out, "w") as f:
        json.dump({"machine": os.uname().nodename, "load": os.getloadavg(),
                   "results": results}, f, indent=1)
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
