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
    subprocess.run([BINARY, "render", DEFAULT, "--set", f"camera.resolution=[{W},{H}]",
                    "--threads", "2", "-q", "-o", str(out)], check=True, capture_output=True)
    names, pixels = read_exr(out)
    assert names[:5] == ["R", "G", "B", "A", "T"]
    assert pixels.shape == (H, W, len(names))
    np.testing.assert_allclose(frame.rgba, pixels[..., :4], rtol=0, atol=1e-6)
    np.testing.assert_allclose(frame.T, pixels[..., 4], rtol=0, atol=1e-6)


def test_changed_setting_changes_the_image(small_default, frame):
    scene = mfrt.Scene(DEFAULT)
    scene.set("camera.resolution", [W, H])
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
