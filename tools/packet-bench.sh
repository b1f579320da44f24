#!/usr/bin/env bash
# Frames of the packet kernel (integrator.simd true, the default) against the scalar double
# kernel (simd false, the kernel every earlier version ran), side by side: single-field
# volumes at 512x512, alternating A B A B so drift of a shared machine cancels in the
# pairwise ratio, and the image difference of the two (RMS and max over premultiplied RGBA).
#   tools/packet-bench.sh [BUILD_DIR] [ROUNDS]   (default: build, 5; needs a Release build)
# THREADS (default 2) threads per render. Scenes whose data is absent (tools/fetch-data.sh)
# are skipped. Prints a markdown table.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
rounds=${2:-5}
mfrt=$build/tools/mfrt
threads=${THREADS:-2}
py=${PYTHON:-/usr/bin/python3}  # needs numpy and OpenImageIO (Debian python3-openimageio)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# shellcheck source=tools/bench-pairs.sh
source "$root/tools/bench-pairs.sh"

# The MNI T1 alone (one integer field, its own opacity table), from scenes/mni_brain.json.
if [[ -f $root/data/mni.vdb ]]; then
  "$py" - "$root/scenes/mni_brain.json" "$tmp/mni_t1.json" "$root/data/mni.vdb" <<'EOF'
import json, re, sys
text = re.sub(r"^\s*//.*$", "", open(sys.argv[1]).read(), flags=re.M)
scene = json.loads(text)
v = scene["volume"]
v["file"] = sys.argv[3]
v["fields"] = [f for f in v["fields"] if f["name"] == "t1"]
t1 = v["decoder"]["L2"]["table"]
v["decoder"] = {"L0": {"field": "t1", "table": {"range": t1["range"], "color": [[0, 0.9, 0.85, 0.8], [255, 1, 1, 1]],
                                               "opacity": t1["opacity"]}}}
scene.pop("output", None)
json.dump(scene, open(sys.argv[2], "w"))
EOF
fi

lit=(--set 'volume.lighting={"emissive": 0.3, "diffuse": 0.8, "specular": 0.2}'
     --set 'lights=[{"type": "directional", "direction": [-1, -1, -1]}]')

echo "| scene | kernel | scalar s | packet s | speed-up (median of $rounds pairs, min-max) | RMS / max image difference |"
echo "|---|---|---|---|---|---|"
row() {  # row(label, scene, extra --set args...)
  local label=$1 scene=$2
  shift 2
  [[ -f $scene ]] || { echo "| $label | skipped: $scene absent | | | | |"; return; }
  "$mfrt" render "$scene" "$@" --resolution 512x512 -q -o "$tmp/a.exr" --set integrator.simd=false >/dev/null 2>&1 ||
    { echo "| $label | skipped: does not render here | | | | |"; return; }
  "$mfrt" render "$scene" "$@" --resolution 512x512 -q -o "$tmp/b.exr" --stats "$tmp/b.json" >/dev/null 2>&1
  local kernel diff
  kernel=$("$py" -c "import json; print(json.load(open('$tmp/b.json'))['kernel'])")
  diff=$("$py" - "$tmp/a.exr" "$tmp/b.exr" <<'EOF'
import sys, OpenImageIO as oiio, numpy as np
a = oiio.ImageBuf(sys.argv[1]).get_pixels(oiio.FLOAT)[..., :4].astype(np.float64)
b = oiio.ImageBuf(sys.argv[2]).get_pixels(oiio.FLOAT)[..., :4].astype(np.float64)
d = a - b
print(f"{np.sqrt(np.mean(d * d)):.2g} / {np.abs(d).max():.2g}")
EOF
)
  local common=("$scene" "$@" --resolution 512x512) scalar=(--set integrator.simd=false) packet=(--set integrator.simd=true)
  bench_pairs "$rounds" common scalar packet
  printf '| %s | %s | %.4f | %.4f | %.2f (%.2f-%.2f) | %s |\n' "$label" "$kernel" "$PAIR_A" "$PAIR_B" "$PAIR_RATIO" \
    "$PAIR_LO" "$PAIR_HI" "$diff"
}

row "smoke (bunny cloud), unshaded" "$root/scenes/smoke.json"
row "smoke (bunny cloud), lit" "$root/scenes/smoke.json" "${lit[@]}"
row "MNI T1 alone (int field), unshaded" "$tmp/mni_t1.json"
row "MNI T1 alone, lit" "$tmp/mni_t1.json" "${lit[@]}"
row "default (procedural)" "$root/scenes/default.json"
