"""The mfrt Python module: scene files with settings by key, renders as NumPy arrays that
match the CLI's EXR output, statistics as dicts, errors as mfrt exceptions. Run by CTest
(Python.pytest) with PYTHONPATH at the built module, MFRT_BINARY at the mfrt executable."""
import os
import pathlib
import subprocess

import numpy as np
import pytest

import mfrt

SOURCE = pathlib.Path(os.environ.get("MFRT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
DEFAULT = str(SOURCE / "scenes" / "default.json")
BINARY = os.environ.get("MFRT_BINARY", str(SOURCE / "build" / "tools" / "mfrt"))
W, H = 64, 48


@pytest.fixture(scope="module")
def small_default():
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [W, H])
    scene.set("filter", {"samples": 1})  # one ray per pixel (the file default refines edges)
    return scene


@pytest.fixture(scope="module")
def frame(small_default):
    return small_default.render(threads=2)


def test_settings_by_key():
    scene = mfrt.Scene(DEFAULT)
    assert scene.get("integrator.step") == 0.5
    assert scene.get("camera.resolution") == [640, 480]
    assert scene.get("meshes.0.color") == pytest.approx([0.85, 0.85, 0.80])
    assert not scene.has("integrator.maxSubdivisionDepth")
    with pytest.raises(KeyError):
        scene.get("integrator.maxSubdivisionDepth")
    scene.set("integrator.step", 0.25)
    scene.set("camera.resolution", (8, 6))
    scene.set("integrator.maxSubdivisionDepth", np.int64(2))
    assert scene.get("integrator.step") == 0.25
    assert scene.get("integrator.maxSubdivisionDepth") == 2
    assert scene.resolution == (8, 6)
    assert scene.settings["integrator"]["step"] == 0.25


def test_render_shape_and_range(frame):
    assert frame.rgba.shape == (H, W, 4) and frame.rgba.dtype == np.float32
    assert frame.T.shape == (H, W) and frame.T.dtype == np.float32
    assert np.all(np.isfinite(frame.rgba)) and np.all(np.isfinite(frame.T))
    assert frame.rgba.min() >= 0.0 and frame.rgba.max() <= 1.0
    assert frame.T.min() >= 0.0 and frame.T.max() <= 1.0
    # Premultiplied: colour never exceeds opacity; A = 1 - T up to float rounding.
    assert np.all(frame.rgba[..., :3] <= frame.rgba[..., 3:4] + 1e-6)
    assert np.allclose(frame.rgba[..., 3], 1.0 - frame.T, atol=1e-6)
    # The default scene has empty corners, the torus (T = 0) and semi-transparent blobs.
    assert frame.T[0, 0] == 1.0
    assert frame.T.min() == 0.0
    assert np.any((frame.T > 0.05) & (frame.T < 0.95))
    assert not frame.cancelled


def test_stats_dict(frame):
    stats = frame.stats
    assert stats["rays"] == W * H
    assert stats["samples"] > 0
    assert stats["surfaceQueries"] == W * H
    assert set(stats) >= {"rays", "samples", "subdivisions", "earlyTerminations", "intervals"}
    assert frame.render_seconds > 0.0


def test_aovs():
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [16, 12])
    scene.set("output.aovs", ["samples"])
    f = scene.render(threads=2)
    assert set(f.aovs) == {"samples"}
    assert f.aovs["samples"].shape == (12, 16)
    assert f.aovs["samples"].sum() == f.stats["samples"]
    # The error AOV: an estimate per pixel, >= 0, positive where the volume was marched.
    scene.set("output.aovs", ["error"])
    f = scene.render(threads=2)
    assert set(f.aovs) == {"error"}
    assert f.aovs["error"].shape == (12, 16)
    assert (f.aovs["error"] >= 0).all() and f.aovs["error"].max() > 0


def read_exr(path):
    OpenImageIO = pytest.importorskip("OpenImageIO")
    image = OpenImageIO.ImageInput.open(str(path))
    assert image, OpenImageIO.geterror()
    spec = image.spec()
    pixels = image.read_image(OpenImageIO.FLOAT)
    image.close()
    return list(spec.channelnames), np.asarray(pixels).reshape(spec.height, spec.width, spec.nchannels)


def test_matches_cli_exr(frame, tmp_path):
    out = tmp_path / "default.exr"
    subprocess.run([BINARY, "render", DEFAULT, "--set", f"camera.resolution=[{W},{H}]", "--spp", "1",
                    "--threads", "2", "-q", "-o", str(out)], check=True, capture_output=True)
    names, pixels = read_exr(out)
    assert names[:5] == ["R", "G", "B", "A", "T"]
    assert pixels.shape == (H, W, len(names))
    np.testing.assert_allclose(frame.rgba, pixels[..., :4], rtol=0, atol=1e-6)
    np.testing.assert_allclose(frame.T, pixels[..., 4], rtol=0, atol=1e-6)


def test_changed_setting_changes_the_image(small_default, frame):
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [W, H])
    scene.set("filter", {"samples": 1})
    scene.set("background", [1, 1, 1])  # not in the film: premultiplied C and T unchanged
    again = scene.render(threads=1)
    assert np.array_equal(again.rgba, frame.rgba)  # any thread count gives the same bits
    scene.set("integrator.step", 2.0)
    coarse = scene.render(threads=2)
    assert coarse.stats["samples"] < frame.stats["samples"]
    assert not np.array_equal(coarse.rgba, frame.rgba)


def test_progress_and_cancel(small_default):
    seen = []
    small_default.render(threads=2, progress=seen.append)
    assert len(seen) == 4 * 3 and max(seen) == 1.0
    asked = []
    f = small_default.render(threads=1, cancel=lambda: len(asked) > 2 or asked.append(1))
    assert f.cancelled
    assert f.stats["rays"] == 3 * 16 * 16


def test_callback_errors_propagate(small_default):
    def boom(_):
        raise ValueError("from progress")
    with pytest.raises(ValueError, match="from progress"):
        small_default.render(threads=2, progress=boom)


def test_errors():
    with pytest.raises(mfrt.IoError):
        mfrt.Scene("/nonexistent/scene.json")
    scene = mfrt.Scene(DEFAULT)
    scene.set("integrator.step", "fast")
    with pytest.raises(mfrt.SceneError, match="step"):
        scene.render()
    with pytest.raises(mfrt.SceneError):
        scene.set("integrator.step.x", 1)
    assert issubclass(mfrt.SceneError, mfrt.Error) and issubclass(mfrt.Error, RuntimeError)


# Issue 19: crashes, hangs and unclear messages from the module.

def test_two_threads_render_at_once_without_deadlock():
    # Each thread converts its first frame to NumPy while the other does: the NumPy API
    # statics are initialised at import, so neither waits for the other holding the GIL.
    import threading
    scenes = [mfrt.Scene(DEFAULT) for _ in range(2)]
    for s in scenes:
        s.set("camera.resolution", [8, 6])
    frames, errors = [None, None], []
    barrier = threading.Barrier(2)

    def work(i):
        try:
            barrier.wait()
            frames[i] = scenes[i].render(threads=1)
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(120)
    assert not any(t.is_alive() for t in threads), "renders from two threads deadlocked"
    assert not errors
    assert frames[0].rgba.shape == (6, 8, 4)
    assert np.array_equal(frames[0].rgba, frames[1].rgba)


def test_two_threads_before_numpy_is_used_in_a_fresh_interpreter():
    # Without numpy imported first (the module's own first use of NumPy in two threads).
    code = f"""
import threading, mfrt
scenes = [mfrt.Scene({DEFAULT!r}) for _ in range(2)]
for s in scenes: s.set("camera.resolution", [4, 4])
b = threading.Barrier(2)
def work(s):
    b.wait(); s.render(threads=1)
ts = [threading.Thread(target=work, args=(s,), daemon=True) for s in scenes]
[t.start() for t in ts]; [t.join(120) for t in ts]
print("alive", sum(t.is_alive() for t in ts))
"""
    out = subprocess.run([os.sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "alive 0" in out.stdout


def test_self_referencing_and_deep_settings_raise_scene_error():
    scene = mfrt.Scene(DEFAULT)
    a = [1]
    a.append(a)
    with pytest.raises(mfrt.SceneError, match=r"Scene.set\('meshes.0.color'\).*nested deeper than 64 levels"):
        scene.set("meshes.0.color", a)
    deep = []
    for _ in range(30000):
        deep = [deep]
    with pytest.raises(mfrt.SceneError, match="nested deeper than 64 levels"):
        scene.set("camera.resolution", deep)
    d = {}
    d["x"] = d
    with pytest.raises(mfrt.SceneError, match="nested deeper"):
        scene.set("integrator", d)


def test_bad_numbers_and_render_arguments_name_the_argument():
    scene = mfrt.Scene(DEFAULT)
    with pytest.raises(mfrt.SceneError, match=r"Scene.set\('integrator.step'\): nan is not a finite number"):
        scene.set("integrator.step", float("nan"))
    with pytest.raises(mfrt.SceneError, match=r"Scene.set\('camera.resolution'\): /1: inf is not a finite number"):
        scene.set("camera.resolution", [8, float("inf")])
    with pytest.raises(mfrt.SceneError, match=r"Scene.set\('camera.resolution'\): /0: the integer 1180591620717411303424 is out of range"):
        scene.set("camera.resolution", [2**70, 8])
    scene.set("camera.resolution", [4, 4])
    with pytest.raises(ValueError, match=r"render\(threads=-5\)"):
        scene.render(threads=-5)
    with pytest.raises(ValueError, match=r"render\(tile_size=0\)"):
        scene.render(tile_size=0)
    with pytest.raises(ValueError, match=r"render\(reference_tolerance=nan\)|reference_tolerance"):
        scene.render(reference_tolerance=float("nan"))
    assert scene.render(threads=1, tile_size=1).rgba.shape == (4, 4, 4)


def test_stats_keys_are_the_cli_and_counter_table_keys(frame, tmp_path):
    """One counter table: Frame.stats, mfrt.counters() and `mfrt render --stats` agree."""
    stats = tmp_path / "stats.json"
    subprocess.run([BINARY, "render", DEFAULT, "--set", f"camera.resolution=[{W},{H}]", "--spp", "1",
                    "--threads", "2", "-q", "-o", str(tmp_path / "out.exr"), "--stats", str(stats)],
                   check=True, capture_output=True)
    import json
    cli = json.loads(stats.read_text())["counts"]
    assert set(frame.stats) == set(cli)
    assert set(mfrt.counters()) == set(cli)
    assert frame.stats == cli  # the same scene and settings count the same work


def test_trace_rays_are_the_frames_rays():
    # The host-ray API on numpy arrays: a frame's own camera rays, [0, inf), give the frame's
    # pixels bit for bit (no meshes, one ray per pixel).
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [32, 24])
    scene.set("filter", {"samples": 1})
    scene.set("meshes", [])
    frame = scene.render(threads=1)
    origins, directions = scene.camera_rays()
    assert origins.shape == (32 * 24, 3) and directions.shape == (32 * 24, 3)
    out = scene.trace_rays(origins, directions, threads=2)
    assert out["color"].shape == (32 * 24, 3) and out["T"].shape == (32 * 24,)
    assert np.array_equal(out["color"].astype(np.float32), frame.rgba[..., :3].reshape(-1, 3))
    assert np.array_equal(out["T"].astype(np.float32), frame.T.reshape(-1))
    assert out["stats"]["rays"] == 32 * 24
    assert out["stats"]["samples"] == int(out["samples"].sum()) > 0

    # Two segments cut at a grid point composite to the whole ray: (C1 + T1 C2, T1 T2), exactly
    # with the scalar kernel, to float rounding with the packet kernel (the default).
    cut = np.full(len(origins), 4.5)
    for simd, atol in ((False, 1e-12), (True, 2e-5)):
        scene.set("integrator.simd", simd)
        ray = scene.trace_rays(origins, directions)
        a = scene.trace_rays(origins, directions, t_far=cut)
        b = scene.trace_rays(origins, directions, t_near=cut)
        whole = ray["T"] > 1e-3  # not early-terminated
        assert np.allclose((a["T"] * b["T"])[whole], ray["T"][whole], rtol=0, atol=atol)
        both = a["color"] + a["T"][:, None] * b["color"]
        assert np.allclose(both[whole], ray["color"][whole], rtol=0, atol=atol)

    # Transmittance: 1 where the ray misses the volume, below 1 through it.
    t = scene.transmittance(origins, directions)
    assert t.shape == (len(origins),)
    assert np.all(t[out["T"] == 1.0] == 1.0) and np.any(t < 0.5)

    # The volume moved by the host: rays carried along see what the scene's rays saw.
    m = np.array([[1, 0, 0, 5.0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    moved = scene.trace_rays(origins + [5.0, 0, 0], directions, object_to_world=m)
    assert np.allclose(moved["T"], out["T"], rtol=0, atol=1e-9)

    with pytest.raises(ValueError, match="directions"):
        scene.trace_rays(origins, directions[:3])
    with pytest.raises(mfrt.SceneError, match="host ray 0"):
        scene.trace_rays(origins, np.zeros_like(directions))


def test_trace_rays_refuses_origins_and_directions_out_of_range():
    # Issue 19: an origin beyond Embree's FLT_LARGE (1.8e18) aborted the interpreter (Embree's
    # ray.valid() assertion); directions of 1e300 or 1e-160 gave T = 1 without a word. Each
    # is a SceneError naming the ray and the component, the camera's limit (2^60).
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [8, 6])
    scene.set("meshes", [])
    origins = np.tile([0.0, 0.0, 5.0], (4, 1))
    directions = np.tile([0.0, 0.0, -1.0], (4, 1))
    ok = scene.trace_rays(origins, directions)
    assert np.all(ok["T"] < 1.0)
    cases = [
        ("origins", (2, 2), 3e18, r"host ray 2: origin component 2 \(z\) = 3e\+18 is beyond \+-1.15e\+18 \(2\^60\)"),
        ("origins", (1, 0), -1e30, r"host ray 1: origin component 0 \(x\) = -1e\+30 is beyond"),
        ("origins", (3, 1), np.inf, r"host ray 3: origin component 1 \(y\) is not finite \(inf\)"),
        ("origins", (0, 2), np.nan, r"host ray 0: origin component 2 \(z\) is not finite \(nan\)"),
        ("directions", (2, 2), -1e300, r"host ray 2: direction component 2 \(z\) = -1e\+300 is beyond"),
        ("directions", (2, 2), -1e-160, r"host ray 2: direction \(0, 0, -1e-160\) is shorter than 2\^-60"),
        ("directions", (1, 0), np.nan, r"host ray 1: direction component 0 \(x\) is not finite"),
    ]
    for array, index, value, message in cases:
        o, d = origins.copy(), directions.copy()
        (o if array == "origins" else d)[index] = value
        with pytest.raises(mfrt.SceneError, match=message):
            scene.trace_rays(o, d)
        with pytest.raises(mfrt.SceneError, match=message):
            scene.transmittance(o, d)
    # The limit itself is accepted, and a direction's length changes nothing within range.
    o = origins.copy()
    o[2, 2] = 2.0**60
    scene.trace_rays(o, directions)
    d = directions * np.array([[1.0], [2.0**59], [2.0**-59], [1.0]])
    assert np.allclose(scene.trace_rays(origins, d)["T"], ok["T"], rtol=0, atol=1e-12)


def test_depth_and_normal_aovs_are_arrays():
    # The default scene's torus and blobs: depth finite and positive where something is seen,
    # +inf elsewhere; normals unit where depth is finite (docs/scene-format.md, output.aovs).
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [16, 12])
    scene.set("output.aovs", ["depth", "normal"])
    f = scene.render(threads=2)
    assert set(f.aovs) == {"depth", "normal"}
    depth, normal = f.aovs["depth"], f.aovs["normal"]
    assert depth.shape == (12, 16) and normal.shape == (12, 16, 3)
    seen = np.isfinite(depth)
    assert seen.any() and (depth[seen] > 0).all()
    np.testing.assert_allclose(np.linalg.norm(normal[seen], axis=-1), 1.0, atol=1e-5)
    assert (normal[~seen] == 0).all()
