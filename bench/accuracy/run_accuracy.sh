#!/bin/sh
# Runs bench_accuracy and plots its CSV.
#   bench/accuracy/run_accuracy.sh BUILD_DIR OUT_DIR [bench_accuracy options]
# e.g. bench/accuracy/run_accuracy.sh build docs/accuracy --size 256 --runs 3
set -eu
if [ $# -lt 2 ]; then
    echo "usage: $0 BUILD_DIR OUT_DIR [bench_accuracy options]" >&2
    exit 2
fi
build=$1
out=$2
shift 2
here=$(dirname "$0")
mkdir -p "$out"
"$build/bench/accuracy/bench_accuracy" --out "$out" "$@"
/usr/bin/python3 "$here/plot_accuracy.py" "$out/accuracy.csv" "$out/accuracy.png"
echo "wrote $out/accuracy.csv, accuracy.md, accuracy.png"
