#!/usr/bin/env python3
"""Adaptive vs voxel-split vdb2tet on smooth fog volumes.

For each procedural smoke volume (tetcast example-vdb) this runs the voxel split first, takes
its measured max interpolation error as the adaptive run's --tolerance, and compares tets,
max/RMS error, conversion time and peak memory (each run is its own process, so the peak RSS
is that run's). Medians over --repeats runs.

    /usr/bin/python3 bench/vdb2tet/run_bench.py --tool build/tools/tetcast/tetcast
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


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
            "volume": first["volume"], "capped": first["capped"],
            "seconds": med("seconds"), "peak_rss_mib": med("peak_rss_bytes") / 2**20,
            "seconds_all": [r["seconds"] for r in runs]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tool", required=True, help="path of the built tetcast")
    ap.add_argument("--voxel-sizes", default="0.05,0.035",
                    help="smoke volumes of radius 1 at these voxel sizes")
    ap.add_argument("--adaptivity", default="0,0.5", help="boundary adaptivities to try")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json-out", help="write all results here")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bench_vdb2tet_")
    rows = []
    for h in a.voxel_sizes.split(","):
        vdb = os.path.join(tmp, f"smoke_{h}.vdb")
        run([a.tool, "example-vdb", vdb, "--kind", "smoke", "--voxel-size", h])
        out = os.path.join(tmp, "out.vtu")
        vox = convert(a.tool, vdb, out, a.repeats, ["--mode", "voxels", "--max-tets", "50000000"])
        for ad in a.adaptivity.split(","):
            tol = f"{vox['max_error']:.6g}"
            ada = convert(a.tool, vdb, out, a.repeats,
                          ["--tolerance", tol, "--adaptivity", ad, "--max-tets", "50000000"])
            rows.append({"voxel_size": float(h), "adaptivity": float(ad), "tolerance": float(tol),
                         "voxels": vox, "adaptive": ada,
                         "tet_ratio": vox["tets"] / ada["tets"]})
    print("| voxel | adaptivity | mode | tets | max err | rms err | time s (median) | peak RSS MiB |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        for mode in ("voxels", "adaptive"):
            m = r[mode]
            print(f"| {r['voxel_size']} | {r['adaptivity'] if mode == 'adaptive' else '-'} | {mode} "
                  f"| {m['tets']} | {m['max_error']:.4g} | {m['rms_error']:.3g} "
                  f"| {m['seconds']:.2f} | {m['peak_rss_mib']:.0f} |")
        print(f"| | | ratio voxels/adaptive | {r['tet_ratio']:.1f}x | | | | |")
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
