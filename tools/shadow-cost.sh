#!/usr/bin/env bash
# Shadows of a lit volume three ways, at their cost and error (issue 6): shadow rays at a
# coarse step, the renderer's shadow grid per light (`shadows.method: "field"`), and the
# paper's shadow field combined in the decoder (a `shadow` field, c' = (1 - s) c), each
# against shadow rays at a fine step. All compute the same model: single scattering with an
# isotropic phase from one directional light (the lit form: lighting.phase "isotropic",
# diffuse 1, emissive 0; the decoder form: L1(s) = (1 - s, 1 - s, 1 - s, 1), *10 multiply).
# Times per phase: the decoder field is computed at load, the grid at renderer build.
#   tools/shadow-cost.sh [BUILD_DIR] [WxH]     (default build 320x240; 1 thread)
# Uses ../shared/data/vdb/smoke.vdb when present, else the default scene's blobs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
res=${2:-320x240}
mfrt=$build/tools/mfrt
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
vdb=$root/../shared/data/vdb/smoke.vdb

python3 - "$tmp" "$vdb" "$res" <<'PY'
import json, os, sys
tmp, vdb, res = sys.argv[1:]
w, h = (int(v) for v in res.split("x"))
if os.path.exists(vdb):
    camera = {"position": [-7.4, 46.0, 150.0], "lookAt": [-7.4, 40.0, 0.3], "fovY": 45}
    source = {"file": vdb, "grid": "density"}
    table = {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [0.02, 0], [0.3, 0.08], [1, 0.35]]}
else:
    camera = {"position": [0.0, 1.2, 4.6], "lookAt": [0, 0, 0], "fovY": 38}
    source = {"procedural": {"type": "blobs", "voxelSize": 0.025, "cutoff": 0.01, "blobs": [
        {"center": [-0.55, 0.1, 0], "radius": 0.45}, {"center": [0.5, -0.05, 0.2], "radius": 0.4, "density": 0.9},
        {"center": [0, 0, 0], "radius": 0.6, "density": 0.35}]}}
    table = {"range": [0, 1.2], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [0.1, 0], [1.2, 0.15]]}
camera["resolution"] = [w, h]
light = [{"type": "directional", "direction": [0.6, -0.7, -0.4]}]
lit = {"phase": "isotropic", "diffuse": 1, "emissive": 0, "specular": 0}

def single(shadows):
    v = dict(source); v["transferFunction"] = table; v["lighting"] = lit
    return {"camera": camera, "volume": v, "lights": light, "shadows": shadows, "filter": {"samples": 1}}

decoder = {"camera": camera, "lights": light, "filter": {"samples": 1}, "volume": {
    "fields": [dict(source, name="density"), {"name": "shadow", "shadow": {"light": 0}}],
    "decoder": {"L0": {"field": "density", "table": table},
                "L1": {"field": "shadow", "table": {"range": [0, 1], "rgba": [[0, 1, 1, 1, 1], [1, 0, 0, 0, 1]]}},
                "op10": "multiply"},
    "classification": "interpolateThenClassify"}}
variants = [
    ("reference: shadow rays, step 0.25 voxel", single({"method": "rays", "step": 0.25})),
    ("shadow rays, step 2 voxels", single({"method": "rays", "step": 2})),
    ("shadow rays, step 6 voxels", single({"method": "rays", "step": 6})),
    ("shadow grid 64 (shadows.method field)", single({"method": "field", "fieldResolution": 64})),
    ("shadow grid 128", single({"method": "field", "fieldResolution": 128})),
    ("decoder shadow field (paper section 2)", decoder),
]
with open(os.path.join(tmp, "list"), "w") as out:
    for i, (label, scene) in enumerate(variants):
        path = os.path.join(tmp, f"v{i}.json")
        scene = dict(scene, output={"path": os.path.join(tmp, f"v{i}.exr")})
        json.dump(scene, open(path, "w"))
        out.write(f"{path}\t{label}\n")
PY

echo "| method | load (s) | build (s) | render (s) | total (s) | light visibility queries | RMS vs reference | max vs reference |"
echo "|---|---|---|---|---|---|---|---|"
ref=""
while IFS=$'\t' read -r scene label; do
  "$mfrt" render "$scene" --threads 1 -q --stats "$scene.stats" > /dev/null
  img=${scene%.json}.exr
  times=$(python3 -c "import json; d = json.load(open('$scene.stats')); s = d['seconds']
print('%.3f | %.3f | %.3f | %.3f | %d' % (s['load'], s['build'], s['render'], s['load'] + s['build'] + s['render'], d['counts']['shadowRays']))")
  if [[ -z $ref ]]; then
    ref=$img
    printf '| %s | %s | 0 | 0 |\n' "$label" "$times"
    continue
  fi
  diff=$(idiff -a "$ref" "$img" 2>&1 || true)
  rms=$(sed -n 's/.*RMS error = \([0-9.e+-]*\).*/\1/p' <<< "$diff")
  max=$(sed -n 's/.*Max error  = \([0-9.e+-]*\).*/\1/p' <<< "$diff")
  printf '| %s | %s | %s | %s |\n' "$label" "$times" "${rms:-0}" "${max:-0}"
done < "$tmp/list"
