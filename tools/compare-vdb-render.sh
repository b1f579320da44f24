#!/usr/bin/env bash
# mfrt side by side with OpenVDB's own renderer, vdb_render (Debian libopenvdb-tools), on
# ../shared/data/vdb/smoke.vdb: same camera, resolution, step and optical model.
#   tools/compare-vdb-render.sh [BUILD_DIR] [WxH]
#   env: STEP (primary step, voxels, 1), SHADOWSTEP (voxels, 3), CUTOFF (vdb_render -cutoff,
#        0.005), QUADRATURE (mfrt integrator.quadrature, riemann), RUNS (timing runs, 3),
#        KEEP=dir (keep both images and the mfrt scene there),
#        EQUAL=1 (then the equal-quality ratio: tools/vdb_render_equal_quality.py, each
#        renderer's fastest settings within RMS 1/255 of a converged reference of the smoke
#        without a density threshold; about ten minutes; the reference and images are kept
#        in EQUALDIR, default out/vdb-render-quality; CANDIDATES=quick for a short run)
# Prints the time ratio mfrt / vdb_render (best whole-process wall time of RUNS runs each,
# 2 threads), both images' means and the RMS and max difference (RGB, premultiplied).
#
# vdb_render's VolumeRender (openvdb/tools/RayTracer.h) marches index-space rays (voxel units)
# at t = k step from the eye, a Riemann sum: per sample with density d >= cutoff (trilinear)
#   dT = exp(-(absorb + scatter) d step),  L += albedo T_shadow T (1 - dT),  T *= dT,
#   albedo = light colour x scatter / (scatter + absorb), no gamma, float EXR, alpha 1 - T;
# T_shadow likewise at t = k shadowstep, k >= 1 (not at the point itself) towards the light
# (gain 0: no in-scattering). Both stop once 3 T^2 < cutoff; a shadow ray keeps the T it
# stopped at. -fov is horizontal, pixels sampled at their centres, row 0 at the top.
# mfrt computes the same with the extinction model (sigma per world unit = (absorb + scatter)
# d / voxel size, a table of d with the same cutoff), an isotropic-phase lit volume (diffuse 1,
# emissive 0: colour = albedo x light x shadow transmittance), shadow rays at the same shadow
# step, terminationTransparency sqrt(cutoff / 3) and integrator.quadrature "riemann" (the same
# sample points and rule). The one rule left different: mfrt's shadow rays stop at T < 1e-3 and
# then count as 0, vdb_render's keep the T (< sqrt(cutoff / 3) = 0.041 by default) they stopped
# at, so at the default cutoff fully shadowed smoke is up to 0.041 x 0.656 brighter in
# vdb_render; with CUTOFF=1e-6 the two agree to ~1e-4 (docs/performance.md).
# QUADRATURE=linear is mfrt's own (trapezoid) rule: it differs at coarse steps, and both
# converge to the same integral at fine ones (STEP=0.25 SHADOWSTEP=0.25).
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

absorb=0.1 scatter=1.5 hfov=40
step=${STEP:-1} shadowstep=${SHADOWSTEP:-3} cutoff=${CUTOFF:-0.005} quadrature=${QUADRATURE:-riemann} runs=${RUNS:-3}
eye="-7.4,40,150" target="-7.4,40,0.3"
light="0.3,0.3,0"   # vdb_render: direction towards the light
python3 - "$tmp/scene.json" "$vdb" "$w" "$h" "$absorb" "$scatter" "$step" "$shadowstep" "$hfov" "$eye" "$target" "$light" "$cutoff" "$quadrature" <<'PY'
import json, math, sys
out, vdb, w, h, absorb, scatter, step, sstep, hfov, eye, target, light, cutoff, quadrature = sys.argv[1:]
w, h = int(w), int(h)
absorb, scatter, step, sstep, hfov, cutoff = map(float, (absorb, scatter, step, sstep, hfov, cutoff))
vfov = math.degrees(2 * math.atan(math.tan(math.radians(hfov) / 2) * h / w))
dmax, voxel = 5.71484, 0.476            # smoke.vdb's density maximum and voxel size
albedo = scatter / (scatter + absorb)
l = [float(v) for v in light.split(",")]
n = math.sqrt(sum(v * v for v in l))
scene = {
  "camera": {"position": [float(v) for v in eye.split(",")], "lookAt": [float(v) for v in target.split(",")],
             "fovY": vfov, "resolution": [w, h]},
  "volume": {"file": vdb, "grid": "density",
             "transferFunction": {"range": [0, dmax], "color": [[0, albedo, albedo, albedo]],
                                  "opacity": [[0, 0], [cutoff * 0.999, 0], [cutoff, cutoff / dmax], [dmax, 1]], "bits": 16},
             "lighting": {"phase": "isotropic", "emissive": 0, "diffuse": 1, "specular": 0}},
  "lights": [{"type": "directional", "direction": [-v / n for v in l], "color": [0.7, 0.7, 0.7], "intensity": 1}],
  "shadows": {"method": "rays", "step": sstep},
  "filter": {"samples": 1},  # one ray per pixel centre, as vdb_render
  "integrator": {"step": step, "opacityModel": "extinction", "quadrature": quadrature,
                 "extinctionScale": (absorb + scatter) * dmax / voxel,
                 # vdb_render stops when |T|^2 = 3 T^2 < cutoff
                 "terminationTransparency": math.sqrt(cutoff / 3)},
}
json.dump(scene, open(out, "w"), indent=1)
PY

best() {  # best wall time of $runs runs of "$@"
  local b=1e9
  for _ in $(seq "$runs"); do
    local s e
    s=$(date +%s.%N); "$@" > /dev/null 2>&1; e=$(date +%s.%N)
    b=$(python3 -c "print(min($b, $e - $s))")
  done
  echo "$b"
}
tv=$(best vdb_render "$vdb" "$tmp/vdb.exr" -name density -res "$res" -translate "$eye" -lookat "$target" \
      -fov "$hfov" -step "$step" -shadowstep "$shadowstep" -gain 0 -cutoff "$cutoff" -absorb "$absorb,$absorb,$absorb" \
      -scatter "$scatter,$scatter,$scatter" -light "$light,0.7,0.7,0.7" -cpus 2)
tm=$(best "$build/tools/mfrt" render "$tmp/scene.json" -q --threads 2 -o "$tmp/mfrt.exr")
echo "settings: $res, step $step voxels, shadow step $shadowstep voxels, cutoff $cutoff, mfrt quadrature $quadrature, 2 threads"
echo "vdb_render: $tv s   mfrt: $tm s   (best of $runs whole-process runs)"
python3 -c "print('time ratio mfrt / vdb_render = %.2f' % ($tm / $tv))"
mean() { oiiotool "$1" --ch R,G,B --printstats 2>&1 | awk '/Stats Avg/ {print ($3 + $4 + $5) / 3}'; }
echo "vdb_render mean: $(mean "$tmp/vdb.exr")   mfrt mean: $(mean "$tmp/mfrt.exr")   (RGB, premultiplied)"
oiiotool "$tmp/mfrt.exr" --ch R,G,B "$tmp/vdb.exr" --ch R,G,B --diff 2>&1 |
  awk '/RMS error/ {rms = $4} /Max error/ {max = $4} END {print "image difference: RMS " rms "   max " max}' || true
if [ -n "${KEEP:-}" ]; then cp "$tmp/vdb.exr" "$tmp/mfrt.exr" "$tmp/scene.json" "$KEEP/"; fi

if [ "${EQUAL:-0}" = 1 ]; then
  # vdb_render's command line without the steps and the output (inserted per candidate).
  python3 - "$tmp/vdb-args.json" vdb_render "$vdb" -name density -res "$res" -translate "$eye" -lookat "$target" \
      -fov "$hfov" -gain 0 -absorb "$absorb,$absorb,$absorb" \
      -scatter "$scatter,$scatter,$scatter" -light "$light,0.7,0.7,0.7" -cpus 2 <<'PY'
import json, sys
json.dump(sys.argv[2:], open(sys.argv[1], "w"))
PY
  python3 "$root/tools/vdb_render_equal_quality.py" "$build/tools/mfrt" "$tmp/scene.json" "$tmp/vdb-args.json" \
      "${EQUALDIR:-$root/out/vdb-render-quality}" "$runs"
fi
