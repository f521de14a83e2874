#!/usr/bin/env bash
# The main job on a built-in example: set up, build, then make a VDB volume on the fly,
# convert it to a tet grid, inspect it and render it to a float EXR (plus a PNG preview).
# Usage: scripts/demo.sh [OUTPUT_DIR]   (default: out/demo)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/out/demo}"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
tetcast="${TETCAST_BUILD_DIR:-$root/build}/tools/tetcast/tetcast"
mkdir -p "$out"

echo "== 1. a procedural smoke volume (OpenVDB fog grids 'density' and 'temperature')"
"$tetcast" example-vdb "$out/smoke.vdb" --kind smoke

echo "== 2. VDB -> tet grid, within 2% of the value range at every voxel sample"
"$tetcast" vdb2tet "$out/smoke.vdb" "$out/smoke.vtu" --grid density --sample density,temperature \
  --tolerance 2% --quiet --json > "$out/vdb2tet.json"
cat "$out/vdb2tet.json"

echo "== 3. what is in it"
"$tetcast" info "$out/smoke.vtu"

echo "== 4. render (exact integration, lanes traversal, the default) to EXR"
cat > "$out/smoke.json" <<'JSON'
{
  "mesh": "smoke.vtu",
  "field": "density",
  "camera": { "eye": [2.6, -3.4, 1.8], "target": [0, 0, 0], "up": [0, 0, 1], "fov_y": 32 },
  "image": { "width": 512, "height": 512 },
  "transfer_function": { "points": [ [0.00, 0.0, 0.0, 0.0, 0.0],
                                     [0.15, 0.9, 0.5, 0.2, 1.0],
                                     [0.60, 1.0, 0.9, 0.7, 4.0],
                                     [1.00, 1.0, 1.0, 1.0, 8.0] ] },
  "termination": 0.001,
  "render": { "method": "lanes", "integrator": "exact" }
}
JSON
"$tetcast" render "$out/smoke.json" -o "$out/smoke.exr" --preview "$out/smoke.png" --stats "$out/stats.json"
echo "== done: $out/smoke.exr (float RGBA), $out/smoke.png, $out/stats.json"
