#!/usr/bin/env python3
"""vdb2tet: the voxel split against the adaptive mesh at 0.5%, 1% and 2% of the value range,
with and without a transfer function, measured in tets, sample error, time, memory and the
rendered image against the voxel split's render (same scene, 4 views).

For each volume (procedural `tetcast example-vdb` kinds, and any .vdb files given) this runs
`tetcast vdb2tet --json` once per row (each its own process, so the peak RSS is that run's;
time and memory are medians over --repeats), renders every mesh with one scene (an orbit of 4
views, a transfer function that is transparent over the lowest 10% of the value range) and
compares premultiplied RGBA with the voxel split's images: max and mean abs over the 4 views.
Writes a markdown table on stdout, JSON with --json-out and a plot of tets against image error
with --plot (matplotlib).

    PYTHONPATH=build/python /usr/bin/python3 bench/vdb2tet/run_bench.py \
        --tool build/tools/tetcast/tetcast --json-out bench/vdb2tet/results.json \
        --plot bench/vdb2tet/tets_vs_image_error.png > bench/vdb2tet/results.md
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile

import numpy as np

DEFAULT_VOLUMES = "smoke:0.02,blobs:0.02,cloud:0.02,cloud:0.01:0.05"
TOLERANCES = ("0.5%", "1%", "2%")


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return p


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def convert(tool, vdb, out, repeats, extra):
    runs, warn, cpu = [], "", []
    for _ in range(repeats):
        c0 = children_cpu()
        p = run([tool, "vdb2tet", vdb, out, "--json", "--quiet"] + extra)
        cpu.append(children_cpu() - c0)
        runs.append(json.loads(p.stdout))
        warn = p.stderr.strip()
    first = dict(runs[0])
    first["seconds"] = statistics.median(r["seconds"] for r in runs)
    # Whole-process CPU seconds (user + system): steadier than wall time on a loaded machine.
    first["cpu_seconds"] = statistics.median(cpu)
    first["peak_rss_mib"] = statistics.median(r["peak_rss_bytes"] for r in runs) / 2**20
    first["warning"] = warn
    return first


def scene_for(mesh_path, field, lo, hi, vmin, vmax):
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    extent = max(b - a for a, b in zip(lo, hi))
    r = vmax - vmin
    sigma = 4.0 / extent  # an optical depth of about 2 through the densest part
    tf = [[vmin + 0.1 * r, 0, 0, 0, 0.0],
          [vmin + 0.4 * r, 1.0, 0.6, 0.2, 0.5 * sigma],
          [vmax, 1.0, 1.0, 0.9, sigma]]
    return {"mesh": mesh_path, "field": field,
            "camera": {"eye": [centre[0] + 2.2 * extent, centre[1], centre[2]],
                       "target": centre, "up": [0, 0, 1], "fov_y": 30},
            "image": {"width": 160, "height": 160},
            "transfer_function": {"points": tf},
            "frames": {"orbit": {"center": centre, "radius": 2.2 * extent, "count": 4,
                                 "up": [0, 0, 1], "elevation_deg": 20, "fov_y": 30}}}


def render(tool, scene, tmp, tag):
    path = os.path.join(tmp, f"scene_{tag}.json")
    with open(path, "w") as f:
        json.dump(scene, f)
    pattern = os.path.join(tmp, f"img_{tag}.####.exr")
    run([tool, "render", path, "-o", pattern])
    import tetcast
    imgs = []
    for k in range(1, 5):
        imgs.append(np.asarray(tetcast.read_exr(pattern.replace("####", f"{k:04d}"))[0]))
    return imgs


def image_error(a, b):
    d = [np.abs(x.astype(np.float64) - y.astype(np.float64)) for x, y in zip(a, b)]
    return max(float(x.max()) for x in d), float(np.mean([x.mean() for x in d]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tool", required=True, help="path of the built tetcast")
    ap.add_argument("--volumes", default=DEFAULT_VOLUMES,
                    help="comma-separated kind:voxel[:edge] (example-vdb) or .vdb paths")
    ap.add_argument("--grid", default="density")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json-out")
    ap.add_argument("--plot")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="bench_vdb2tet_")
    rows = []
    for spec in a.volumes.split(","):
        if spec.endswith(".vdb"):
            vdb, name = spec, os.path.basename(spec)
        else:
            parts = spec.split(":")
            vdb, name = os.path.join(tmp, spec.replace(":", "_") + ".vdb"), spec
            gen = [a.tool, "example-vdb", vdb, "--kind", parts[0], "--voxel-size", parts[1]]
            if len(parts) > 2:
                gen += ["--edge", parts[2]]
            run(gen)
        base = ["--grid", a.grid, "--max-tets", "50000000"]
        vox_vtu = os.path.join(tmp, "voxels.vtu")
        vox = convert(a.tool, vdb, vox_vtu, a.repeats, base + ["--mode", "voxels"])
        import tetcast
        m = tetcast.load(vox_vtu)
        pts = np.asarray(m.points)
        vals = np.asarray(m.fields[a.grid])
        scene = scene_for(vox_vtu, a.grid, pts.min(0).tolist(), pts.max(0).tolist(),
                          float(vals.min()), float(vals.max()))
        ref = render(a.tool, scene, tmp, "ref")
        scene_path = os.path.join(tmp, "tf_scene.json")
        with open(scene_path, "w") as f:
            json.dump(scene, f)
        rows.append({**vox, "volume": name, "mode": "voxels", "tf": False,
                     "ratio": 1.0, "img_max": 0.0, "img_mean": 0.0})
        # The default (auto: budgeted edge collapses without a TF, none with one), then the
        # full collapse pass at 1% (--collapse on).
        runs = [(tf, tol, []) for tf in (False, True) for tol in TOLERANCES]
        runs.append((False, "1%", ["--collapse", "on"]))
        for tf, tol, more in runs:
            out = os.path.join(tmp, "adaptive.vtu")
            extra = base + ["--tolerance", tol] + more
            if tf:
                extra += ["--transfer-function", scene_path]
            r = convert(a.tool, vdb, out, a.repeats, extra)
            s = dict(scene, mesh=out)
            imax, imean = image_error(render(a.tool, s, tmp, "ada"), ref)
            rows.append({**r, "volume": name,
                         "mode": f"adaptive {tol}" + (" collapse on" if more else ""),
                         "tf": tf,
                         "ratio": vox["tets"] / r["tets"], "img_max": imax,
                         "img_mean": imean,
                         "time_ratio": r["seconds"] / vox["seconds"],
                         "cpu_ratio": r["cpu_seconds"] / vox["cpu_seconds"],
                         "rss_ratio": r["peak_rss_mib"] / vox["peak_rss_mib"]})
        print(f"done {name}", file=sys.stderr, flush=True)
    print("| volume | mode | TF | tets | voxels/this | max sample err | samples over | "
          "time s | x voxels' | CPU s | x voxels' | peak RSS MiB | x voxels' | image max "
          "| image mean |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['volume']} | {r['mode']} | {'yes' if r['tf'] else 'no'} | {r['tets']} "
              f"| **{r['ratio']:.2f}x** | {r['max_error']:.3g} ({r['measure']}) "
              f"| {r['samples_over_tolerance']} | {r['seconds']:.2f} "
              f"| {r.get('time_ratio', 1):.2f} | {r['cpu_seconds']:.2f} "
              f"| {r.get('cpu_ratio', 1):.2f} | {r['peak_rss_mib']:.0f} "
              f"| {r.get('rss_ratio', 1):.2f} | {r['img_max']:.2e} | {r['img_mean']:.2e} |")
    if a.json_out:
        with open(a.json_out, "w") as f:
            json.dump(rows, f, indent=1)
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(7, 5))
        for name in dict.fromkeys(r["volume"] for r in rows):
            for tf, mk in ((False, "o-"), (True, "s--")):
                sel = [r for r in rows if r["volume"] == name and r["tf"] == tf
                       and r["mode"] != "voxels" and "collapse on" not in r["mode"]]
                ax.plot([r["tets"] for r in sel], [max(r["img_max"], 1e-6) for r in sel], mk,
                        label=f"{name}{' + TF' if tf else ''}")
        ax.axhline(1 / 255, color="k", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("tets")
        ax.set_ylabel("max |image - voxel split's image| (4 views)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)


if __name__ == "__main__":
    main()
