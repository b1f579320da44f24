#!/usr/bin/env bash
# How mfrt's cost grows: render time and peak memory against volume size (procedural
# Marschner-Lobb, dense, 64^3 .. 512^3), against occupancy (256^3 domain, 1 %, 10 %, 100 %
# of it filled), against image size, and at 1 and 2 threads. Prints markdown tables.
#   tools/scaling.sh [BUILD_DIR]      (default: build; needs a Release build)
# Times are medians of `mfrt bench` (3 runs after a warm-up); run on a quiet machine.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
mfrt=$build/tools/mfrt
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

scene() {  # scene(file, voxels per axis, occupied fraction of the box side)
  local n=$1 side=$2
  cat > "$tmp/s.json" <<JSON
{
  "camera": {"position": [0.4, 0.6, 3.6], "lookAt": [0, 0, 0], "fovY": 40, "resolution": [320, 240]},
  "volume": {
    "procedural": {"type": "marschnerLobb", "voxelSize": $(python3 -c "print(2.0/$n)"),
                   "lower": [-$side, -$side, -$side], "upper": [$side, $side, $side]},
    "transferFunction": {"range": [0, 1], "color": [[0, 0.2, 0.4, 1], [1, 1, 0.7, 0.3]],
                         "opacity": [[0, 0], [0.4, 0], [1, 0.08]]}
  },
  "filter": {"samples": 1},
  "integrator": {"step": 0.5}
}
JSON
}

measure() {  # measure(label, extra mfrt args...) -> a table row
  local label=$1; shift
  local bench stats
  bench=$("$mfrt" bench "$tmp/s.json" --repeat 3 "$@")
  "$mfrt" render "$tmp/s.json" -q -o "$tmp/x.exr" --stats "$tmp/st.json" "$@" > "$tmp/render.txt"
  local median mem load samples
  median=$(sed -E 's/.*render median ([0-9.]+) s.*/\1/' <<<"$bench")
  samples=$(sed -E 's/.* ([0-9.]+) samples\/ray.*/\1/' <<<"$bench")
  mem=$(python3 -c "import json;print(round(json.load(open('$tmp/st.json'))['peakMemoryMiB']))")
  load=$(python3 -c "import json;print(round(json.load(open('$tmp/st.json'))['seconds']['load'],3))")
  echo "| $label | $median | $samples | $load | $mem |"
}

echo "## Volume size (dense Marschner-Lobb on [-1,1]^3, 320x240, 2 threads)"
echo "| voxels | render s | samples/ray | load s | peak MiB |"
echo "|---|---|---|---|---|"
for n in 64 128 256 384 512; do scene "$n" 1.0; measure "${n}^3" --threads 2; done

echo
echo "## Occupancy (256^3 voxel grid spacing, filled box = fraction of the [-1,1]^3 volume)"
echo "| occupied | render s | samples/ray | load s | peak MiB |"
echo "|---|---|---|---|---|"
for f in 0.01 0.1 1.0; do
  side=$(python3 -c "print(round($f ** (1/3), 6))")
  scene 256 "$side"; measure "$(python3 -c "print(int($f*100))") %" --threads 2
done

echo
echo "## Image size (128^3, 2 threads)"
echo "| pixels | render s | samples/ray | load s | peak MiB |"
echo "|---|---|---|---|---|"
scene 128 1.0
for r in 160x120 320x240 640x480 1280x960; do measure "$r" --threads 2 --resolution "$r"; done

echo
echo "## Threads (128^3, 640x480)"
echo "| threads | render s | samples/ray | load s | peak MiB |"
echo "|---|---|---|---|---|"
for t in 1 2; do measure "$t" --threads "$t" --resolution 640x480; done
