#!/usr/bin/env bash
# MpiRender.*: `mpirun -np N mfrt render` against the single-process render (issue 21).
# Usage: mpi_render_test.sh MFRT_BINARY MPI_BUILT(ON|OFF) MPIEXEC CASE
#   CASE image-parallel:SCENE: N = 1, 2, 3, 4 give EXR pixels bit-identical to one process
#        (the tolerance is 0: pixels are gathered as computed, never re-composited), and the
#        --stats counts summed over the ranks equal one process's. CMake runs it for the
#        procedural volume with a mesh and the neighbour rule (default), the multi-field
#        decoder (two_scans), and the sparse .vdb with a mesh, lighting and shadows
#        (smoke_bunny_lit; skipped without data/).
#   CASE failing-rank: rank 1 of 2 is given a scene whose .vdb is missing (MPMD launch), then
#        a memory limit it cannot meet; each time the job ends with a non-zero exit, a message
#        naming rank 1 and the cause, and no image.
#   CASE killed-rank: one rank of 2 is killed with SIGKILL mid-render; mpirun ends non-zero
#        and no image is written. (`timeout` only guards against a hang; nothing is timed.)
#   CASE data-parallel:SCENE: --distribute data, N = 1..4, within 1e-6 of one process (the
#        line printed says whether bit-identical): procedural + mesh crossing the split planes
#        (default), decoder (two_scans), sparse .vdb (smoke), mesh in fog (bunny_in_fog), lit
#        volume + mesh (smoke_bunny_lit without shadows), a thin shell on the planes with
#        adaptive subdivision (thin_shell); shadows across ranks: the shadow grid
#        (shadows.method = field) on the lit bunny cloud with the bunny (smoke_bunny_lit_field)
#        and on the procedural volume lit by a directional and a point light with the torus
#        (default_lit_field), the decoder's shadow field swept over the ranks (shadow_field).
#        Every rank loaded at least its brick's active
#        voxels and at most 1/N of the whole volume's plus 10% (ghost layers). Then, with
#        empty space skipped by the volume's bounds only, -np 2 takes more samples than one
#        process (the grid points shared at the cuts): rays did cross brick faces inside the volume.
#   CASE data-parallel-termination:SCENE: --distribute data with early ray termination (the
#        bricks marched front to back in turn, each continuing from the composite in front):
#        N = 2, 3, 4 bit-identical to one process, at the scene's cut-off and at 0.5 (where many
#        rays stop), with the same count of early terminations (> 0 at 0.5): default, smoke,
#        bunny_in_fog, shadow_field; the shadow grid cases (smoke_bunny_lit_field,
#        default_lit_field) within 1e-6 (their grids' depths are sums over the ranks).
#   CASE study: `mpirun -np 2|3 mfrt study` writes the CSV one process writes, every column
#        equal but the timings (seconds_*), with runs reported from rank 1.
#   CASE refused: `mfrt info` over 2 ranks is refused with a message; so are the features
#        data-parallel cannot distribute yet (the neighbour rule, shadow rays
#        (shadows.method = rays), a lit sample outside the volume's box under the shadow grid,
#        the error-controlled rule), each by name.
# Exit 77 (skipped, with the reason) when mfrt was built without MPI.
set -uo pipefail
mfrt=$1 mpi=$2 mpiexec=$3 case=$4
root=$(cd "$(dirname "$0")/../.." && pwd)
if [ "$mpi" != ON ] && [ "$mpi" != TRUE ] && [ "$mpi" != 1 ]; then
  echo "skipped: mfrt was built without MPI (CMake found no MPI; install openmpi-bin libopenmpi-dev)"
  exit 77
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# One machine, any core count (CI has 2): oversubscribe, no binding.
run_mpi() { timeout 120 "$mpiexec" --oversubscribe --bind-to none "$@"; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
res=61x45  # 3 stripes of 16 rows, the last partial: -np 4 leaves rank 3 without rows

# The scene file ($scene), its extra settings ($extra) and the fields per source field of its
# volume ($fields: a decoder shadow field doubles the loaded voxels), the share of the whole a
# rank may load beyond 1/N ($slack, the ghost slabs) of data-parallel case
# SCENE; exits 77 (skipped) when its data is missing. The procedural scenes' cameras sit on
# the first split planes (x = 0, y = 0), so no ray would cross them inside the volume: moved off them.
data_scene() {
  local s=$1 f need=()
  extra=() fields=1 slack=0.1 scene=$root/scenes/$s.json
  case "$s" in
    smoke) need=(bunny_cloud.vdb) ;;
    bunny_in_fog) need=(mesh/bunny.obj) ;;
    smoke_bunny_lit|smoke_bunny_lit_field) need=(bunny_cloud.vdb mesh/bunny.obj) ;;
  esac
  # The shadow grid's rays march at shadows.step (3 voxels in smoke_bunny_lit): ghost slabs of
  # 1 + 3 voxels instead of 3, a larger share of a brick.
  [ "$s" = smoke_bunny_lit_field ] && slack=0.15
  for f in "${need[@]}"; do
    [ -f "$root/data/$f" ] || { echo "skipped: data/$f missing (tools/fetch-data.sh)"; exit 77; }
  done
  case "$s" in
    smoke_bunny_lit|smoke_bunny_lit_field)
      # A lit volume and a mesh, gradients read across brick faces, data paths made absolute for
      # the copy; smoke_bunny_lit without its `shadows` block, smoke_bunny_lit_field with the
      # shadow grid (shadows.method = field; shadow rays, the scene's own method, are refused).
      scene=$dir/scene_$s.json
      python3 - "$root/scenes/smoke_bunny_lit.json" "$root" "$scene" "$s" <<'EOF2'
import json, re, sys
text = re.sub(r"^\s*//.*$", "", open(sys.argv[1]).read(), flags=re.M)
j = json.loads(text.replace("../data/", sys.argv[2] + "/data/"))
if sys.argv[4] == "smoke_bunny_lit":
    del j["shadows"]
else:
    j["shadows"]["method"] = "field"
json.dump(j, open(sys.argv[3], "w"))
EOF2
      ;;
    default) extra=(--set "camera.position=[1.7,1.2,4.3]") ;;
    default_lit_field)
      # The procedural volume lit by a directional and a point light with the shadow grid; the
      # scene's torus (crossing the split planes) and a wider one that leaves the volume's box
      # (its points outside the grid's box: shadow rays through every brick, summed on rank 0),
      # both shadowed and shadowing.
      scene=$root/scenes/default.json
      extra=(--set "camera.position=[1.7,1.2,4.3]"
             --set 'meshes=[{"procedural": {"type": "torus", "majorRadius": 0.8, "minorRadius": 0.12}, "transform": {"rotate": [25, 1, 0, 0.3]}, "color": [0.85, 0.85, 0.8]}, {"procedural": {"type": "torus", "majorRadius": 1.4, "minorRadius": 0.15}, "transform": {"rotate": [25, 1, 0, 0.3]}, "color": [0.8, 0.7, 0.6]}]'
             --set 'lights=[{"type": "directional", "direction": [0.4, -1.0, -0.25], "intensity": 1.2}, {"type": "point", "position": [-1.5, 1.2, 1.8], "intensity": 3.0}]'
             --set 'volume.lighting={"emissive": 0.3, "diffuse": 0.9, "specular": 0.1, "shininess": 16}'
             --set shadows.method=field --set shadows.fieldResolution=32) ;;
    two_scans) extra=(--set "camera.position=[1.5,1.0,3.8]") ;;
    # A thin opaque shell cut by every split plane, with adaptive subdivision.
    thin_shell) extra=(--set "camera.position=[1.2,0.8,2.9]" --set integrator.maxSubdivisionDepth=4) ;;
    # The decoder's shadow field (swept across the light at load, over the ranks).
    # Its blobs fill a small box densely (about 76 voxels across), so the ghost slabs (4 voxels
    # here: one more for the shadow field's dilation) are a larger share of a brick: slack 0.2.
    shadow_field) extra=(--set "camera.position=[1.3,0.9,3.9]"); fields=2 slack=0.2 ;;
  esac
}

# Compares EXR images A and B within TOLERANCE on every channel (0: bit-identical); sets
# $verdict to what was found, or fails with LABEL.
compare_images() {  # a b tolerance label
  idiff -a -fail "$3" -failpercent 0 -warn 0 "$1" "$2" >"$dir/diff" 2>&1 ||
    fail "$4: differs from one process by more than $3: $(cat "$dir/diff")"
  if grep -q "Max error" "$dir/diff"; then
    verdict="max abs difference $(grep -o 'Max error *= *[^ ]*' "$dir/diff" | sed 's/.*= *//')"
  else
    verdict="bit-identical (max abs difference 0)"
  fi
}

case "$case" in
image-parallel:*)
  s=${case#image-parallel:}
  if [ "$s" = smoke_bunny_lit ] && { [ ! -f "$root/data/bunny_cloud.vdb" ] || [ ! -f "$root/data/mesh/bunny.obj" ]; }; then
    echo "skipped: data/bunny_cloud.vdb or data/mesh/bunny.obj missing (tools/fetch-data.sh)"
    exit 77
  fi
  {
    "$mfrt" render "$root/scenes/$s.json" --resolution $res -q -o "$dir/$s.exr" --stats "$dir/$s.json" \
      >/dev/null || fail "$s: single process"
    rays=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['counts']['rays'])" "$dir/$s.json")
    for n in 1 2 3 4; do
      out=$dir/$s.np$n.exr
      run_mpi -np $n "$mfrt" render "$root/scenes/$s.json" --resolution $res -q -o "$out" \
        --stats "$dir/$s.np$n.json" >"$dir/log" 2>&1 || fail "$s -np $n: $(cat "$dir/log")"
      # Every channel of every pixel equal (idiff with all thresholds 0; the files differ
      # only in their DateTime).
      idiff -a -fail 0 -failpercent 0 -warn 0 "$dir/$s.exr" "$out" >"$dir/diff" 2>&1 ||
        fail "$s -np $n: image differs from one process: $(cat "$dir/diff")"
      python3 - "$dir/$s.np$n.json" "$rays" "$n" <<'EOF' || fail "$s -np $n: statistics"
import json, sys
j = json.load(open(sys.argv[1])); rays = int(sys.argv[2]); n = int(sys.argv[3])
d = j["distributed"]
assert d["ranks"] == n and len(d["perRank"]) == n, d
assert j["counts"]["rays"] == rays, (j["counts"]["rays"], rays)
assert sum(r["counts"]["rays"] for r in d["perRank"]) == rays
assert sum(r["pixels"] for r in d["perRank"]) == 61 * 45
EOF
      echo "$s -np $n: bit-identical (max abs difference 0), rays $rays"
    done
  }
  ;;
data-parallel:*)
  # Bricks of a k-d tree, (C, T) segments composited on rank 0: N = 1..4 against one process
  # with the same settings, within 1e-6 on every channel (and reported when bit-identical).
  # Settings data-parallel needs: fixed rays per pixel (--spp), no early termination.
  s=${case#data-parallel:}
  data_scene "$s"
  opts=(--resolution $res -q --spp 4 --set integrator.terminationTransparency=0 "${extra[@]}")
  "$mfrt" render "$scene" "${opts[@]}" -o "$dir/$s.exr" --stats "$dir/$s.json" >/dev/null || fail "$s: single process"
  single=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['counts']['samples'])" "$dir/$s.json")
  for n in 1 2 3 4; do
    out=$dir/$s.np$n.exr
    run_mpi -np $n "$mfrt" render "$scene" "${opts[@]}" --distribute data -o "$out" \
      --stats "$dir/$s.np$n.json" >"$dir/log" 2>&1 || fail "$s -np $n: $(cat "$dir/log")"
    compare_images "$dir/$s.exr" "$out" 1e-6 "$s -np $n"
    python3 - "$dir/$s.np$n.json" "$n" "$single" "$fields" "$slack" <<'EOF2' || fail "$s -np $n: statistics"
import json, sys
j = json.load(open(sys.argv[1])); n = int(sys.argv[2]); single = int(sys.argv[3]); fields = int(sys.argv[4])
slack = float(sys.argv[5])
d = j["distributed"]
assert d["mode"] == "data" and len(d["perRank"]) == n, d
samples = j["counts"]["samples"]
assert sum(r["counts"]["samples"] for r in d["perRank"]) == samples
# (The sum is not compared with one process's here: each rank skips empty space by its own
# blocks, which can leave out zero-opacity samples one process's merged boxes take; the
# crossing check below uses the volume's bounds instead.)
assert n == 1 or sum(1 for r in d["perRank"] if r["counts"]["samples"] > 0) >= 2, "one rank did all the work"
# Each rank loaded only its brick and the ghost layer (docs/distributed.md): at least its
# brick's active voxels, at most 1/N of the whole volume's plus 10% ($slack; the ghost slabs along
# the split planes, 2 + ceil(step) voxels deep), and with N > 1 less than the whole. The
# whole volume's figure counts the source fields; a decoder shadow field, derived at load on
# the source fields' voxels dilated by one, holds about as many again (fields = 2).
whole = d["activeVoxels"]
assert whole > 0 and d["ghostVoxels"] >= 3, d
for r in d["perRank"]:
    loaded = r["loadedActiveVoxels"]
    assert loaded >= r["activeVoxels"], (r["rank"], loaded, r["activeVoxels"])
    assert loaded <= fields * whole * (1.0 / n + slack), (r["rank"], loaded, whole, n)
    assert n == 1 or loaded < fields * whole, (r["rank"], loaded, whole)
EOF2
    echo "$s -np $n (data-parallel): $verdict; samples $(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['counts']['samples'])" "$dir/$s.np$n.json") (one process $single); active voxels per rank (brick/loaded of whole): $(python3 -c "import json,sys; d=json.load(open(sys.argv[1]))['distributed']; print([(r['activeVoxels'], r['loadedActiveVoxels']) for r in d['perRank']], d['activeVoxels'])" "$dir/$s.np$n.json")"
  done
  # Rays cut at brick faces inside the volume (what this test is for): with empty space
  # skipped only by the volume's bounds (the same box on every rank and in one process), the
  # ranks take every sample of one process plus the grid point each cut shares, so more.
  bopts=("${opts[@]}" --set integrator.emptySpaceSkipping=bounds)
  "$mfrt" render "$scene" "${bopts[@]}" -o "$dir/$s.b.exr" --stats "$dir/$s.b.json" >/dev/null || fail "$s: single process, bounds"
  run_mpi -np 2 "$mfrt" render "$scene" "${bopts[@]}" --distribute data -o "$dir/$s.b2.exr" \
    --stats "$dir/$s.b2.json" >"$dir/log" 2>&1 || fail "$s -np 2, bounds: $(cat "$dir/log")"
  compare_images "$dir/$s.b.exr" "$dir/$s.b2.exr" 1e-6 "$s -np 2, bounds"
  python3 - "$dir/$s.b.json" "$dir/$s.b2.json" <<'EOF2' || fail "$s -np 2, bounds: no ray crossed a brick face inside the volume"
import json, sys
single = json.load(open(sys.argv[1]))["counts"]["samples"]
split = json.load(open(sys.argv[2]))["counts"]["samples"]
print(f"bounds skipping: samples {split} over 2 ranks, {single} in one process")
assert split > single, (split, single)
EOF2
  ;;
failing-rank)
  # Rank 0 gets a good scene, rank 1 one whose .vdb does not exist.
  cp "$root/scenes/default.json" "$dir/good.json"
  cat >"$dir/bad.json" <<EOF
{ "camera": { "position": [0, 0, 4], "lookAt": [0, 0, 0], "resolution": [32, 32] },
  "volume": { "file": "$dir/missing.vdb", "grid": "density",
              "transferFunction": { "range": [0, 1], "color": [[0, 1, 1, 1], [1, 1, 1, 1]], "opacity": [[0, 0], [1, 0.1]] } } }
EOF
  run_mpi -np 1 "$mfrt" render "$dir/good.json" --resolution 32x32 -q -o "$dir/x.exr" : \
    -np 1 "$mfrt" render "$dir/bad.json" -q -o "$dir/x.exr" >"$dir/log" 2>&1
  code=$?
  [ $code != 0 ] || fail "exit code 0: $(cat "$dir/log")"
  [ $code != 124 ] || fail "hang: $(cat "$dir/log")"
  grep -q "rank 1 of 2: .*missing.vdb" "$dir/log" || fail "message: $(cat "$dir/log")"
  [ ! -e "$dir/x.exr" ] || fail "an image was written"
  ls -a "$dir" | grep -q '\.x\.exr\.tmp' && fail "a temporary file was left"
  echo "failing-rank: exit $code, $(grep -m1 'rank 1 of 2' "$dir/log")"
  # Rank 1 over its memory limit (--max-memory): the same, with the memory named.
  run_mpi -np 1 "$mfrt" render "$dir/good.json" --resolution 32x32 -q -o "$dir/x.exr" : \
    -np 1 "$mfrt" render "$dir/good.json" --resolution 32x32 -q -o "$dir/x.exr" --max-memory 1K >"$dir/log" 2>&1
  code=$?
  [ $code != 0 ] && [ $code != 124 ] || fail "memory limit: exit $code: $(cat "$dir/log")"
  grep -q "rank 1 of 2: .*more than the limit of 1 KiB" "$dir/log" || fail "memory message: $(cat "$dir/log")"
  [ ! -e "$dir/x.exr" ] || fail "an image was written"
  echo "failing-rank: exit $code, $(grep -m1 'rank 1 of 2' "$dir/log")"
  ;;
killed-rank)
  # Long enough to be killed mid-render on any machine (tens of seconds of work per rank).
  run_mpi -np 2 "$mfrt" render "$root/scenes/default.json" --resolution 640x480 --spp 64 -q \
    -o "$dir/k.exr" >"$dir/log" 2>&1 &
  launcher=$!
  victim=
  for _ in $(seq 100); do  # a rank: a process running $mfrt itself with this test's output
    victim=$(pgrep -f "^$mfrt render .*$dir/k.exr" | tail -1)
    [ -n "$victim" ] && break
    sleep 0.1
  done
  [ -n "$victim" ] || { kill $launcher 2>/dev/null; fail "no rank process found"; }
  sleep 1
  kill -9 "$victim"
  wait $launcher
  code=$?
  [ $code != 0 ] || fail "exit code 0 after a rank was killed"
  [ $code != 124 ] || fail "hang after a rank was killed"
  [ ! -e "$dir/k.exr" ] || fail "an image was written"
  grep -q "signal 9" "$dir/log" || fail "mpirun did not report the killed rank: $(cat "$dir/log")"
  echo "killed-rank: mpirun exit $code: $(grep -m1 'signal 9' "$dir/log")"
  ;;
refused)
  run_mpi -np 2 "$mfrt" info "$root/scenes/default.json" >"$dir/log" 2>&1 && fail "info over 2 ranks ran"
  grep -q "mfrt info over 2 MPI ranks: a per-process command" "$dir/log" || fail "message: $(cat "$dir/log")"
  echo "refused: $(grep -m1 'per-process command' "$dir/log")"
  # Data-parallel refuses, naming the feature, what it cannot distribute yet; no image.
  expect_refusal() {  # message-fragment, render arguments...
    local want=$1; shift
    run_mpi -np 2 "$mfrt" render "$@" --resolution 16x16 -q --distribute data -o "$dir/r.exr" >"$dir/log" 2>&1 &&
      fail "data-parallel rendered $*"
    grep -q -- "$want" "$dir/log" || fail "message for $*: $(cat "$dir/log")"
    [ ! -e "$dir/r.exr" ] || fail "an image was written for $*"
    echo "refused: $(grep -m1 -- "$want" "$dir/log")"
  }
  expect_refusal "the neighbour rule" "$root/scenes/default.json" --set integrator.terminationTransparency=0
  # Shadow rays from every shaded sample cross bricks (the shadow grid, shadows.method = field,
  # and the decoder's shadow field are distributed: data-parallel:*_field, shadow_field).
  expect_refusal "shadow rays (shadows.method = rays)" "$root/scenes/default.json" --spp 1 \
    --set integrator.terminationTransparency=0 --set 'lights=[{"type": "directional", "direction": [1, -0.1, 0]}]' \
    --set shadows.method=rays
  # The shadow grid with a visible background (opacity at value 0): lit samples outside the
  # volume's box, which one process marches a shadow ray from, stop the render by name.
  expect_refusal "a lit volume sample outside the volume's box" "$root/scenes/default.json" --spp 1 \
    --set integrator.terminationTransparency=0 --set 'lights=[{"type": "directional", "direction": [0.4, -1.0, -0.25]}]' \
    --set 'volume.lighting={"diffuse": 0.9}' --set shadows.method=field \
    --set 'volume.transferFunction.opacity=[[0.0, 0.01], [1.2, 0.08]]'
  expect_refusal "error-controlled adaptive rule" "$root/scenes/thin_shell.json" --spp 1 \
    --set integrator.terminationTransparency=0 --set integrator.adaptive=errorEstimate --set integrator.maxSubdivisionDepth=4
  ;;
data-parallel-termination:*)
  s=${case#data-parallel-termination:}
  data_scene "$s"
  # The shadow grid's depths are summed over the ranks (docs/distributed.md, "Shadows"): equal
  # to one process within 1e-6, not promised bit for bit; everything else bit-identical.
  tol=0
  case "$s" in *_lit_field) tol=1e-6 ;; esac
  for cut in scene 0.5; do
    # The scalar kernel: a ray resumed from the composite in front gives its bits exactly;
    # the packet kernel (integrator.simd, the default) regroups its packets there and agrees
    # to float rounding (6e-8 measured on default.json), not bit for bit.
    opts=(--resolution $res -q --spp 4 "${extra[@]}" --set integrator.simd=false)
    [ $cut = scene ] || opts+=(--set integrator.terminationTransparency=$cut)
    "$mfrt" render "$scene" "${opts[@]}" -o "$dir/$s.exr" --stats "$dir/$s.json" >/dev/null ||
      fail "$s: single process"
    for n in 2 3 4; do
      run_mpi -np $n "$mfrt" render "$scene" "${opts[@]}" --distribute data -o "$dir/$s.np$n.exr" \
        --stats "$dir/$s.np$n.json" >"$dir/log" 2>&1 || fail "$s -np $n, cut-off $cut: $(cat "$dir/log")"
      compare_images "$dir/$s.exr" "$dir/$s.np$n.exr" $tol "$s -np $n, cut-off $cut"
      python3 - "$dir/$s.json" "$dir/$s.np$n.json" "$cut" <<'EOF2' || fail "$s -np $n, cut-off $cut: statistics"
import json, sys
one = json.load(open(sys.argv[1]))["counts"]; split = json.load(open(sys.argv[2]))["counts"]
assert split["earlyTerminations"] == one["earlyTerminations"], (split["earlyTerminations"], one["earlyTerminations"])
assert sys.argv[3] == "scene" or one["earlyTerminations"] > 0, "no ray terminated early"
print(f"early terminations {split['earlyTerminations']} (one process {one['earlyTerminations']})")
EOF2
      echo "$s -np $n, cut-off $cut: $verdict"
    done
  done
  ;;
study)
  # `mfrt study` over ranks: run i on rank i mod N, the reference image-parallel; the CSV
  # rank 0 writes equals one process's in every column but the timings (seconds_*).
  args=("$root/scenes/default.json" --vary integrator.step=0.5,1,2 --vary integrator.maxSubdivisionDepth=0,2
        --set integrator.terminationTransparency=0 --repeat 1 --resolution 40x30 --reference-tolerance 1e-3 --no-plot)
  "$mfrt" study "${args[@]}" -o "$dir/one" >"$dir/log" 2>&1 || fail "study, one process: $(cat "$dir/log")"
  for n in 2 3; do
    run_mpi -np $n "$mfrt" study "${args[@]}" -o "$dir/np$n" >"$dir/log" 2>&1 || fail "study -np $n: $(cat "$dir/log")"
    grep -q "(rank 1)" "$dir/log" || fail "study -np $n: no run reported from rank 1: $(cat "$dir/log")"
    python3 - "$dir/one/study.csv" "$dir/np$n/study.csv" <<'EOF2' || fail "study -np $n: CSV differs from one process"
import csv, sys
one = list(csv.DictReader(open(sys.argv[1])))
split = list(csv.DictReader(open(sys.argv[2])))
assert len(one) == len(split) == 5, (len(one), len(split))
for a, b in zip(one, split):
    for k in a:
        if k.startswith("seconds_"):
            assert float(b[k]) > 0, (k, b[k])
            continue
        assert a[k] == b[k], (k, a[k], b[k])
print(f"{len(split)} rows equal to one process's outside seconds_*; rmse_rgba {[r['rmse_rgba'] for r in split]}")
EOF2
    echo "study -np $n: CSV equal to one process's (timing columns excepted)"
  done
  ;;
*) fail "unknown case $case" ;;
esac
