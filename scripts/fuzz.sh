#!/usr/bin/env bash
# scripts/fuzz.sh [--seconds N] [--jobs J] [--build-only | --report] [HARNESS...]
#
# The libFuzzer runs (docs/fuzzing.md): configures a clang build with TETCAST_FUZZ=ON
# (ASan + UBSan + libFuzzer) in build-fuzz/ (or $TETCAST_FUZZ_BUILD_DIR), builds the harnesses,
# writes the seed corpora with fuzz_make_seeds, then runs each harness (all by default: vtu vtk
# tetgen scene exr off ply obj stl vdb) for N seconds (default 60), J at a time (default 1),
# with -rss_limit_mb=2048 -timeout=30 and the harness's -max_len. New inputs go to
# build-fuzz/fuzz/work/<harness>, findings to build-fuzz/fuzz/artifacts/<harness>-*, logs to
# build-fuzz/fuzz/logs/<harness>.log. Prints per harness: executions, coverage (edges and
# features), corpus size, findings. Exit status 1 if any harness had a finding. --report
# prints that table again from the last run's logs (nothing built or run).
# Only what the harnesses link is built, for this machine (TETCAST_NATIVE: the render kernels
# once, not per level). Extra CMake arguments: $TETCAST_FUZZ_CMAKE_ARGS (e.g. ccache launchers).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${TETCAST_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds=60 jobs=1 buildOnly=0 reportOnly=0 want=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --build-only) buildOnly=1; shift ;;
    --report) reportOnly=1; shift ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) want+=("$1"); shift ;;
  esac
done
cc="$(command -v clang-14 || command -v clang || true)"
cxx="$(command -v clang++-14 || command -v clang++ || true)"
if [ -z "$cxx" ]; then
  echo "fuzz.sh: clang not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 2
fi
fz="$build/fuzz"
if [ "$reportOnly" -eq 0 ]; then
gen=()
command -v ninja >/dev/null && [ ! -f "$build/Makefile" ] && gen=(-G Ninja)
# shellcheck disable=SC2086
cmake -S "$root" -B "$build" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" -DTETCAST_FUZZ=ON \
  -DTETCAST_BUILD_TESTS=OFF -DTETCAST_BUILD_TOOLS=OFF -DTETCAST_BUILD_BENCH=OFF \
  -DTETCAST_BUILD_PYTHON=OFF -DTETCAST_BUILD_EXAMPLES=OFF -DTETCAST_WITH_MPI=OFF \
  -DTETCAST_WITH_TETGEN=OFF -DTETCAST_NATIVE=ON ${TETCAST_FUZZ_CMAKE_ARGS:-} >/dev/null
fi
all=()
while read -r name maxlen; do all+=("$name"); declare "maxlen_$name=$maxlen"; done < "$fz/harnesses.txt"
[ ${#want[@]} -gt 0 ] || want=("${all[@]}")
targets=(fuzz_make_seeds)
for h in "${want[@]}"; do
  v="maxlen_$h"
  [ -n "${!v:-}" ] || { echo "fuzz.sh: no harness '$h' (have: ${all[*]})" >&2; exit 2; }
  targets+=("fuzz_$h")
done
if [ "$reportOnly" -eq 0 ]; then
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"
[ "$buildOnly" -eq 0 ] || exit 0
"$fz/fuzz_make_seeds" "$fz/corpus" "${want[@]}"
mkdir -p "$fz/artifacts" "$fz/logs"

run_one() {
  local h="$1" v="maxlen_$1" inputs=("$fz/corpus/$1")
  [ -d "$root/tests/data/fuzz_regressions/$h" ] && inputs+=("$root/tests/data/fuzz_regressions/$h")
  mkdir -p "$fz/work/$h"
  rm -f "$fz/artifacts/$h-"*
  local rc=0
  ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}" \
  LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/fuzz/lsan.supp}" "$fz/fuzz_$h" -max_total_time="$seconds" \
    -rss_limit_mb=2048 -timeout=30 -max_len="${!v}" -print_final_stats=1 \
    -artifact_prefix="$fz/artifacts/$h-" "$fz/work/$h" "${inputs[@]}" >"$fz/logs/$h.log" 2>&1 || rc=$?
  echo "$rc" >"$fz/logs/$h.rc"
}

running=0
for h in "${want[@]}"; do
  run_one "$h" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
done
wait || true
fi

status=0
printf '%-8s %10s %8s %8s %12s %9s  %s\n' harness execs cov ft corpus findings result
for h in "${want[@]}"; do
  log="$fz/logs/$h.log"
  rc="$(cat "$fz/logs/$h.rc")"
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  last="$(grep -E '^#[0-9]+' "$log" | grep -E ' cov: ' | tail -1 || true)"
  cov="$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")"
  ft="$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")"
  corp="$(sed -n 's/.* corp: \([0-9]*\/[0-9]*[a-zA-Z]*\).*/\1/p' <<<"$last")"
  found="$(find "$fz/artifacts" -name "$h-*" -type f | wc -l)"
  result=clean
  if [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    result="FINDING (exit $rc; $(grep -m1 -E '^==[0-9]+==ERROR|^==fuzz== ERROR|SUMMARY:|ERROR: libFuzzer' "$log" | cut -c1-80))"
    status=1
  fi
  printf '%-8s %10s %8s %8s %12s %9s  %s\n' "$h" "${execs:-?}" "${cov:-?}" "${ft:-?}" \
    "${corp:-?}" "$found" "$result"
done
echo "logs: $fz/logs, findings: $fz/artifacts"
exit "$status"
