#!/usr/bin/env bash
# Regenerates docs/studies.md: `mfrt study` sweeps (fixed steps, and adaptive sampling with
# the threshold varied) on three scenes, their CSVs and plots under docs/studies/<scene>/,
# the eq. (23) cell table, and a row-by-row comparison of the errors with the previous run
# (docs/studies/rerun.csv). One command:
#   tools/make-studies.sh            # reuses cached references in out/studies-cache
#   tools/make-studies.sh --fresh    # renders the references again (slow: minutes per scene)
# Environment: MFRT (binary; default build/tools/mfrt), THREADS (default 1: the machine is
# shared, so times are single-thread), REPEAT (default 3), STUDY_CACHE (reference EXRs and
# working CSVs; default out/studies-cache; never committed), MFRT_PYTHON (default
# /usr/bin/python3, which has Debian's python3-matplotlib). The scenes read data/
# (tools/fetch-data.sh); scenes whose data is absent are skipped with a message (and said so
# in the report).
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
mfrt=${MFRT:-$root/build/tools/mfrt}
threads=${THREADS:-1}
repeat=${REPEAT:-3}
cache=${STUDY_CACHE:-$root/out/studies-cache}
python=${MFRT_PYTHON:-/usr/bin/python3}
[ -x "$python" ] || python=python3
docs=$root/docs/studies
tolerance=1e-5
fresh=0
case "${1:-}" in
  "") ;;
  --fresh) fresh=1 ;;
  *) echo "usage: $0 [--fresh]" >&2; exit 2 ;;
esac

[ -x "$mfrt" ] || { echo "make-studies: no mfrt binary at $mfrt (build first, or set MFRT)" >&2; exit 1; }
"$python" -c 'import matplotlib' 2>/dev/null ||
  echo "make-studies: matplotlib missing for $python (apt-get install python3-matplotlib): CSVs and the report are written, plots are not" >&2

mkdir -p "$docs" "$cache"
start=$(date +%s)
entries=$(mktemp)
trap 'rm -f "$entries"' EXIT
rerun_tmp=$cache/rerun.csv.new
: > "$rerun_tmp"

# study NAME TITLE SCENE RESOLUTION NEEDS ABOUT FIXED_STEPS STEP/DEPTH/THRESHOLDS...
# (one fixed-step series, then one adaptive series per STEP/DEPTH/THRESHOLDS argument)
study() {
  local name=$1 title=$2 scene=$3 res=$4 needs=$5 about=$6 steps=$7
  shift 7
  local adaptive=("$@")
  local work=$cache/$name out=$docs/$name
  local common=(--resolution "$res" --threads "$threads" --repeat "$repeat" --reference-tolerance "$tolerance" --no-plot -o "$work")
  if [ ! -e "$needs" ]; then
    echo "== $name: SKIPPED: $needs is absent (see docs/data.md; tools/fetch-data.sh --offline)" >&2
    printf '{"name": "%s", "title": "%s", "scene": "%s", "skipped": "%s is absent on the machine that made this report"},\n' \
      "$name" "$title" "$scene" "${needs#"$root"/}" >> "$entries"
    return
  fi
  mkdir -p "$work" "$out"
  ((fresh)) && rm -f "$work"/reference-*.exr
  # The previous run's rows, for the reproducibility check.
  rm -f "$work/prev.csv"
  [ -s "$out/study.csv" ] && cp "$out/study.csv" "$work/prev.csv"
  rm -f "$work/study.csv"
  local commands="\"mfrt study $scene --vary integrator.step=$steps ${common[*]/#$work/DIR}\""
  echo "== $name: fixed steps"
  "$mfrt" study "$root/$scene" --vary "integrator.step=$steps" "${common[@]}"
  local spec base depth eps feature
  for spec in "${adaptive[@]}"; do
    if [[ $spec == e:* ]]; then
      # The error-controlled rule: e:STEP/DEPTH/TOLERANCES/FEATURE_VOXELS.
      IFS=/ read -r base depth eps feature <<< "${spec#e:}"
      echo "== $name: error-controlled (step $base, depth $depth, featureVoxels $feature, tolerance varied)"
      local sets=(--set integrator.adaptive=errorEstimate --set "integrator.step=$base"
                  --set "integrator.maxSubdivisionDepth=$depth" --set "integrator.featureVoxels=$feature")
      "$mfrt" study "$root/$scene" --vary "integrator.errorTolerance=$eps" "${sets[@]}" "${common[@]}"
      commands+=", \"mfrt study $scene --vary integrator.errorTolerance=$eps ${sets[*]} ${common[*]/#$work/DIR}\""
      continue
    fi
    IFS=/ read -r base depth eps <<< "$spec"
    echo "== $name: adaptive (step $base, depth $depth, threshold varied)"
    "$mfrt" study "$root/$scene" --vary "integrator.transparencyThreshold=$eps" \
      --set "integrator.step=$base" --set "integrator.maxSubdivisionDepth=$depth" "${common[@]}"
    commands+=", \"mfrt study $scene --vary integrator.transparencyThreshold=$eps --set integrator.step=$base --set integrator.maxSubdivisionDepth=$depth ${common[*]/#$work/DIR}\""
  done
  # The scene path in the CSV relative to the repository, so the committed CSV is portable.
  sed "s#^$root/##" "$work/study.csv" > "$out/study.csv.tmp" && mv "$out/study.csv.tmp" "$out/study.csv"
  "$python" "$root/tools/plot_study.py" "$out/study.csv" -o "$out/study.png" \
    --title "$title ($scene), ${res}, $threads thread(s), median of $repeat" || true
  if [ -s "$work/prev.csv" ]; then
    "$python" - "$work/prev.csv" "$out/study.csv" "$name" >> "$rerun_tmp" <<'EOF'
import csv, sys
prev = {(r["key"], r["value"], r["settings"]): r for r in csv.DictReader(open(sys.argv[1]))}
for r in csv.DictReader(open(sys.argv[2])):
    p = prev.get((r["key"], r["value"], r["settings"]))
    if p is None:
        continue
    print(",".join([sys.argv[3], r["key"], r["value"], '"%s"' % r["settings"], p["rmse_rgba"], r["rmse_rgba"],
                    repr(float(r["rmse_rgba"]) - float(p["rmse_rgba"])), p["rmse_t"], r["rmse_t"],
                    repr(float(r["rmse_t"]) - float(p["rmse_t"])), r["rmse_rgba_spread"], p["seconds_median"],
                    r["seconds_median"]]))
EOF
  fi
  printf '{"name": "%s", "title": "%s", "scene": "%s", "resolution": "%s", "about": "%s", "commands": [%s]},\n' \
    "$name" "$title" "$scene" "$res" "$about" "$commands" >> "$entries"
}

study smoke "Sparse smoke VDB" scenes/smoke.json 320x240 "$root/data/bunny_cloud.vdb" \
  "The bunny cloud (tools/fetch-data.sh: a fog grid made from the Stanford bunny by tools/make_cloud.py): one sparse float grid, voxel 0.02 world units." \
  16,8,4,2,1,0.5 4/3/0.1,0.03,0.01,0.003,0.001 2/3/0.1,0.03,0.01,0.003,0.001 \
  e:8/5/10,3,1,0.3,0.1,0.03/0 e:4/4/10,3,1,0.3,0.1/0 e:8/5/10,3,1,0.3/3
study mni_brain "MRI multi-field volume" scenes/mni_brain.json 320x240 "$root/data/mni.vdb" \
  "MNI ICBM152 T1 with grey- and white-matter probability maps: three fields through the decoder (T1 gives opacity, the tissue maps colour), voxel 1 mm." \
  16,8,4,2,1,0.5 4/3/0.1,0.03,0.01,0.003,0.001 2/3/0.1,0.03,0.01,0.003,0.001 \
  e:8/5/10,3,1,0.3,0.1,0.03/0 e:4/4/10,3,1,0.3,0.1/0
study bunny_in_fog "Hybrid: mesh in fog" scenes/bunny_in_fog.json 320x240 "$root/data/mesh/bunny.obj" \
  "Stanford bunny (opaque triangles through Embree) inside thin procedural blob fog, voxel 0.02: volume in front of, around and behind a surface. The fog is smooth, so far coarser steps are needed before error shows." \
  64,32,16,8,4,2 32/3/0.1,0.03,0.01,0.003,0.001,0.0003 16/3/0.1,0.03,0.01,0.003,0.001 \
  e:32/5/30,10,3,1,0.3,0.1/0 e:16/4/30,10,3,1,0.3/0
study thin_shell "Thin feature: a shell in empty space" scenes/thin_shell.json 320x240 "$root/scenes/thin_shell.json" \
  "Procedural: an opaque band of a smooth blob field's transfer function, a shell about 1.4 voxels thick around a faint core (voxel 0.02). A coarse fixed step jumps over it; only the block bounds see it between samples." \
  8,4,2,1,0.5,0.25 4/3/0.1,0.03,0.01,0.003,0.001 e:8/6/1,0.3,0.1,0.03,0.01/0 e:8/6/10,3,1,0.3,0.1,0.03/2 e:8/6/10,3,1,0.3,0.1,0.03/3 e:8/7/3,1,0.3,0.1,0.03/3

"$mfrt" study --cell-table > "$docs/cell_table.txt"

if [ -s "$rerun_tmp" ]; then
  { echo "scene,key,value,settings,rmse_rgba_prev,rmse_rgba_now,rmse_rgba_diff,rmse_t_prev,rmse_t_now,rmse_t_diff,rmse_rgba_spread_now,seconds_prev,seconds_now"
    cat "$rerun_tmp"; } > "$docs/rerun.csv"
fi
rm -f "$rerun_tmp"

elapsed=$(( $(date +%s) - start ))
{
  echo '{"command": "tools/make-studies.sh",'
  printf '"setup": "mfrt %s, %s thread(s) (%s), %s repeats per setting, reference tolerance %s, default terminationTransparency 1e-4; this run took %s s",\n' \
    "$(git -C "$root" describe --always --dirty 2>/dev/null || echo '?')" "$threads" "$(nproc) cores, shared with other work" "$repeat" "$tolerance" "$elapsed"
  echo '"threads_note": "Times are single-thread render phases (build and load excluded) on a machine shared with other engineers, so they carry noise; samples per ray are exact.",'
  echo "\"repeat\": $repeat,"
  echo '"scenes": ['
  sed '$ s/,$//' "$entries"
  echo ']}'
} > "$docs/meta.json"
"$python" "$root/tools/plot_study.py" --report "$docs" -o "$root/docs/studies.md"
echo "== docs/studies.md written ($elapsed s)"
