#!/usr/bin/env bash
# The issue's speed target, for a quiet machine: 2 ranks x 1 thread (mpirun -np 2) against one
# process x 2 threads on bench_paper's 3.77M-tet ball at 1024^2, alternated pair by pair.
# Prints each pair's ratios (single's time / the 2 ranks' time: >= 0.85 meets the target) and
# their medians, for the frame (stats: the single process's setup + cast, the job's
# frame_seconds) and for the whole process (wall clock: launch, load, render, write), and the
# ratio of CPU seconds (user + sys of the whole job: the distribution's extra work, which a
# loaded machine does not distort as it does wall clocks).
# Usage (repository root, built with MPI): bench/mpi/quiet_check.sh
# Environment: BUILD (default build), CACHE (default /tmp/tetcast-bench-mpi; the grid is made
# there once, ~1-2 minutes, then reused), PAIRS (default 5), MODE (the 2 ranks' --mpi-mode,
# default auto: image space for this grid), SIZE (default 1024), INPUT (the 2 ranks' grid:
# pvtu, default, its 2 pieces; or vtu, the single process's file). About 2-3 minutes.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${BUILD:-$root/build}"
cache="${CACHE:-/tmp/tetcast-bench-mpi}"
pairs="${PAIRS:-5}"
mode="${MODE:-auto}"
size="${SIZE:-1024}"
input="${INPUT:-pvtu}"
tool="$build/tools/tetcast/tetcast"
py=/usr/bin/python3
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_btl_vader_single_copy_mechanism=none
mkdir -p "$cache/quiet"
vtu="$cache/ball_560000_seed2017_morton.vtu"
if [ ! -f "$vtu" ]; then
  echo "[quiet_check] generating the 3.77M-tet grid into $cache" >&2
  "$build/bench/paper/bench_paper" --grid d1 --points 560000 --order morton --cache "$cache" \
    --experiment generate >/dev/null
fi
# Uncompressed pieces, as the .vtu is (bench_paper writes raw arrays): the two processes read
# the same bytes; zlib would add ~0.5 s of CPU to the 2 ranks' load only.
pvtu="$cache/ball_560000_seed2017_morton_p2raw.pvtu"
[ -f "$pvtu" ] || "$tool" partition "$vtu" "$pvtu" --pieces 2 --no-compress --quiet
# bench_paper's camera and transfer function (bench/mpi/run_bench.py), exact, no termination.
"$py" - "$vtu" "$pvtu" "$size" "$cache/quiet" "$input" <<'PY'
import json, math, sys
vtu, pvtu, size, d = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
v = [0.62, -0.71, 0.33]; n = math.sqrt(sum(x * x for x in v))
eye = [x / n * 1.08 / math.sin(math.radians(15.0)) for x in v]
tf = [[0.0, 0.05, 0.1, 0.6, 0.4], [0.35, 0.2, 0.7, 0.4, 0.9], [0.6, 0.9, 0.8, 0.2, 1.6],
      [1.0, 1.0, 0.3, 0.1, 0.8]]
for name, mesh in (("single", vtu), ("ranks", pvtu if sys.argv[5] == "pvtu" else vtu)):
    s = {"mesh": mesh, "field": "f", "image": {"width": size, "height": size},
         "camera": {"eye": eye, "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 30.0},
         "transfer_function": {"points": tf}}
    json.dump(s, open(f"{d}/{name}.json", "w"))
PY
q="$cache/quiet"
now() { date +%s.%N; }
frame_of() {  # the frame's seconds from a stats file
  "$py" -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j.get("frame_seconds", j["setup_seconds"] + j["cast_seconds"]))' "$1"
}
echo "# $(date -u +%FT%TZ) $(uname -n), load $(cut -d' ' -f1-3 /proc/loadavg), ${size}^2, mode $mode, ranks read the $input"
echo "# pair  single_frame_s  ranks_frame_s  frame_ratio  single_wall_s  ranks_wall_s  wall_ratio  single_cpu_s  ranks_cpu_s  cpu_ratio"
fr=(); wr=(); cr=()
for i in $(seq 1 "$pairs"); do
  t0=$(now)
  /usr/bin/time -f "%U %S" -o "$q/single.cpu" "$tool" render "$q/single.json" -o "$q/single.exr" \
    --threads 2 --stats "$q/single.stats.json" --quiet
  t1=$(now)
  /usr/bin/time -f "%U %S" -o "$q/ranks.cpu" mpirun --oversubscribe --bind-to none -np 2 \
    "$tool" render "$q/ranks.json" -o "$q/ranks.exr" --threads 1 --mpi-mode "$mode" \
    --stats "$q/ranks.stats.json" --quiet
  t2=$(now)
  sf=$(frame_of "$q/single.stats.json"); rf=$(frame_of "$q/ranks.stats.json")
  sc=$(awk '{print $1 + $2}' "$q/single.cpu"); rc=$(awk '{print $1 + $2}' "$q/ranks.cpu")
  line=$("$py" -c 'import sys; a=[float(x) for x in sys.argv[1:]]; print(f"{a[0]:.3f} {a[1]:.3f} {a[0]/a[1]:.3f} {a[2]:.3f} {a[3]:.3f} {a[2]/a[3]:.3f} {a[4]:.2f} {a[5]:.2f} {a[4]/a[5]:.3f}")' \
    "$sf" "$rf" "$("$py" -c "print($t1-$t0)")" "$("$py" -c "print($t2-$t1)")" "$sc" "$rc")
  echo "$i $line"
  fr+=("$(echo "$line" | cut -d' ' -f3)"); wr+=("$(echo "$line" | cut -d' ' -f6)")
  cr+=("$(echo "$line" | cut -d' ' -f9)")
done
"$py" - "$q/ranks.stats.json" "${fr[*]}" "${wr[*]}" "${cr[*]}" <<'PY'
import json, statistics, sys
fr, wr, cr = ([float(x) for x in a.split()] for a in sys.argv[2:5])
st = json.load(open(sys.argv[1]))
print(f"median frame ratio {statistics.median(fr):.3f}, median wall ratio "
      f"{statistics.median(wr):.3f} (target >= 0.85); median CPU-seconds ratio "
      f"{statistics.median(cr):.3f} (1 = no extra work); mode {st['mpi']['mode']}, "
      f"lost rays {st['lost_rays']}")
PY
"$py" - "$build" "$q/single.exr" "$q/ranks.exr" <<'PY'
import sys
sys.path.insert(0, sys.argv[1] + "/python")
try:
    import numpy as np, tetcast
except ImportError:
    sys.exit(0)
a, b = tetcast.read_exr(sys.argv[2])[0], tetcast.read_exr(sys.argv[3])[0]
d = float(np.max(np.abs(a.astype(np.float64) - b.astype(np.float64))))
print(f"image: max abs difference from the single process {d:.3g}, bit-identical {bool((a == b).all())}")
PY
