#!/usr/bin/env bash
# Accuracy as an input, measured (issue 20; a benchmark, not a test): for each study scene and
# E = 1/100, 1/255, 1/1000, `mfrt render --max-error E --check` chooses its settings from its
# pilot (80x60), renders the 320x240 frame, and the frame is compared with the frame's own
# continuum-limit reference; beside it, `mfrt study --pareto` at 320x240 gives the whole front,
# so the chosen setting's time is compared with the cheapest setting of the front that meets E
# (both timed in that one study run, median of REPEAT renders). Writes docs/studies/accuracy.md
# (included in docs/studies.md by tools/plot_study.py --report) and prints it.
#   tools/accuracy-goal.sh
# Environment: MFRT (default build/tools/mfrt), THREADS (default 1), REPEAT (default 3),
# CACHE (default out/accuracy-cache; the full-resolution references are seeded from
# out/studies-cache when tools/make-studies.sh made them), MFRT_PYTHON (default /usr/bin/python3,
# which has Debian's python3-openimageio and numpy).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
mfrt=${MFRT:-$root/build/tools/mfrt}
threads=${THREADS:-1}
repeat=${REPEAT:-3}
cache=${CACHE:-$root/out/accuracy-cache}
python=${MFRT_PYTHON:-/usr/bin/python3}
[ -x "$python" ] || python=python3
resolution=320x240
[ -x "$mfrt" ] || { echo "accuracy-goal: no mfrt binary at $mfrt (build first, or set MFRT)" >&2; exit 1; }

start=$(date +%s)
results=$cache/results.jsonl
mkdir -p "$cache"
: > "$results"
for name in smoke mni_brain bunny_in_fog thin_shell; do
  scene=$root/scenes/$name.json
  needs=$(grep -o '"\.\./data/[^"]*"' "$scene" | head -1 | tr -d '"' || true)
  if [ -n "$needs" ] && [ ! -e "$root/scenes/$needs" ]; then
    echo "== $name: SKIPPED: ${needs#../} is absent (tools/fetch-data.sh)" >&2
    continue
  fi
  full=$cache/$name/full
  mkdir -p "$full"
  # The study's references have the same key (same scene, filter, resolution, tolerance).
  cp -n "$root"/out/studies-cache/"$name"/reference-*.exr "$full"/ 2>/dev/null || true
  echo "== $name: the Pareto front at $resolution"
  "$mfrt" study "$scene" --pareto --resolution "$resolution" --threads "$threads" --repeat "$repeat" --no-plot \
    -o "$full" > "$full/log.txt"
  mkdir -p "$root/docs/studies/$name"
  "$python" "$root/tools/plot_study.py" "$full/study.csv" -o "$root/docs/studies/$name/pareto.png" ||
    echo "accuracy-goal: no plot of the front (matplotlib?)" >&2
  for e in 1/100 1/255 1/1000; do
    tag=${e//\//_}
    echo "== $name: --max-error $e"
    "$mfrt" render "$scene" --resolution "$resolution" --threads "$threads" --max-error "$e" --check -q \
      --pilot-dir "$cache/$name/pilot" --stats "$cache/$name/stats-$tag.json" -o "$cache/$name/frame-$tag.exr" \
      > "$cache/$name/render-$tag.txt"
    cat "$cache/$name/render-$tag.txt"
    printf '{"scene": "%s", "e": "%s", "stats": "%s", "frame": "%s", "full": "%s"}\n' "$name" "$e" \
      "$cache/$name/stats-$tag.json" "$cache/$name/frame-$tag.exr" "$full" >> "$results"
  done
done
# The error AOV (output.aovs "error") at each scene's 1/255 choice, compared per pixel with the
# frame's reference below (coverage, median ratio, the two images side by side).
aovs=$cache/aovs.jsonl
: > "$aovs"
for name in smoke mni_brain bunny_in_fog thin_shell; do
  stats=$cache/$name/stats-1_255.json
  [ -e "$stats" ] || continue
  sets=()
  while IFS= read -r kv; do sets+=(--set "$kv"); done < <("$python" -c '
import json, sys
for k, v in json.load(open(sys.argv[1]))["maxError"]["settings"].items():
    print(k + "=" + (v if isinstance(v, str) else json.dumps(v)))' "$stats")
  echo "== $name: the error AOV at ${sets[*]}"
  "$mfrt" render "$root/scenes/$name.json" --resolution "$resolution" --threads "$threads" -q \
    --set 'filter={"samples": 1}' --set 'output.aovs=["error"]' "${sets[@]}" -o "$cache/$name/error-aov.exr" > /dev/null
  printf '{"scene": "%s", "frame": "%s", "full": "%s", "png": "%s"}\n' "$name" "$cache/$name/error-aov.exr" \
    "$cache/$name/full" "$root/docs/studies/$name/error-aov.png" >> "$aovs"
done
seconds=$(( $(date +%s) - start ))

"$python" - "$results" "$root/docs/studies/accuracy.md" "$seconds" "$threads" "$repeat" "$aovs" <<'EOF'
import json, math, os, sys
import numpy as np
import OpenImageIO as oiio

results, out_path, seconds, threads, repeat, aovs = sys.argv[1:7]

def read_rgba(path):
    image = oiio.ImageInput.open(path)
    spec = image.spec()
    pixels = image.read_image(format="float")
    image.close()
    names = list(spec.channelnames)
    return np.stack([pixels[..., names.index(c)] for c in "RGBA"], axis=-1)

def settings_text(settings):
    return ";".join(f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in sorted(settings.items()))

def same(a, b):
    return all(k in b and float(b[k]) == float(a[k]) if not isinstance(a[k], str) else b.get(k) == a[k] for k in a) and len(a) == len(b)

def parse_value(text):
    out = {}
    for item in text.split(";"):
        k, v = item.split("=", 1)
        try:
            out[k] = json.loads(v)
        except json.JSONDecodeError:
            out[k] = v
    return out

rows_out = []
for line in open(results):
    r = json.loads(line)
    stats = json.load(open(r["stats"]))["maxError"]
    target = stats["target"]
    full = json.load(open(os.path.join(r["full"], "pareto.json")))
    rows = full["rows"]
    reference = [f for f in os.listdir(r["full"]) if f.startswith("reference-")]
    # The reference the study compared with: the one named in its CSV.
    import csv
    with open(os.path.join(r["full"], "study.csv")) as f:
        ref_name = next(csv.DictReader(f))["reference"]
    ref = read_rgba(os.path.join(r["full"], ref_name))
    frame = read_rgba(r["frame"])
    measured = float(np.sqrt(np.mean((frame.astype(np.float64) - ref) ** 2)))
    measured_max = float(np.max(np.abs(frame.astype(np.float64) - ref)))
    chosen = [x for x in rows if same(parse_value(x["value"]), stats["settings"])]
    chosen_time = chosen[0]["median"] if chosen else float("nan")
    meeting = [x for x in rows if x["rmseRgba"] is not None and x["rmseRgba"] <= target]
    cheapest = min(meeting, key=lambda x: x["median"]) if meeting else None
    rows_out.append({
        "scene": r["scene"], "e": r["e"], "settings": settings_text(stats["settings"]),
        "estimated": stats["estimated"], "check": stats.get("check", {}).get("rmse", float("nan")),
        "measured": measured, "measured_max": measured_max, "time": chosen_time,
        "cheapest_time": cheapest["median"] if cheapest else float("nan"),
        "cheapest": cheapest["value"] if cheapest else "-",
        "pilot_seconds": stats["pilot"]["seconds"], "pilot_cached": stats["pilot"]["cached"],
        "meets": measured <= target,
    })

def short(s):
    return (s.replace("integrator.", "").replace("maxSubdivisionDepth", "depth")
             .replace("adaptive=errorEstimate", "errorEstimate").replace("adaptive=transparencyDifference", "paper")
             .replace("errorTolerance", "tol").replace("featureVoxels", "feature")
             .replace("transparencyThreshold", "eps").replace(";", ", "))

lines = []
lines.append("## Accuracy as an input: `mfrt render --max-error E`\n")
lines.append(f"Generated by `tools/accuracy-goal.sh` ({threads} thread(s), {repeat} repeats per setting of the "
             f"front, this run {seconds} s, fronts and pilots found in CACHE read from it rather than timed again: "
             f"delete it to measure afresh; a 2-core machine shared with other work). For each scene and E, "
             "`mfrt render SCENE --resolution 320x240 --max-error E --check` chose its settings from its 80x60 pilot "
             "search (the settings of `mfrt study --pareto`, cached; the pilot's RMSE accepted up to E / 1.25), "
             "rendered the frame, and the frame is compared here with its own 320x240 continuum-limit reference "
             "(tolerance 1e-5). *Time* is the chosen setting's render time and *cheapest* the fastest setting of "
             "the 320x240 Pareto front whose RMSE is at most E, both from the one `mfrt study --pareto` run at "
             "320x240 (median of the repeats), so their ratio is measured in one run. *check* is `--check`'s RMSE "
             "on 1000 random pixels rendered again by the reference. The fronts, every setting by family: "
             "[smoke](smoke/pareto.png), [mni_brain](mni_brain/pareto.png), [bunny_in_fog](bunny_in_fog/pareto.png), "
             "[thin_shell](thin_shell/pareto.png).\n")
lines.append("| scene | E | chosen settings | estimated (pilot) | check (1000 px) | measured RMSE | meets E | time s | cheapest on the front s | time / cheapest | cheapest setting |")
lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
for x in rows_out:
    ratio = x["time"] / x["cheapest_time"] if x["cheapest_time"] > 0 else float("nan")
    lines.append(f"| {x['scene']} | {x['e']} | {short(x['settings'])} | {x['estimated']:.3g} | {x['check']:.3g} | "
                 f"{x['measured']:.3g} | {'yes' if x['meets'] else '**no**'} | {x['time']:.4g} | "
                 f"{x['cheapest_time']:.4g} | {ratio:.2f} | {short(x['cheapest'])} |")
met = sum(x["meets"] for x in rows_out)
ratios = [x["time"] / x["cheapest_time"] for x in rows_out if x["cheapest_time"] > 0]
lines.append("")
lines.append(f"Goal (issue 20): measured RMSE at most E and time within 1.5x of the front's cheapest: E met in "
             f"{met} of {len(rows_out)} cases; time / cheapest {min(ratios):.2f}-{max(ratios):.2f} "
             f"(within 1.5x in {sum(r <= 1.5 for r in ratios)} of {len(ratios)}).\n")
# The error AOV against the true per-pixel error (largest premultiplied RGBA channel).
def read_channel(path, name):
    image = oiio.ImageInput.open(path)
    spec = image.spec()
    pixels = image.read_image(format="float")
    image.close()
    return pixels[..., list(spec.channelnames).index(name)].astype(np.float64)

def log_panel(values, lo=-6.0, hi=-1.0):
    # log10 of the error over [1e-6, 0.1] in matplotlib's viridis; exactly 0 stays black.
    from matplotlib import cm
    x = np.clip((np.log10(np.maximum(values, 1e-30)) - lo) / (hi - lo), 0.0, 1.0)
    rgb = cm.viridis(x)[..., :3]
    rgb[values <= 0.0] = 0.0
    return rgb

aov_rows = []
for line in open(aovs):
    a = json.loads(line)
    import csv
    with open(os.path.join(a["full"], "study.csv")) as f:
        ref_name = next(csv.DictReader(f))["reference"]
    ref = read_rgba(os.path.join(a["full"], ref_name))
    frame = read_rgba(a["frame"])
    truth = np.max(np.abs(frame.astype(np.float64) - ref), -1)
    estimate = read_channel(a["frame"], "error")
    floor = 2e-5  # below the reference's resolution (tolerance 1e-5 per interval)
    m = truth > floor
    coverage = float(np.mean(estimate[m] >= truth[m])) if m.any() else float("nan")
    median = float(np.median(estimate[m] / truth[m])) if m.any() else float("nan")
    aov_rows.append((a["scene"], int(m.sum()), truth.size, coverage, median))
    gap = np.ones((truth.shape[0], 8, 3))
    panel = np.concatenate([log_panel(truth), gap, log_panel(estimate)], 1).astype(np.float32)
    os.makedirs(os.path.dirname(a["png"]), exist_ok=True)
    out = oiio.ImageOutput.create(a["png"])
    out.open(a["png"], oiio.ImageSpec(panel.shape[1], panel.shape[0], 3, "uint8"))
    out.write_image(panel)
    out.close()

if aov_rows:
    lines.append("### The error AOV\n")
    lines.append("`output.aovs: [\"error\"]` at each scene's 1/255 choice above, one ray per pixel, against the "
                 "frame's continuum reference: per pixel the largest premultiplied RGBA channel's error. *Covered*: "
                 "the share of pixels whose estimate is at least the true error; *median*: of estimate / true "
                 "error; both over the pixels whose true error is above 2e-5 (below it the reference, at "
                 "tolerance 1e-5, cannot tell). Images: true error (left) and estimate (right), log10 from 1e-6 "
                 "(dark blue) to 0.1 (yellow, viridis); black: 0.\n")
    lines.append("| scene | measured pixels | covered | median estimate / true | images |")
    lines.append("|---|---|---|---|---|")
    for scene, n, total, coverage, median in aov_rows:
        lines.append(f"| {scene} | {n} of {total} | {100 * coverage:.1f} % | {median:.2f} | "
                     f"[error-aov.png]({scene}/error-aov.png) |")
    lines.append("")
    lines.append("Goal (issue 20): covered in at least 95 % of the pixels and at most 3x in the median, on every "
                 f"study scene: met on {sum(c >= 0.95 and m <= 3 for _, _, _, c, m in aov_rows)} of {len(aov_rows)}.\n")
os.makedirs(os.path.dirname(out_path), exist_ok=True)
open(out_path, "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
