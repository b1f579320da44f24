#!/usr/bin/env bash
# The parts of --max-error beyond the rays, measured (issue 20; a benchmark, not a test):
# - shadows: scenes/smoke_bunny_lit.json (shadow rays at step 3 in the scene file), E = 1/100,
#   1/255, 1/1000, `--error-includes shadows` (the default); the frame is checked on CHECK_PIXELS
#   random pixels against continuum primary rays with converged shadow rays;
# - image plane: scenes/smoke.json and scenes/bunny_in_fog.json, E = 1/100, 1/255, 1/1000,
#   `--error-includes image-plane`; checked on CHECK_PIXELS_PLANE random pixels against the
#   continuum with the part's N x N box filter, and on the whole frame against a 16 x 16-ray
#   frame at fixed step 0.5 voxels (whose own error along rays, from the pilot, is printed).
# Each at 320x240, E from the smallest up, so that the parts measured for 1/1000 (their
# references converged to E / 20) serve the larger E from their cache; the ray pilot is cached
# per scene. Writes docs/studies/accuracy-parts.md and prints it.
#   tools/accuracy-parts.sh
# Environment: MFRT (default build/tools/mfrt), THREADS (default 2), CACHE (default
# out/accuracy-parts), CHECK_PIXELS (1000), CHECK_PIXELS_PLANE (300), MFRT_PYTHON (default
# /usr/bin/python3, which has Debian's python3-openimageio and numpy).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
mfrt=${MFRT:-$root/build/tools/mfrt}
threads=${THREADS:-2}
cache=${CACHE:-$root/out/accuracy-parts}
python=${MFRT_PYTHON:-/usr/bin/python3}
[ -x "$python" ] || python=python3
resolution=320x240
[ -x "$mfrt" ] || { echo "accuracy-parts: no mfrt binary at $mfrt (build first, or set MFRT)" >&2; exit 1; }
mkdir -p "$cache"
runs=$cache/runs.jsonl
: > "$runs"
start=$(date +%s)

# run NAME INCLUDES E CHECK_PIXELS: one --max-error render, its stats appended to runs.jsonl.
run() {
  local name=$1 includes=$2 target=$3 pixels=$4
  local slug=${target//\//_}
  local tag=$name-$includes-$slug
  local log=$cache/$tag.log
  echo "== $name, --error-includes $includes, E $target" >&2
  if "$mfrt" render "$root/scenes/$name.json" --resolution $resolution --threads "$threads" --max-error "$target" \
      --error-includes "$includes" --check --check-pixels "$pixels" --pilot-dir "$cache/$name-$includes" \
      --stats "$cache/$tag.json" -o "$cache/$tag.exr" > "$log" 2>&1; then
    printf '{"scene": "%s", "includes": "%s", "E": "%s", "stats": "%s", "image": "%s"}\n' \
      "$name" "$includes" "$target" "$cache/$tag.json" "$cache/$tag.exr" >> "$runs"
  else
    printf '{"scene": "%s", "includes": "%s", "E": "%s", "refused": %s}\n' "$name" "$includes" "$target" \
      "$("$python" -c 'import json,sys; print(json.dumps(sys.stdin.read().strip().splitlines()[-1]))' < "$log")" >> "$runs"
  fi
  tail -n 3 "$log" >&2
}

needs() { [ -e "$root/data/$1" ] || { echo "== SKIPPED: data/$1 is absent (tools/fetch-data.sh)" >&2; return 1; }; }

if needs bunny_cloud.vdb && needs mesh/bunny.obj; then
  for target in 1/1000 1/255 1/100; do run smoke_bunny_lit shadows "$target" "${CHECK_PIXELS:-1000}"; done
fi
for name in smoke bunny_in_fog; do
  file=$(grep -o '"\.\./data/[^"]*"' "$root/scenes/$name.json" | head -1 | tr -d '"')
  needs "${file#../data/}" || continue
  truth=$cache/$name-truth16.exr
  [ -e "$truth" ] || "$mfrt" render "$root/scenes/$name.json" --resolution $resolution --threads "$threads" \
      --set integrator.step=0.5 --set integrator.maxSubdivisionDepth=0 --set 'filter={"type":"box","samples":16}' \
      -o "$truth" > "$cache/$name-truth16.log" 2>&1
  for target in 1/1000 1/255 1/100; do run "$name" image-plane "$target" "${CHECK_PIXELS_PLANE:-300}"; done
done

"$python" - "$runs" "$cache" "$root/docs/studies/accuracy-parts.md" "$(($(date +%s) - start))" <<'PY'
import json, sys, glob, os
import numpy as np
import OpenImageIO as oiio

runs_path, cache, out_path, seconds = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
def rgba(path):
    return oiio.ImageBuf(path).get_pixels(oiio.FLOAT)[..., :4].astype(np.float64)

def fixed_half_step_error(scene):
    # The 16x16 frame's own error along rays: the pilot's row at fixed step 0.5.
    for p in glob.glob(os.path.join(cache, scene + "-image-plane", "pareto.json")):
        for r in json.load(open(p))["rows"]:
            if r["value"] == "integrator.maxSubdivisionDepth=0;integrator.step=0.5":
                return r["rmseRgba"]
    return None

lines = ["| scene | E | rays | shadows | image plane | estimated (sum) | check: pixels, RMSE | whole frame vs 16x16 | predicted s | build + render s | pilot s |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
notes = []
for line in open(runs_path):
    run = json.loads(line)
    if "refused" in run:
        lines.append(f"| {run['scene']} | {run['E']} | refused: {run['refused'].replace('|', '/')} | | | | | | | | |")
        continue
    s = json.load(open(run["stats"]))
    m = s["maxError"]
    parts = {p["part"]: p for p in m.get("parts", [])}
    def part(name):
        p = parts.get(name)
        if not p: return "-"
        text = p["settings"].replace("integrator.", "").replace("maxSubdivisionDepth", "depth")
        return f"`{text}` {p['error']:.3g}"
    whole = "-"
    if run["includes"] == "image-plane":
        truth = os.path.join(cache, run["scene"] + "-truth16.exr")
        if os.path.exists(truth):
            whole = f"{np.sqrt(((rgba(run['image']) - rgba(truth)) ** 2).mean()):.3g}"
            e = fixed_half_step_error(run["scene"])
            if e is not None:
                notes.append(f"{run['scene']}: the 16x16 frame at step 0.5 has an error along rays of {e:.2g} (pilot row).")
    check = m.get("check", {})
    render = s["seconds"]["render"] + s["seconds"]["build"]  # the shadow grid is built with the renderer
    lines.append(f"| {run['scene']} | {run['E']} | {part('rays')} | {part('shadows')} | {part('image plane')} | "
                 f"{m['estimated']:.3g} | {check.get('pixels', '-')}, {check.get('rmse', float('nan')):.3g} | {whole} | "
                 f"{m.get('predictedSeconds', float('nan')):.3g} | {render:.3g} | {m['pilot']['seconds']:.1f} |")
text = ["Measured by `tools/accuracy-parts.sh` (320x240, 2 threads; " + f"{seconds} s in all, the parts and ray pilots "
        "measured once per scene at E = 1/1000 and read from their cache for the larger E, and for every E when CACHE "
        "holds them: pilot s 0; measured afresh on a 2-core AMD EPYC they took 57 s (smoke_bunny_lit), 5 s (smoke) and "
        "64 s (bunny_in_fog)). Each part's error is "
        "its pilot estimate against its own converged reference, plus that reference's last change; the estimate is "
        "their sum (triangle inequality). *check*: `--check` on random pixels against the whole truth (continuum along "
        "rays, converged shadow rays or the part's N x N box). *whole frame*: every pixel against a 16x16-ray frame at "
        "fixed step 0.5. *predicted*: the choice's predicted frame time; *build + render*: the frame's.", ""]
text += lines + [""] + sorted(set(notes))
open(out_path, "w").write("\n".join(text) + "\n")
print("\n".join(text))
PY
