#!/usr/bin/env python3
"""Equal quality against vdb_render (issue 16, part 3's second ratio), run by
`EQUAL=1 tools/compare-vdb-render.sh`: each renderer at its fastest settings whose image is
within RMS 1/255 (RGB, premultiplied) of a converged reference of the same lit smoke.

The medium is the comparison scene's without a density threshold (opacity linear in density
from 0): vdb_render's -cutoff is both a density threshold and its termination rule (a ray stops
once 3 T^2 < cutoff and keeps the T it reached), so it is one of vdb_render's speed settings
here, not part of the medium (at the script's 0.005 vdb_render levelled off at RMS 0.0065 down to
step 0.125 even against a reference with that threshold, so it is not among the candidates). The reference is mfrt's own linear rule at a fine step (REF_STEP voxels, primary
and shadow, termination 1e-4); the same at twice the step shows its convergence (the printed
RMS between the two bounds the reference's own error for a first-order rule).

Candidates, timed as whole processes (best of RUNS, 2 threads), in ladders of rising cost; a
ladder stops at its first candidate within 1/255 (the later ones cost more):
  vdb_render: per -cutoff (1e-3, 1e-4), -step / -shadowstep from 1 / 3 down to 0.125;
  mfrt: per rule (linear, riemann), shadow rays or the shadow grid (shadows.method "field",
        256 points), termination at the script's T or 1e-3, steps from 1 down to 0.25; and the
        paper's shadow field combined by the decoder (volume.fields[].shadow, no shadow ray).
Usage: vdb_render_equal_quality.py MFRT SCENE_JSON VDB_ARGS_JSON OUT_DIR RUNS
  SCENE_JSON: the comparison scene written by compare-vdb-render.sh;
  VDB_ARGS_JSON: vdb_render's command line without -step, -shadowstep, -cutoff and the output.
Env: REF_STEP (0.125), CANDIDATES=quick (one short ladder each, for a smoke test).
"""
import json
import math
import os
import subprocess
import sys
import time

TARGET = 1.0 / 255.0


def rms(a, b):
    """RMS difference of two images' RGB (premultiplied), by oiiotool as compare-vdb-render.sh."""
    r = subprocess.run(["oiiotool", a, "--ch", "R,G,B", b, "--ch", "R,G,B", "--diff"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in r.stdout.splitlines():
        if "RMS error" in line:
            return float(line.split("=")[1])
    raise SystemExit(f"oiiotool --diff {a} {b} gave no RMS:\n{r.stdout}")


def timed(cmd, runs):
    """Best whole-process wall time of `runs` runs; raises with the output on failure."""
    best = math.inf
    for _ in range(runs):
        start = time.monotonic()
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0:
            raise SystemExit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stdout}")
        best = min(best, time.monotonic() - start)
    return best


def mfrt_variant(scene, out, step, shadow_step, quadrature, termination, method="rays", resolution=64):
    """The comparison scene without its density threshold, at these settings, written to `out`."""
    j = json.loads(json.dumps(scene))
    tf = j["volume"]["transferFunction"]
    tf["opacity"] = [[tf["range"][0], 0.0], [tf["range"][1], 1.0]]  # opacity linear in density from 0
    j["integrator"].update({"step": step, "quadrature": quadrature, "terminationTransparency": termination})
    j["shadows"] = {"method": method, "step": shadow_step}
    if method == "field":
        j["shadows"]["fieldResolution"] = resolution
    with open(out, "w") as f:
        json.dump(j, f)
    return out


def decoder_shadow_variant(scene, out, step, termination):
    """The same medium unlit, its light through the paper's shadow field (section 2): fields
    (density, s), L0(density) = (albedo x light, opacity), L1(s) = (1 - s, 1 - s, 1 - s, 1),
    op10 multiply; s swept once at load across the directional light (volume/shadow_field.h)."""
    j = json.loads(json.dumps(scene))
    volume = j["volume"]
    tf = volume["transferFunction"]
    light = j["lights"][0]
    radiance = [c * light.get("intensity", 1.0) for c in light["color"]]
    colour = [a * b for a, b in zip(tf["color"][0][1:], radiance)]
    j["volume"] = {
        "file": volume["file"],
        "fields": [{"name": "density", "grid": volume["grid"]}, {"name": "shadow", "shadow": {"light": 0}}],
        "decoder": {
            "L0": {"field": "density", "table": {"range": tf["range"], "color": [[tf["range"][0]] + colour],
                                                 "opacity": [[tf["range"][0], 0.0], [tf["range"][1], 1.0]],
                                                 "bits": tf.get("bits", 16)}},
            "L1": {"field": "shadow", "table": {"range": [0, 1], "rgba": [[0, 1, 1, 1, 1], [1, 0, 0, 0, 1]]}},
            "op10": "multiply"},
        "classification": "interpolateThenClassify",
    }
    j.pop("shadows", None)
    j["integrator"].update({"step": step, "quadrature": "linear", "terminationTransparency": termination})
    with open(out, "w") as f:
        json.dump(j, f)
    return out


def main():
    mfrt, scene_path, vdb_args_path, out_dir, runs = sys.argv[1:6]
    runs = int(runs)
    os.makedirs(out_dir, exist_ok=True)
    with open(scene_path) as f:
        scene = json.load(f)
    with open(vdb_args_path) as f:
        vdb_args = json.load(f)
    termination = scene["integrator"]["terminationTransparency"]
    ref_step = float(os.environ.get("REF_STEP", "0.125"))
    quick = os.environ.get("CANDIDATES") == "quick"
    render = lambda js, exr: [mfrt, "render", js, "-q", "--threads", "2", "-o", exr]

    # The converged reference and its check at twice the step (cached by resolution and step).
    res = "x".join(str(v) for v in scene["camera"]["resolution"])
    refs = []
    for s in (ref_step, 2 * ref_step):
        exr = os.path.join(out_dir, f"reference-unthresholded-{res}-{s}.exr")
        if not os.path.exists(exr):
            js = mfrt_variant(scene, os.path.join(out_dir, f"reference-{s}.json"), s, s, "linear", 1e-4)
            seconds = timed(render(js, exr + ".tmp.exr"), 1)
            os.replace(exr + ".tmp.exr", exr)
            print(f"reference: mfrt linear rule, step = shadow step = {s} voxel, termination 1e-4: {seconds:.1f} s")
        refs.append(exr)
    reference = refs[0]
    print(f"reference convergence: RMS(step {ref_step} vs {2 * ref_step}) = {rms(refs[0], refs[1]):.2e} "
          f"(target 1/255 = {TARGET:.2e})")

    rows = []

    def consider(renderer, settings, cmd, exr):
        seconds = timed(cmd, runs)
        error = rms(exr, reference)
        rows.append((renderer, settings, seconds, error))
        print(f"  {renderer:10s} {settings:62s} {seconds:7.2f} s  RMS {error:.5f}  {'pass' if error <= TARGET else ''}",
              flush=True)

    print("candidates (whole process, best of %d, 2 threads; RMS against the reference):" % runs)
    def ladder(candidates):
        """Runs (renderer, settings, command, image) in order of rising cost up to the first pass."""
        for renderer, settings, cmd, exr in candidates:
            consider(renderer, settings, cmd, exr)
            if rows[-1][3] <= TARGET:
                return

    vdb_steps = [(1, 3), (1, 1), (0.5, 1), (0.5, 0.5), (0.25, 0.5), (0.25, 0.25), (0.125, 0.25)]
    cutoffs = [1e-3] if quick else [1e-3, 1e-4]
    for cutoff in cutoffs:
        exr = os.path.join(out_dir, "vdb.exr")
        ladder([("vdb_render", f"-cutoff {cutoff:g} -step {step} -shadowstep {sstep}",
                 vdb_args[:2] + [exr] + vdb_args[2:] +
                 ["-cutoff", str(cutoff), "-step", str(step), "-shadowstep", str(sstep)], exr)
                for step, sstep in (vdb_steps[2:4] if quick else vdb_steps)])

    ray_steps = [(1, 3), (1, 1.5), (0.5, 1.5), (0.5, 1), (0.35, 1), (0.25, 0.5)]
    grid_steps = [(1, 1), (0.5, 1), (0.35, 1), (0.25, 0.5)]
    families = [("linear", "rays", termination)] if quick else [
        (q, m, t) for q in ("linear", "riemann") for m in ("rays", "field") for t in (termination, 1e-3)]
    for quadrature, method, term in families:
        steps = ray_steps if method == "rays" else grid_steps
        exr = os.path.join(out_dir, "mfrt.exr")
        candidates = []
        for step, sstep in (steps[2:4] if quick else steps):
            js = mfrt_variant(scene, os.path.join(out_dir, f"candidate-{quadrature}-{method}-{step}-{sstep}-{term:g}.json"),
                              step, sstep, quadrature, term, method, 256)
            what = (f"{quadrature} step {step}, shadow " +
                    (f"rays step {sstep}" if method == "rays" else f"grid 256, step {sstep}") +
                    f", termination {term:.3g}")
            candidates.append(("mfrt", what, render(js, exr), exr))
        ladder(candidates)

    # The decoder's shadow field (no shadow ray): its error levels off at the sweep's own (one
    # voxel), so the ladder goes down to 0.5 only.
    for term in ([termination] if quick else [termination, 1e-3]):
        exr = os.path.join(out_dir, "mfrt.exr")
        ladder([("mfrt", f"decoder shadow field, linear step {step}, termination {term:.3g}",
                 render(decoder_shadow_variant(scene, os.path.join(out_dir, f"candidate-decoder-{step}-{term:g}.json"),
                                               step, term), exr), exr)
                for step in (1, 0.75, 0.5)])

    def fastest(renderer):
        passing = [r for r in rows if r[0] == renderer and r[3] <= TARGET]
        return min(passing, key=lambda r: r[2]) if passing else None

    v, m = fastest("vdb_render"), fastest("mfrt")
    for name, r in (("vdb_render", v), ("mfrt", m)):
        print(f"fastest passing {name}: " + (f"{r[1]}: {r[2]:.2f} s, RMS {r[3]:.5f}" if r else "none of the candidates"))
    if v and m:
        print(f"equal quality: time ratio mfrt / vdb_render = {m[2] / v[2]:.3f} (mfrt {v[2] / m[2]:.1f}x faster)")
    else:
        print("equal quality: no ratio (a renderer had no passing candidate)")


if __name__ == "__main__":
    main()
