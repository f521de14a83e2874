#!/usr/bin/env bash
# The time target of vdb2tet's adaptive mode (at most twice the voxel split's time), on a quiet
# machine: per volume, alternating pairs (voxel split, adaptive 1%) and (voxel split, adaptive 1%
# with the bench's transfer function), and (voxel split, adaptive 1% --collapse on: the full
# edge-collapse pass, beyond the default's budget), the median of the per-pair ratios of
# whole-process wall time and of the in-process conversion time ("seconds" of --json). About 3-4
# minutes with 3 pairs.
#
#   bench/vdb2tet/quiet_check.sh [build/tools/tetcast/tetcast] [mantaflow_smoke_0190.vdb] [pairs]
set -euo pipefail
tool="${1:-build/tools/tetcast/tetcast}"
extra="${2:-}"
pairs="${3:-3}"
here="$(cd "$(dirname "$0")" && pwd)"
export PYTHONPATH="$(cd "$(dirname "$tool")/../.." && pwd)/python:$here${PYTHONPATH:+:$PYTHONPATH}"
exec /usr/bin/python3 - "$tool" "$extra" "$pairs" <<'EOF'
import json, os, statistics, subprocess, sys, tempfile, time

import numpy
import tetcast
import run_bench

tool, extra, pairs = sys.argv[1], sys.argv[2], int(sys.argv[3])
tmp = tempfile.mkdtemp(prefix="vdb2tet_quiet_")
vols = []
for kind in ("smoke", "blobs", "cloud"):
    path = os.path.join(tmp, kind + ".vdb")
    subprocess.run([tool, "example-vdb", path, "--kind", kind, "--voxel-size", "0.03"],
                   check=True, stdout=subprocess.DEVNULL)
    vols.append((kind + ":0.03", path))
if extra:
    vols.append((os.path.basename(extra), extra))


def convert(vdb, args):
    t0 = time.perf_counter()
    p = subprocess.run([tool, "vdb2tet", vdb, os.path.join(tmp, "out.vtu"), "--grid", "density",
                        "--json", "--quiet", "--max-tets", "50000000"] + args,
                       check=True, stdout=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    return wall, json.loads(p.stdout)


print("| volume | adaptive | tets | wall ratio (median of %d pairs) | conversion ratio |" % pairs)
print("|---|---|---|---|---|")
for name, vdb in vols:
    # The bench's scene (run_bench.py): transparent over the lowest 10% of the value range.
    _, vox = convert(vdb, ["--mode", "voxels"])
    m = tetcast.load(os.path.join(tmp, "out.vtu"))
    pts, vals = numpy.asarray(m.points), numpy.asarray(m.fields["density"])
    scene = os.path.join(tmp, "scene.json")
    with open(scene, "w") as f:
        json.dump(run_bench.scene_for("unused.vtu", "density", pts.min(0).tolist(),
                                      pts.max(0).tolist(), float(vals.min()),
                                      float(vals.max())), f)
    for label, args in (("1%", ["--tolerance", "1%"]),
                        ("1% + TF", ["--tolerance", "1%", "--transfer-function", scene]),
                        ("1% --collapse on", ["--tolerance", "1%", "--collapse", "on"])):
        walls, convs, tets = [], [], 0
        for _ in range(pairs):
            wv, jv = convert(vdb, ["--mode", "voxels"])
            wa, ja = convert(vdb, args)
            walls.append(wa / wv)
            convs.append(ja["seconds"] / jv["seconds"])
            tets = ja["tets"]
        print(f"| {name} | {label} | {tets} | {statistics.median(walls):.2f} "
              f"| {statistics.median(convs):.2f} |", flush=True)
EOF
