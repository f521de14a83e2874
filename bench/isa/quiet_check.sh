#!/usr/bin/env bash
# The ISA speed targets (docs/isa.md), measured with alternating pairs (about 4 minutes on a quiet 2-core
# machine; run it when the machine is quiet). Prints medians of per-pair ratios:
#   1. forced avx2 / avx512 speed (lanes): in one process, `bench --isas avx2,avx512` renders at
#      the two levels in turn, so each repeat is a pair (target >= 0.9);
#   2. sse4 lanes / sse4 group speed (target >= 1);
#   3. portable default build / TETCAST_NATIVE=ON build speed (lanes): alternating processes
#      (target >= 0.97).
# Each on the 4M-tet box at 512^2 and 1024^2, 2 threads; 1 and 3 also on ELEPHANT if given.
#
# usage: bench/isa/quiet_check.sh [ELEPHANT.vtu]
#   ELEPHANT: a 4M-tet elephant, made once (TetGen, a few minutes) with
#     tetcast mesh2tet elephant.off elephant_4m.vtu --target-tets 4000000 --analytic noise
# Environment: TETCAST_BUILD_DIR (portable build, default build/), NATIVE_BUILD_DIR (default
# build-native/: configured with -DTETCAST_NATIVE=ON and built here if it has no tetcast; that
# build is not part of the 4 minutes), PAIRS (alternating process pairs for 3, default 3 on the
# box, 2 on the elephant), REPEAT (in-process pairs for 1, default 4), TETS (the box's size,
# default 4000000; smaller for a smoke run of the script itself).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
portable_dir="${TETCAST_BUILD_DIR:-$root/build}"
native_dir="${NATIVE_BUILD_DIR:-$root/build-native}"
P="$portable_dir/tools/tetcast/tetcast"
N="$native_dir/tools/tetcast/tetcast"
elephant="${1:-}"
pairs="${PAIRS:-3}"
repeat="${REPEAT:-4}"
tets="${TETS:-4000000}"
py=/usr/bin/python3
[ -x "$P" ] || { echo "quiet_check: no portable build at $P (scripts/build.sh)" >&2; exit 1; }
[ -z "$elephant" ] || [ -f "$elephant" ] || { echo "quiet_check: no file $elephant" >&2; exit 1; }
if [ ! -x "$N" ]; then
    echo "quiet_check: building the TETCAST_NATIVE=ON build in $native_dir (once)" >&2
    cmake -S "$root" -B "$native_dir" -DCMAKE_BUILD_TYPE=Release -DTETCAST_NATIVE=ON \
        -DPython_EXECUTABLE=/usr/bin/python3 >/dev/null
    cmake --build "$native_dir" --target tetcast -j "$(nproc)" >/dev/null
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
meshes=("--tets $tets")
[ -n "$elephant" ] && meshes+=("--mesh $elephant")
common=(--sizes 512,1024 --threads 2 --methods lanes)

# ratio.py MODE A/B FILE...: per (mesh, size), the median over pairs of speed(A) / speed(B), by
# wall-clock cast seconds and by the process's CPU seconds per render. MODE levels: in-process
# rows of two levels, paired by repeat; methods: in-process rows of two methods; processes: the
# files alternate A, B, A, B, ...
cat >"$tmp/ratio.py" <<'PY'
import json, sys, collections
mode, label, files = sys.argv[1], sys.argv[2], sys.argv[3:]
a, b = label.split("/")
def median(v):
    v = sorted(v); n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])
ratios = {"wall": collections.defaultdict(list), "cpu": collections.defaultdict(list)}
keys = {"wall": "cast_seconds_each", "cpu": "render_cpu_seconds_each"}
def pair(kind, key, ta, tb):
    ratios[kind][key].extend(y / x for x, y in zip(ta, tb))
if mode in ("levels", "methods"):
    tag = "isa" if mode == "levels" else "method"
    for f in files:
        by = collections.defaultdict(dict)
        for r in json.load(open(f)):
            by[(r["mesh"], r["width"])][r[tag]] = r
        for key, rows in by.items():
            for kind, k in keys.items():
                if k in rows[a]:
                    pair(kind, key, rows[a][k], rows[b][k])
else:
    for fa, fb in zip(files[0::2], files[1::2]):
        ra = {(r["mesh"], r["width"]): r for r in json.load(open(fa))}
        rb = {(r["mesh"], r["width"]): r for r in json.load(open(fb))}
        for key in ra:
            pair("wall", key, [ra[key]["cast_seconds_median"]], [rb[key]["cast_seconds_median"]])
            k = keys["cpu"]
            if k in ra[key] and k in rb[key]:
                pair("cpu", key, [median(ra[key][k])], [median(rb[key][k])])
for kind in ("wall", "cpu"):
    for (mesh, width), v in sorted(ratios[kind].items()):
        print(f"  {label:16s} {kind:4s} {mesh:18s} {width:5d}^2  median {median(v):.3f}  "
              f"pairs {' '.join(f'{x:.3f}' for x in v)}")
PY

echo "1. forced avx2 / avx512 speed, lanes (in-process pairs; target >= 0.9)"
i=0
for mesh in "${meshes[@]}"; do
    # shellcheck disable=SC2086
    "$P" bench $mesh "${common[@]}" --isas avx2,avx512 --repeat "$repeat" \
        --json "$tmp/levels$i.json" >/dev/null
    $py "$tmp/ratio.py" levels avx2/avx512 "$tmp/levels$i.json"
    i=$((i + 1))
done

echo "2. sse4: lanes / group speed (target >= 1)"
"$P" --isa sse4 bench --tets "$tets" --sizes 512 --threads 2 --methods lanes,group --repeat 1 \
    --json "$tmp/sse4.json" >/dev/null
$py "$tmp/ratio.py" methods lanes/group "$tmp/sse4.json"

echo "3. portable default / TETCAST_NATIVE=ON speed, lanes (alternating processes; target >= 0.97)"
i=0
for mesh in "${meshes[@]}"; do
    n=$pairs
    [ "$i" -gt 0 ] && [ -z "${PAIRS:-}" ] && n=2
    files=()
    for k in $(seq "$n"); do
        # Alternate which goes first, so neither always runs on a machine the other warmed.
        if [ $((k % 2)) -eq 1 ]; then order="P N"; else order="N P"; fi
        for side in $order; do
            bin=$P; [ "$side" = N ] && bin=$N
            # shellcheck disable=SC2086
            "$bin" bench $mesh "${common[@]}" --repeat 1 --json "$tmp/pn$i-$k-$side.json" >/dev/null
        done
        files+=("$tmp/pn$i-$k-P.json" "$tmp/pn$i-$k-N.json")
    done
    $py "$tmp/ratio.py" processes portable/native "${files[@]}"
    i=$((i + 1))
done
