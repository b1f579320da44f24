"""Fuzz loop for the Python module's conversion inputs (issue 19): Volume.from_numpy (arrays of
every dtype, shape, stride and value, spacing/origin/background of any Python type) and
Scene.set (keys and values of any type: nesting, self-references, NaN, huge ints, NumPy
scalars and arrays), each followed by a build and, when that succeeds, an 8x8 render.

Expected outcomes are mfrt.Error, ValueError, TypeError, KeyError, OverflowError and
MemoryError; anything else is printed as a finding, and a crash ends the process (the seed
and case of the input being run are in --state, so it can be replayed with --seed/--case).

  python3 tests/fuzz/python_fuzz.py --seconds 600 [--seed N] [--state FILE]
(PYTHONPATH must find the mfrt module, e.g. build/tools/python.)
"""
import argparse
import json
import math
import os
import random
import sys
import tempfile
import time

import numpy as np

import mfrt

EXPECTED = (mfrt.Error, ValueError, TypeError, KeyError, OverflowError, MemoryError)

DTYPES = [np.float32, np.float64, np.float16, np.int8, np.uint8, np.int16, np.uint16, np.int32,
          np.uint32, np.int64, np.uint64, np.bool_, np.complex64, object, "U3", "V4"]
SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, float("nan"), float("inf"), -float("inf"), 1e38, 3.5e38,
           -1e308, 5e-324, 2 ** 31, -2 ** 31 - 1, 2 ** 63, 2 ** 70, 255, 65535]
KEYS = ["camera.position", "camera.resolution", "camera.fovY", "integrator.step",
        "integrator.maxSamplesPerRay", "volume.grid", "volume.fields", "volume.transferFunction",
        "volume.transferFunction.opacity", "background", "lights", "shadows", "clip", "meshes",
        "filter.samples", "output.aovs", "volume.decoder", "camera", "volume", "", ".", "a..b",
        "camera.position.0", "x" * 300, "volume.file"]


def random_array(rng):
    dtype = rng.choice(DTYPES)
    ndim = rng.choice([3, 3, 3, 3, 0, 1, 2, 4])
    shape = tuple(rng.choice([1, 1, 2, 3, 5, 8, 9, 17]) for _ in range(ndim))
    if rng.random() < 0.05 and ndim == 3:
        shape = (0,) + shape[1:]
    if dtype in ("U3", "V4", object):
        a = np.zeros(shape, dtype=dtype)
    else:
        values = [rng.choice(SPECIAL) if rng.random() < 0.3 else rng.uniform(-3, 3) for _ in range(64)]
        with np.errstate(all="ignore"):
            flat = np.array([values[i % 64] for i in range(int(np.prod(shape)) if shape else 1)], dtype=np.float64)
            try:
                a = flat.astype(dtype).reshape(shape)
            except (ValueError, OverflowError):
                a = np.zeros(shape, dtype=dtype)
    r = rng.random()
    if r < 0.15 and a.ndim == 3:
        a = a.transpose(2, 0, 1)
    elif r < 0.25 and a.ndim == 3 and all(n > 1 for n in a.shape):
        a = a[::2, :, ::-1]
    elif r < 0.3:
        a = np.asfortranarray(a)
    elif r < 0.35 and a.ndim == 3:
        a = np.broadcast_to(a[:1, :1, :1], (rng.choice([1, 4, 40]),) * 3)
    if rng.random() < 0.05:
        return a.tolist()  # a nested list, which numpy.asarray takes
    return a


def random_number_arg(rng):
    return rng.choice([1.0, 0.1, 0, -1, float("nan"), float("inf"), 1e308, 2 ** 80, (1, 2, 3),
                       (0.1, 0.2), (1, 2, 3, 4), [0.5, 0.5, 0.5], "1", None, np.float32(2),
                       np.array([1.0, 2.0, 3.0]), (float("nan"), 1, 1), {"x": 1}, True])


def random_value(rng, depth=0):
    r = rng.random()
    if depth > 3 or r < 0.35:
        return rng.choice(SPECIAL + [None, True, False, "", "sphere", "\0", "é" * 5, b"bytes",
                                     np.float32(1.5), np.int64(2 ** 40), np.uint64(2 ** 64 - 1),
                                     np.array([1, 2, 3]), np.array([[0.0, 1.0], [1.0, 0.5]]), 1j])
    if r < 0.6:
        return [random_value(rng, depth + 1) for _ in range(rng.randrange(0, 5))]
    if r < 0.8:
        return {rng.choice(["type", "position", "x", "", "range", "color", "opacity", "mesh", "file",
                            "procedural", "direction", "point", "normal"]): random_value(rng, depth + 1)
                for _ in range(rng.randrange(0, 4))}
    if r < 0.85:
        a = [1]
        a.append(a)
        return a
    if r < 0.9:
        v = 0
        for _ in range(rng.choice([10, 70, 3000])):
            v = [v]
        return v
    return {1: 2} if rng.random() < 0.5 else (1, 2, 3)


SCENE = {
    "camera": {"position": [0.0, 0.0, 3.0], "resolution": [8, 8]},
    "volume": {"procedural": {"type": "box", "voxelSize": 0.25},
               "transferFunction": {"range": [0, 1], "color": [[0, 1, 1, 1]], "opacity": [[0, 0], [1, 0.3]]}},
    "integrator": {"step": 0.5},
}


def one_case(rng, folder, counts):
    if rng.random() < 0.5:
        fields = random_array(rng) if rng.random() < 0.6 else {
            rng.choice(["density", "labels", "", "a", 1]): random_array(rng) for _ in range(rng.randrange(0, 3))}
        kwargs = {}
        for name in ("spacing", "origin", "background"):
            if rng.random() < 0.4:
                kwargs[name] = random_number_arg(rng)
        vol = mfrt.Volume.from_numpy(fields, **kwargs)
        counts["volumes"] += 1
        scene = mfrt.Scene(os.path.join(folder, "scene.json"))
        scene.set("volume", {"file": "set.vdb", "grid": rng.choice(vol.fields + ["nope"]),
                             "transferFunction": SCENE["volume"]["transferFunction"]})
        scene.set_volume(vol)
    else:
        scene = mfrt.Scene(os.path.join(folder, "scene.json"))
        for _ in range(rng.randrange(1, 4)):
            key = rng.choice(KEYS)
            scene.set(key, random_value(rng))
        counts["settings"] += 1
    scene.build()
    frame = scene.render(threads=1)
    counts["renders"] += 1
    assert frame is not None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--seed", type=int, default=int(time.time()))
    ap.add_argument("--case", type=int, default=-1, help="replay only this case of --seed")
    ap.add_argument("--state", default=os.path.join(tempfile.gettempdir(), "mfrt_python_fuzz.state"))
    args = ap.parse_args()
    folder = tempfile.mkdtemp(prefix="mfrt_pyfuzz_")
    with open(os.path.join(folder, "scene.json"), "w") as f:
        json.dump(SCENE, f)
    counts = {"cases": 0, "volumes": 0, "settings": 0, "renders": 0, "expected_errors": 0, "findings": 0}
    start = time.time()
    case = 0
    while time.time() - start < args.seconds:
        if args.case >= 0 and case > args.case:
            break
        rng = random.Random(args.seed * 1000003 + case)
        if args.case < 0 or case == args.case:
            with open(args.state, "w") as f:
                f.write(f"seed {args.seed} case {case}\n")
            try:
                one_case(rng, folder, counts)
            except EXPECTED:
                counts["expected_errors"] += 1
            except Exception as e:  # a finding: not one of the documented errors
                counts["findings"] += 1
                print(f"FINDING seed {args.seed} case {case}: {type(e).__name__}: {e}", file=sys.stderr)
            counts["cases"] += 1
        case += 1
    counts["seconds"] = round(time.time() - start, 1)
    counts["seed"] = args.seed
    print(json.dumps(counts))
    return 1 if counts["findings"] else 0


if __name__ == "__main__":
    sys.exit(main())
