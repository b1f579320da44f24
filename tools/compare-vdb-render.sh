#!/usr/bin/env bash
# mfrt side by side with OpenVDB's own renderer, vdb_render (Debian libopenvdb-tools), on
# ../shared/data/vdb/smoke.vdb: same camera, resolution, step and optical model. vdb_render's
# VolumeRender (openvdb/tools/RayTracer.h) marches in index space: per step of `step` voxels
#   dT = exp(-(absorb + scatter) density step),  L += albedo light T_shadow T (1 - dT),
#   albedo = light colour x scatter / (scatter + absorb), T_shadow marched towards the light
#   at `shadowstep` voxels (gain 0: no in-scattering along the shadow ray).
# mfrt computes the same with the extinction model (sigma per world unit =
# (absorb + scatter) density / voxel size), an isotropic-phase lit volume (diffuse 1,
# emissive 0: colour = albedo x light x shadow transmittance) and shadow rays at the same
# shadow step. Prints both times (whole process, 3 runs each, best) and the image difference.
#   tools/compare-vdb-render.sh [BUILD_DIR] [WxH]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
res=${2:-320x240}
vdb=$root/../shared/data/vdb/smoke.vdb
[ -f "$vdb" ] || { echo "needs $vdb (not shipped with mfrt)"; exit 2; }
command -v vdb_render > /dev/null || { echo "needs vdb_render: apt-get install libopenvdb-tools"; exit 2; }
w=${res%x*}; h=${res#*x}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

absorb=0.1 scatter=1.5 step=1 shadowstep=3 hfov=40
eye="-7.4,40,150" target="-7.4,40,0.3"
light="0.3,0.3,0"   # vdb_render: direction towards the light
python3 - "$tmp/scene.json" "$vdb" "$w" "$h" "$absorb" "$scatter" "$step" "$shadowstep" "$hfov" "$eye" "$target" "$light" <<'PY'
import json, math, sys
out, vdb, w, h, absorb, scatter, step, sstep, hfov, eye, target, light = sys.argv[1:]
w, h = int(w), int(h)
absorb, scatter, step, sstep, hfov = map(float, (absorb, scatter, step, sstep, hfov))
vfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov) / 2) * h / w))
dmax, voxel = 5.71484, 0.476            # smoke.vdb's density maximum and voxel size
albedo = scatter / (scatter + absorb)
l = [float(v) for v in light.split(",")]
n = math.sqrt(sum(v * v for v in l))
cutoff = 0.005                          # vdb_render's density cut-off
scene = {
  "camera": {"position": [float(v) for v in eye.split(",")], "lookAt": [float(v) for v in target.split(",")],
             "fovY": vfov, "resolution": [w, h]},
  "volume": {"file": vdb, "grid": "density",
             "transferFunction": {"range": [0, dmax], "color": [[0, albedo, albedo, albedo]],
                                  "opacity": [[0, 0], [cutoff * 0.999, 0], [cutoff, cutoff / dmax], [dmax, 1]], "bits": 16},
             "lighting": {"phase": "isotropic", "emissive": 0, "diffuse": 1, "specular": 0}},
  "lights": [{"type": "directional", "direction": [-v / n for v in l], "color": [0.7, 0.7, 0.7], "intensity": 1}],
  "shadows": {"method": "rays", "step": sstep},
  "integrator": {"step": step, "opacityModel": "extinction",
                 "extinctionScale": (absorb + scatter) * dmax / voxel, "terminationTransparency": 0.04},
}
json.dump(scene, open(out, "w"), indent=1)
PY

best() {  # best wall time of 3 runs of "$@"
  local b=1e9
  for _ in 1 2 3; do
    local s e
    s=$(date +%s.%N); "$@" > /dev/null 2>&1; e=$(date +%s.%N)
    b=$(python3 -c "print(min($b, $e - $s))")
  done
  echo "$b"
}
tv=$(best vdb_render "$vdb" "$tmp/vdb.exr" -name density -res "$res" -translate "$eye" -lookat "$target" \
      -fov "$hfov" -step "$step" -shadowstep "$shadowstep" -gain 0 -absorb "$absorb,$absorb,$absorb" \
      -scatter "$scatter,$scatter,$scatter" -light "$light,0.7,0.7,0.7" -cpus 2)
tm=$(best "$build/tools/mfrt" render "$tmp/scene.json" -q --threads 2 -o "$tmp/mfrt.exr")
echo "vdb_render: $tv s   mfrt: $tm s   (best of 3 whole-process runs, $res, 2 threads)"
python3 -c "print('time ratio vdb_render / mfrt = %.2f' % ($tv / $tm))"
echo "image difference (RGB, premultiplied; vdb_render's alpha is 1 - mean T):"
oiiotool "$tmp/mfrt.exr" --ch R,G,B "$tmp/vdb.exr" --ch R,G,B --diff 2>&1 | grep -E "Mean error|RMS error|Max error|PSNR" || true
oiiotool "$tmp/vdb.exr" --ch R,G,B --printstats 2>&1 | grep -E "Stats Avg" | sed 's/^/vdb_render mean: /' || true
oiiotool "$tmp/mfrt.exr" --ch R,G,B --printstats 2>&1 | grep -E "Stats Avg" | sed 's/^/mfrt mean:       /' || true
if [ -n "${KEEP:-}" ]; then cp "$tmp/vdb.exr" "$tmp/mfrt.exr" "$tmp/scene.json" "$KEEP/"; fi
