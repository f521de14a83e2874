#!/usr/bin/env bash
# The sanitizer run: an ASan+UBSan build of the library, tools, Python module and
# tests in build-asan/ (or $TETCAST_ASAN_BUILD_DIR), then the whole test suite under it.
# Idempotent: setup.sh installs nothing when the packages are there, and a second run only
# rebuilds what changed. Extra arguments go to CMake's configure step.
#
# Any sanitizer report fails the test that triggered it (halt_on_error, exit 1 from the
# runtime). Third-party findings are suppressed in scripts/sanitizers/*.supp, one reason each.
# The Python tests run with the ASan runtime preloaded and without leak detection
# (tests/python/CMakeLists.txt); the mpirun-launched ranks unwind malloc's stacks in full
# (tests/mpi/CMakeLists.txt); IsaQemu skips (qemu-user cannot run an ASan tool).
# docs/robustness.md, "Sanitizers in CI", says which tests run how.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${TETCAST_ASAN_BUILD_DIR:-$root/build-asan}"
supp="$root/scripts/sanitizers"
t0=$(date +%s)

"$root/scripts/setup.sh"

# Benchmarks and examples are not part of the suite; leaving them out saves a third of the
# build. -O1, as the sanitizers' documentation advises: -O3 with ASan+UBSan compiles 3x slower.
TETCAST_BUILD_DIR="$build" "$root/scripts/build.sh" \
  -DTETCAST_SANITIZE=address,undefined \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" -DCMAKE_C_FLAGS_RELEASE="-O1 -DNDEBUG" \
  -DTETCAST_BUILD_BENCH=OFF -DTETCAST_BUILD_EXAMPLES=OFF "$@"
t1=$(date +%s)

# Every process the tests start (the tool, mpirun's ranks, python) inherits these.
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=0:${ASAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp:${UBSAN_OPTIONS:-}"

cd "$build"
# The sanitized suite runs 2-5x slower than the release one: a longer per-test limit.
ctest --output-on-failure -j "$(nproc)" --timeout 900
t2=$(date +%s)

# The fuzz harnesses' replays ran above (ctest label fuzz); libFuzzer itself needs its own
# clang build: scripts/fuzz.sh (docs/fuzzing.md).

echo "sanitize: build $((t1 - t0)) s, tests $((t2 - t1)) s, total $((t2 - t0)) s"
