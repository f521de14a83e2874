#!/usr/bin/env bash
# CPU seconds (user + system, whole process, /usr/bin/time) of the voxel split against an
# adaptive conversion, in alternating pairs: the medians, the median of the per-pair ratios and
# the adaptive mesh's tets. CPU time is steadier than wall time on a loaded machine.
#
#   bench/vdb2tet/cpu_pairs.sh TOOL VDB PAIRS [adaptive vdb2tet options...]
#   e.g. bench/vdb2tet/cpu_pairs.sh build/tools/tetcast/tetcast cloud.vdb 6 --tolerance 1%
set -euo pipefail
tool="$1" vdb="$2" pairs="$3"
shift 3
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run() {  # out-file, options...
    local out="$1"
    shift
    /usr/bin/time -a -o "$out" -f "%U %S" "$tool" vdb2tet "$vdb" "$tmp/out.vtu" --grid density \
        --json --quiet --max-tets 50000000 "$@" > "$tmp/report.json"
}
for _ in $(seq "$pairs"); do
    run "$tmp/voxels.txt" --mode voxels
    run "$tmp/adaptive.txt" "$@"
done
/usr/bin/python3 - "$tmp" <<'PY'
import json, os, statistics, sys
tmp = sys.argv[1]
cpu = lambda f: [sum(map(float, l.split())) for l in open(os.path.join(tmp, f))]
v, a = cpu("voxels.txt"), cpu("adaptive.txt")
r = json.load(open(os.path.join(tmp, "report.json")))
print("voxel split CPU s: median %.3f (%s)" % (statistics.median(v), " ".join("%.2f" % x for x in v)))
print("adaptive CPU s:    median %.3f (%s)" % (statistics.median(a), " ".join("%.2f" % x for x in a)))
print("CPU ratio (median of pairs): %.2f" % statistics.median(x / y for x, y in zip(a, v)))
print("tets %d, %.2fx fewer than the voxel split; collapse rounds %d, budget spent %s"
      % (r["tets"], r["voxel_split_tets"] / r["tets"], r["collapse_rounds"],
         r["collapse_budget_spent"]))
PY
