#!/usr/bin/env python3
"""Adaptive vs voxel-split vdb2tet on fog volumes, at the same max error and at looser ones.

For each procedural fog volume (tetcast example-vdb) this runs the voxel split first and takes
its measured max interpolation error E (against the VDB's trilinear interpolation, at random
points inside every tet) as the adaptive runs' --tolerance, then again at multiples of E, once
per adaptive --scheme (octree, bisection) side by side. It compares tets, max/RMS error,
conversion time and peak memory (each run is its own process, so the peak RSS is that run's).
Medians of time and memory over --repeats runs; tets and errors are deterministic.

    /usr/bin/python3 bench/vdb2tet/run_bench.py --tool build/tools/tetcast/tetcast
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

# kind:voxel size[:cloud edge]; radius 1 for all.
DEFAULT_VOLUMES = ("smoke:0.05,sphere:0.02,cloud:0.02:0.1,cloud:0.01:0.05,"
                   "blobs:0.02,blobs:0.01,smoke:0.02")


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return p.stdout


def convert(tool, vdb, out, repeats, extra):
    runs = [json.loads(run([tool, "vdb2tet", vdb, out, "--json", "--quiet"] + extra))
            for _ in range(repeats)]
    med = lambda k: statistics.median(r[k] for r in runs)
    first = runs[0]
    return {"tets": first["tets"], "vertices": first["vertices"],
            "max_error": first["max_error"], "rms_error": first["rms_error"],
            "tets_over_tolerance": first["tets_over_tolerance"],
            "volume": first["volume"], "capped": first["capped"],
            "boundary": first.get("boundary", ""), "scheme": first.get("scheme", ""),
            "octree_leaves": first.get("octree_leaves"),
            "bisection_leaves": first.get("bisection_leaves"),
            "five_split_cubes": first.get("five_split_cubes"),
            "seconds": med("seconds"), "peak_rss_mib": med("peak_rss_bytes") / 2**20,
            "seconds_all": [r["seconds"] for r in runs]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tool", required=True, help="path of the built tetcast")
    ap.add_argument("--volumes", default=DEFAULT_VOLUMES,
                    help="comma-separated kind:voxel[:edge] (kinds smoke, cloud, blobs, sphere)")
    ap.add_argument("--factors", default="1,4",
                    help="adaptive tolerances as multiples of the voxel split's max error")
    ap.add_argument("--boundary", default="auto", help="adaptive --boundary (auto, cells, surface)")
    ap.add_argument("--schemes", default="octree,bisection",
                    help="adaptive --scheme values to compare (octree, bisection)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json-out", help="write all results here")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bench_vdb2tet_")
    rows = []
    for spec in a.volumes.split(","):
        parts = spec.split(":")
        kind, h = parts[0], parts[1]
        gen = [a.tool, "example-vdb", None, "--kind", kind, "--voxel-size", h]
        if kind == "cloud" and len(parts) > 2:
            gen += ["--edge", parts[2]]
        vdb = os.path.join(tmp, spec.replace(":", "_") + ".vdb")
        gen[2] = vdb
        run(gen)
        grid = ["--grid", "density"]
        out = os.path.join(tmp, "out.vtu")
        vox = convert(a.tool, vdb, out, a.repeats,
                      grid + ["--mode", "voxels", "--max-tets", "50000000"])
        for f in a.factors.split(","):
            tol = f"{float(f) * vox['max_error']:.9g}"
            for scheme in a.schemes.split(","):
                ada = convert(a.tool, vdb, out, a.repeats,
                              grid + ["--tolerance", tol, "--boundary", a.boundary,
                                      "--scheme", scheme, "--max-tets", "50000000"])
                rows.append({"volume": spec, "factor": float(f), "tolerance": float(tol),
                             "scheme": scheme, "voxels": vox, "adaptive": ada,
                             "tet_ratio": vox["tets"] / ada["tets"]})
            print(f"done {spec} x{f}", file=sys.stderr, flush=True)
    print("| volume | tolerance | mode | tets | voxels/this | max err | rms err | over tol "
          "| time s | peak RSS MiB |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    shown = set()
    for r in rows:
        if r["volume"] not in shown:
            shown.add(r["volume"])
            m = r["voxels"]
            print(f"| {r['volume']} | - | voxels | {m['tets']} | 1 | {m['max_error']:.4g} "
                  f"| {m['rms_error']:.3g} | - | {m['seconds']:.2f} | {m['peak_rss_mib']:.0f} |")
        m = r["adaptive"]
        tol = f"{r['factor']:g} x = {r['tolerance']:.3g}"
        print(f"| {r['volume']} | {tol} | {r['scheme']} | {m['tets']} "
              f"| **{r['tet_ratio']:.2f}x** | {m['max_error']:.4g} | {m['rms_error']:.3g} "
              f"| {m['tets_over_tolerance']} | {m['seconds']:.2f} | {m['peak_rss_mib']:.0f} |")
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
