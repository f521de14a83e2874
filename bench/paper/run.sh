#!/usr/bin/env bash
# Reproduces the measurements of Kim 2017 (figures 1 and 3, memory, thread scaling) with
# bench_paper and draws them into docs/paper (CSV, PNG, summary.md).
#
# Usage: bench/paper/run.sh [--quick | --full] [--no-large] [--force]
#   (default)   d1 (560K points, 3.77M tets) and d2 (3M points, ~20M tets) at 256x256, fewer
#               slot counts and methods, and d3's memory (6.2M points, 41.9M tets): what a
#               loaded 2-core machine does in about 45 minutes
#   --full      the paper's configuration: 1024x1024, all 11 slot counts, d2 swept as d1
#   --quick     a 20K-point grid at 128x128, few slot counts (a minute or two): checks the chain
#   --no-large  skip the large grids (d2, d3)
#   --key       the run summary.md is written from (files key_*): d1's Figure 1 at 256 (vf,
#               index, group; 1 thread), bunyk, group (32 slots) and lanes side by side at 256,
#               512 and 1024, group's and lanes' thread scaling at 1024, d1 1024 without exit
#               hints, d1's memory per method, and d2 and d3 (6.2M points, 41.9M tets) at 256
#               unless --no-large (about 15 minutes with --no-large; d3's TetGen run needs
#               14.4 GiB)
#   --force     redo every step (otherwise a step whose CSV exists is skipped, so an
#               interrupted run resumes)
# Environment: BUILD (build dir, default build-paper), BIN (the bench_paper to run), CACHE (grid cache, /tmp/tetcast-bench),
#   OUT (default docs/paper), D1_POINTS (560000), D2_POINTS (3000000), D3_POINTS (6200000),
#   SIZE (256; 1024 with --full), RUNS (3).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${BUILD:-$ROOT/build-paper}
BIN=${BIN:-$BUILD/bench/paper/bench_paper}
CACHE=${CACHE:-/tmp/tetcast-bench}
OUT=${OUT:-$ROOT/docs/paper}
RUNS=${RUNS:-3}
QUICK=0
FULL=0
LARGE=1
FORCE=0
KEY=0
for a in "$@"; do
    case $a in
        --quick) QUICK=1 ;;
        --full) FULL=1 ;;
        --no-large) LARGE=0 ;;
        --force) FORCE=1 ;;
        --key) KEY=1 ;;
        *) echo "usage: $0 [--quick | --full | --key] [--no-large] [--force]" >&2; exit 2 ;;
    esac
done
[[ -x $BIN ]] || { echo "$BIN not built: cmake --build $BUILD --target bench_paper" >&2; exit 1; }

ALL_SLOTS=1,2,4,8,16,32,64,128,256,512,1024
if ((QUICK)); then
    OUT=${OUT}/quick
    D1_POINTS=${D1_POINTS:-20000}
    SIZE=${SIZE:-128}
    FIG1_SLOTS=1,16,32,1024
    FIG3_SLOTS=16,32
    D2_SLOTS=32
    LARGE=0
elif ((FULL)); then
    D1_POINTS=${D1_POINTS:-560000}
    SIZE=${SIZE:-1024}
    FIG1_SLOTS=$ALL_SLOTS
    FIG3_SLOTS=$ALL_SLOTS
    D2_SLOTS=$ALL_SLOTS
else
    D1_POINTS=${D1_POINTS:-560000}
    SIZE=${SIZE:-256}
    FIG1_SLOTS=1,4,16,32,64,256,1024
    FIG3_SLOTS=16,32,64,256
    D2_SLOTS=32
fi
D2_POINTS=${D2_POINTS:-3000000}
D3_POINTS=${D3_POINTS:-6200000}
mkdir -p "$OUT"

# step CSV ARGS...: runs bench_paper ARGS --csv CSV unless CSV exists (and no --force).
# Every call names the image size once (CLI11 refuses an option given twice).
step() {
    local csv=$1
    shift
    if ((!FORCE)) && [[ -s $csv ]]; then
        echo "[run.sh] $csv exists, skipped" >&2
        return
    fi
    echo "step $(basename "$csv"): start $(date -u +%TZ), load average $(cut -d' ' -f1-3 /proc/loadavg)" \
        >> "$OUT/machine.txt"
    "$BIN" --cache "$CACHE" "$@" --csv "$csv"
}

# machine.txt describes the run the CSVs come from: a forced run starts it afresh, a resumed
# one appends.
((FORCE)) && : > "$OUT/machine.txt"
{
    echo "date: $(date -u +%FT%TZ)"
    echo "command: BIN=$BIN OUT=$OUT RUNS=$RUNS bench/paper/run.sh $*"
    echo "cpu: $(lscpu | sed -n 's/^Model name: *//p') x $(nproc)"
    echo "memory: $(free -g | awk '/Mem:/{print $2}') GiB"
    echo "load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "commit: $(git -C "$ROOT" rev-parse --short HEAD)"
    echo "lib/ at: $(git -C "$ROOT" log -1 --format='%h %cs' -- lib) (the last commit that changed the renderer)"
    echo "uncommitted lib/ and bench/ diff: $(git -C "$ROOT" diff HEAD -- lib bench | wc -l) lines"
    echo "binary: $BIN ($(stat -c %y "$BIN"))"
} >> "$OUT/machine.txt"

if ((KEY)); then
    # One run, every method side by side in one process (ratios within a process are what a
    # loaded machine leaves comparable): summary.md is written from these files alone.
    D1=(--grid d1 --points "$D1_POINTS")
    step "$OUT/key_d1_generate.csv" "${D1[@]}" --experiment generate --order morton
    # Figure 1 in the paper's lookup stream (no exit hints), 1 thread: the counts repeat exactly.
    step "$OUT/key_d1_fig1_256.csv" "${D1[@]}" --size 256 --exit-hints 0 --experiment fig1 \
        --methods vf,index,group --slots 1,16,32,64,1024
    # The same with the paper's direct-mapped buffer: with 16 ways a 16-slot buffer is one set,
    # so the hash picks no slot and cannot matter.
    step "$OUT/key_d1_fig1_256_ways1.csv" "${D1[@]}" --size 256 --exit-hints 0 --ways 1 \
        --experiment fig1 --methods vf,index,group --slots 16,32
    for size in 256 512 1024; do
        step "$OUT/key_d1_fig3_$size.csv" "${D1[@]}" --runs "$RUNS" --size $size \
            --experiment fig3 --methods bunyk,group,lanes --slots 32
    done
    # Thread scaling where the buffer matters most (1024^2: the target is 2 threads >= 1.8x one).
    step "$OUT/key_d1_scaling_1024.csv" "${D1[@]}" --runs 1 --size 1024 \
        --experiment scaling --methods group,lanes
    # The paper's lookup stream: group without exit hints (the hit ratio the paper defines),
    # against bunyk again in the same run.
    step "$OUT/key_d1_fig3_1024_nohints.csv" "${D1[@]}" --runs "$RUNS" --size 1024 \
        --exit-hints 0 --experiment fig3 --methods bunyk,group --slots 32
    # Whole-process peak RSS: one method per process (peak RSS is process-wide and monotone).
    for m in none bunyk group lanes; do
        step "$OUT/key_d1_memory_$m.csv" "${D1[@]}" --size 256 --experiment memory --only "$m"
    done
    if ((LARGE)); then
        step "$OUT/key_d2_fig3_256.csv" --grid d2 --points "$D2_POINTS" --runs "$RUNS" --size 256 \
            --experiment fig3 --methods bunyk,group,lanes --slots 32
        # The paper's dataset 2 at full size (41.9M tets; TetGen about 90 s, 14.4 GiB peak).
        step "$OUT/key_d3_fig3_256.csv" --grid d3 --points "$D3_POINTS" --runs "$RUNS" --size 256 \
            --experiment fig3 --methods bunyk,group,lanes --slots 32
    fi
    echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/machine.txt"
    /usr/bin/python3 "$ROOT/bench/paper/plot.py" "$OUT"
    exit 0
fi

# Grid d1 (the paper's dataset 1: 3.77M tets), Morton order.
D1=(--grid d1 --points "$D1_POINTS" --runs "$RUNS" --size "$SIZE")
step "$OUT/d1_generate_tetgen.csv" "${D1[@]}" --experiment generate --order tetgen
step "$OUT/d1_generate_morton.csv" "${D1[@]}" --experiment generate --order morton
step "$OUT/d1_fig1.csv" "${D1[@]}" --experiment fig1 --slots "$FIG1_SLOTS"
if ((FULL)); then
    step "$OUT/d1_fig3.csv" "${D1[@]}" --experiment fig3 --slots "$FIG3_SLOTS"
    SCALING=bunyk,group
    MEMORY="none bunyk vf index group"
else
    # vf's hit ratio stays near 0 at every size (fig1), so one slot count times it.
    step "$OUT/d1_fig3.csv" "${D1[@]}" --experiment fig3 --methods bunyk,group --slots "$FIG3_SLOTS"
    step "$OUT/d1_fig3_vf.csv" "${D1[@]}" --experiment fig3 --methods vf --slots 32
    SCALING=group
    MEMORY="none bunyk group"
fi
step "$OUT/d1_scaling.csv" "${D1[@]}" --experiment scaling --methods "$SCALING"
# Beyond the paper: TetGen's own order against Morton order.
step "$OUT/d1_fig3_tetgen.csv" "${D1[@]}" --order tetgen --experiment fig3 --methods bunyk,group --slots 32
for m in $MEMORY; do
    step "$OUT/d1_memory_$m.csv" "${D1[@]}" --experiment memory --only "$m"
done

if ((LARGE)); then
    # Grid d2 (the paper's dataset 2 has 41.9M tets; see summary.md for what fits here).
    D2=(--grid d2 --points "$D2_POINTS" --runs "$RUNS" --size "$SIZE")
    step "$OUT/d2_generate_morton.csv" "${D2[@]}" --experiment generate --order morton
    if ((FULL)); then
        step "$OUT/d2_fig1.csv" "${D2[@]}" --experiment fig1 --slots "$D2_SLOTS"
        step "$OUT/d2_fig3.csv" "${D2[@]}" --experiment fig3 --slots "$D2_SLOTS"
    else
        step "$OUT/d2_fig3.csv" "${D2[@]}" --experiment fig3 --methods bunyk,group --slots 32
    fi
    for m in bunyk group; do
        step "$OUT/d2_memory_$m.csv" "${D2[@]}" --experiment memory --only "$m"
    done
    # Grid d3: the paper's dataset 2 at full size, memory only (its render times are a key step).
    for m in bunyk group; do
        step "$OUT/d3_memory_$m.csv" --grid d3 --points "$D3_POINTS" --runs "$RUNS" --size "$SIZE" \
            --experiment memory --only "$m"
    done
fi

if ((!QUICK && !FULL)); then
    # A larger image: more rays per face, so more reuse for every buffer (bunyk's hit ratio is
    # the ceiling); the paper recommends 16-64 slots.
    step "$OUT/d1_fig1_512.csv" --grid d1 --points "$D1_POINTS" --size 512 --experiment fig1 --slots 32
    step "$OUT/d1_fig3_512.csv" --grid d1 --points "$D1_POINTS" --runs "$RUNS" --size 512 \
        --experiment fig3 --methods bunyk,group --slots 32
    # The paper's image size, group against bunyk only (about 1 min a frame here).
    step "$OUT/d1_fig1_1024.csv" --grid d1 --points "$D1_POINTS" --size 1024 --experiment fig1 \
        --methods group --slots 32
    step "$OUT/d1_fig3_1024.csv" --grid d1 --points "$D1_POINTS" --runs "$RUNS" --size 1024 \
        --experiment fig3 --methods bunyk,group --slots 32
fi

echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/machine.txt"
/usr/bin/python3 "$ROOT/bench/paper/plot.py" "$OUT"
