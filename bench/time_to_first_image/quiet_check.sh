#!/usr/bin/env bash
# The time-to-first-image wall-clock targets (docs/time-to-first-image.md), for a quiet machine (about 3 to 4 minutes on 2 cores):
#   - the whole `tetcast render` process / its render time (time_split.render_seconds: setup and
#     cast), 3.8M- and 40M-tet box grids (zlib .vtu, `tetcast bench`'s grid), 1024^2, lanes,
#     2 threads, runs alternating between the grids, medians of per-run ratios; peak RSS per tet;
#   - validation + adjacency at 40M tets, 2 threads / 1 thread (bench_topology, medians);
#   - the readers: raw appended .vtu GB/s from the page cache, zlib .vtu 2 threads / 1
#     (bench_io_load, 3.8M tets, medians of pairs).
# The grids are written once to $TTFI_DIR (default /tmp/tetcast_ttfi) by the Python module.
#   bench/time_to_first_image/quiet_check.sh [build dir = build] [runs = 3]
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
RUNS=${2:-3}
DIR=${TTFI_DIR:-/tmp/tetcast_ttfi}
mkdir -p "$DIR"
cmake --build "$BUILD" --target tetcast tetcast_python bench_topology bench_io_load >/dev/null 2>&1 ||
    cmake --build "$BUILD" --target tetcast bench_topology bench_io_load >/dev/null
PY=/usr/bin/python3
export PYTHONPATH="$BUILD/python${PYTHONPATH:+:$PYTHONPATH}"
for n in 3800000 40000000; do
    [ -s "$DIR/box_$n.vtu" ] && continue
    echo "writing the $n-tet grid to $DIR/box_$n.vtu"
    $PY - "$DIR/box_$n.vtu" "$n" <<PYEOF
import sys
sys.path.insert(0, "$ROOT/bench/vtk")
import vtk_baseline
vtk_baseline.make_grid(sys.argv[1] + ".tmp.vtu", int(sys.argv[2]))
import os
os.replace(sys.argv[1] + ".tmp.vtu", sys.argv[1])
PYEOF
done

$PY - "$BUILD/tools/tetcast/tetcast" "$DIR" "$RUNS" <<'PYEOF'
import json, os, re, statistics, subprocess, sys
tool, d, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
# The view and transfer function of bench/vtk (vtk_baseline.view / tf_points) for these grids:
# bounds [-1, 1]^3, field f in [0.1, 0.9] (rounded as the scene is written).
import math
lo, hi = [-1.0] * 3, [1.0] * 3
c = [0.0, 0.0, 0.0]
r = math.dist(lo, hi)
eye = [c[0] + 0.9 * r, c[1] - 1.3 * r, c[2] + 0.7 * r]
s = 2.0 / r
rows = {}
for n in (3800000, 40000000):
    mesh = os.path.join(d, f"box_{n}.vtu")
    info = os.path.join(d, f"box_{n}.json")
    if not os.path.exists(info):  # the field's range and the tets, once per grid
        import tetcast
        m = tetcast.load(mesh)
        with open(info, "w") as fh:
            json.dump({"lo": float(m.fields["f"].min()), "hi": float(m.fields["f"].max()),
                       "tets": len(m.tets)}, fh)
        del m
    with open(info) as fh:
        g = json.load(fh)
    a, b, nt = g["lo"], g["hi"], g["tets"]
    tf = [[a, 0.1, 0.3, 0.9, 0.5 * s], [a + 0.5 * (b - a), 0.9, 0.7, 0.2, 1.5 * s],
          [b, 1.0, 0.2, 0.1, 2.5 * s]]
    scene = {"mesh": mesh, "field": "f",
             "camera": {"eye": eye, "target": c, "up": [0, 0, 1], "fov_y": 28.0},
             "image": {"width": 1024, "height": 1024},
             "transfer_function": {"points": tf}, "render": {"method": "lanes", "threads": 2}}
    with open(os.path.join(d, f"scene_{n}.json"), "w") as fh:
        json.dump(scene, fh)
    rows[n] = {"tets": nt, "runs": []}
for run in range(runs):
    for n in rows:
        sp, st = os.path.join(d, f"scene_{n}.json"), os.path.join(d, f"stats_{n}.json")
        p = subprocess.run(["/usr/bin/time", "-v", tool, "render", sp, "-o",
                            os.path.join(d, f"out_{n}.exr"), "--stats", st, "--quiet"],
                           capture_output=True, text=True)
        if p.returncode:
            sys.exit(p.stderr[-2000:])
        h, m_, sec = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (?:(\d+):)?(\d+):([\d.]+)",
                               p.stderr).groups()
        wall = int(h or 0) * 3600 + int(m_) * 60 + float(sec)
        rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1)) * 1024
        cpu = sum(float(re.search(k + r" time \(seconds\): ([\d.]+)", p.stderr).group(1))
                  for k in ("User", "System"))
        split = json.load(open(st))["time_split"]
        rows[n]["runs"].append({"wall": wall, "cpu": cpu, "rss": rss, "split": split})
        print(f"run {run + 1}, {rows[n]['tets']} tets: wall {wall:.2f} s, CPU {cpu:.2f} s, render "
              f"{split['render_seconds']:.2f} s, peak RSS {rss / 1e6:.0f} MB", flush=True)
print("\n| grid | whole process / render (target) | wall s | render s | CPU s | peak RSS B/tet | split (medians, s) |")
print("|---|---:|---:|---:|---:|---:|---|")
for n, row in rows.items():
    rs, nt = row["runs"], row["tets"]
    ratio = statistics.median(x["wall"] / x["split"]["render_seconds"] for x in rs)
    med = lambda k: statistics.median(x[k] for x in rs)
    split = ", ".join(f"{k.replace('_seconds', '')} {statistics.median(x['split'][k] for x in rs):.2f}"
                      for k in rs[0]["split"])
    target = "1.8" if n < 10**7 else "2.5"
    print(f"| {nt} tets | {ratio:.2f}x (<= {target}x) | {med('wall'):.2f} | "
          f"{statistics.median(x['split']['render_seconds'] for x in rs):.2f} | {med('cpu'):.2f} | "
          f"{med('rss') / nt:.1f} (<= 80) | {split} |")
PYEOF

echo
echo "validation + adjacency at 40M tets (bench_topology, medians of 3):"
"$BUILD/bench/topology/bench_topology" 4.1e7 3.9e7 3 0 | tee "$DIR/topology.md" | sed -n 3,4p
awk -F'|' 'NR==3 {one=$4} NR==4 {two=$4; c=$5; m=$6} END {
    printf "2 threads / 1 thread: %.2fx (target >= 1.7x); %s Mtets/s on 2 threads (target >= 30)\n",
           one / two, m }' "$DIR/topology.md"

echo
echo "readers (bench_io_load, 3.8M tets, page cache, medians of 3 pairs):"
"$BUILD/bench/io_load/bench_io_load" 86 "$DIR" 3 | tee "$DIR/io_load.md" | grep -E "raw|zlib"
awk -F'|' '/appended raw/ {printf "raw appended .vtu: %.2f GB/s on 2 threads (target >= 1)\n", $9 / 1000}
           /appended zlib/ {printf "zlib .vtu: 2 threads / 1 thread %s (target >= 1.8x)\n", $10}' \
    "$DIR/io_load.md"
