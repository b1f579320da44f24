#!/usr/bin/env bash
# What an unused effect would cost: each scene rendered by the kernel compiled for exactly
# its effects (`integrator.kernel=specialised`, the default) and by the kernel with every
# effect compiled in and switched off at run time (`all-effects`), alternating A B A B so
# drift of a shared machine cancels in the pairwise ratio. Prints a markdown table.
#   tools/effect-cost.sh [BUILD_DIR] [ROUNDS]   (default: build, 5; needs a Release build)
# Scenes needing ../shared/data or data/ are skipped when absent.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
rounds=${2:-5}
mfrt=$build/tools/mfrt
threads=${THREADS:-1}

# shellcheck source=tools/bench-pairs.sh
source "$root/tools/bench-pairs.sh"

echo "| scene | kernel | specialised (s) | all effects (s) | all-effects / specialised (median of $rounds pairs, min-max) |"
echo "|---|---|---|---|---|"
row() {  # row(label, scene, extra --set args...)
  local label=$1 scene=$2
  shift 2
  [[ -f $scene ]] || { echo "| $label | skipped: $scene absent | | | |"; return; }
  local kernel
  kernel=$("$mfrt" render "$scene" "$@" --set integrator.simd=false --resolution 64x48 -q -o /tmp/effect-cost.png \
             --stats /tmp/effect-cost.json >/dev/null 2>&1 &&
           python3 -c "import json; print(json.load(open('/tmp/effect-cost.json'))['kernel'])" ||
           echo "")
  [[ -n $kernel ]] || { echo "| $label | skipped: does not render here (data missing?) | | | |"; return; }
  # Both on the scalar kernels (integrator.simd=false): the packet kernel has no effect
  # code at all, so it would measure the SIMD speed-up, not an unused effect's cost.
  local common=("$scene" "$@" --set integrator.simd=false)
  local all=(--set integrator.kernel=all-effects) specialised=(--set integrator.kernel=specialised)
  bench_pairs "$rounds" common all specialised
  printf '| %s | %s | %.4f | %.4f | %.3f (%.3f-%.3f) |\n' "$label" "$kernel" "$PAIR_B" "$PAIR_A" "$PAIR_RATIO" \
    "$PAIR_LO" "$PAIR_HI"
}

lit=(--set 'volume.lighting={"diffuse": 0.8, "specular": 0.3}'
     --set 'lights=[{"type": "directional", "direction": [-1, -1, -1]}]')
row "default" "$root/scenes/default.json"
row "default, adaptive" "$root/scenes/default.json" --set integrator.maxSubdivisionDepth=4 \
  --set integrator.transparencyThreshold=0.02
row "default, lit" "$root/scenes/default.json" "${lit[@]}"
row "default, lit, shadow rays" "$root/scenes/default.json" "${lit[@]}" \
  --set 'shadows={"method": "rays"}'
row "smoke.vdb" "$root/scenes/smoke.json"
row "MNI brain (3-field decoder)" "$root/scenes/mni_brain.json"
