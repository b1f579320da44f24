"""What a study in a notebook needs from the mfrt module: volumes from NumPy arrays
(mfrt.Volume.from_numpy, several named fields), frames saved as images (Frame.save) and the
film's AOVs as arrays. Values are checked against `mfrt info`, `mfrt convert` and the saved
files read back."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import mfrt

SOURCE = pathlib.Path(os.environ.get("MFRT_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("MFRT_BINARY", str(SOURCE / "build" / "tools" / "mfrt"))
N, SPACING, ORIGIN = 16, 0.1, (-0.75, -0.75, -0.75)
W, H = 32, 24


def cube_fields():
    """A 16^3 grid: density 0.5 in the 8^3 cube at its centre, labels 1..3 by x slab there."""
    density = np.zeros((N, N, N), dtype=np.float32)
    density[4:12, 4:12, 4:12] = 0.5
    density[4, 5, 6] = 0.75  # one voxel that tells the axes apart: x = 4, y = 5, z = 6
    labels = np.zeros((N, N, N), dtype=np.int32)
    labels[4:12, 4:12, 4:12] = 1 + np.arange(8)[:, None, None] // 3
    return {"density": density, "labels": labels}


def write_scene(path, aovs=()):
    """A scene that looks at the cube along -z; its volume file is set later."""
    scene = {
        "camera": {"position": [0.0, 0.0, 3.0], "lookAt": [0.0, 0.0, 0.0], "fovY": 40, "resolution": [W, H]},
        "volume": {"file": "set-by-each-test.vdb", "grid": "density",  # Scene.set_volume replaces it
                   "transferFunction": {"range": [0.0, 1.0],
                                        "color": [[0.0, 0.9, 0.6, 0.3], [1.0, 0.9, 0.6, 0.3]],
                                        "opacity": [[0.0, 0.0], [1.0, 0.3]]}},
        "filter": {"samples": 1},
        "background": [0.0, 0.0, 0.0],
        "integrator": {"step": 0.5},
    }
    if aovs:
        scene["output"] = {"aovs": list(aovs)}
    path.write_text(json.dumps(scene))
    return str(path)


def mfrt_cli(*args):
    return subprocess.run([BINARY, *args], check=True, capture_output=True, text=True).stdout


def test_from_numpy_fields_shape_and_active_voxels():
    fields = cube_fields()
    vol = mfrt.Volume.from_numpy(fields, spacing=(0.1, 0.2, 0.3), origin=(1.0, 2.0, 3.0))
    assert vol.fields == ["density", "labels"]  # dict order is field order
    assert vol.shape == (N, N, N)
    assert vol.spacing == pytest.approx((0.1, 0.2, 0.3))
    assert vol.origin == pytest.approx((1.0, 2.0, 3.0))
    assert vol.active_voxels == {"density": 512, "labels": 512}
    single = mfrt.Volume.from_numpy(fields["density"], spacing=0.5)
    assert single.fields == ["density"] and single.spacing == (0.5, 0.5, 0.5)


def test_from_numpy_keeps_its_own_copy(tmp_path):
    density = cube_fields()["density"]  # already C-contiguous float32: no conversion copy
    vol = mfrt.Volume.from_numpy(density)
    density[:] = 0.0  # the caller's later change does not reach the volume
    vol.save(str(tmp_path / "kept.vdb"))
    assert "512 active voxels" in mfrt_cli("info", str(tmp_path / "kept.vdb"))


def test_saved_volume_is_what_mfrt_info_reads(tmp_path):
    vol = mfrt.Volume.from_numpy(cube_fields(), spacing=(0.1, 0.2, 0.3), origin=(1.0, 2.0, 3.0))
    path = tmp_path / "cube.vdb"
    vol.save(str(path))
    info = mfrt_cli("info", str(path))
    density, labels = info.split("[1] labels")
    assert "[0] density" in density and "type float" in density and "512 active voxels" in density
    assert "voxel size 0.1 x 0.2 x 0.3" in density
    assert "index bounds (4,4,4)-(11,11,11)" in density
    assert "values 0.5 .. 0.75" in density
    # Voxel (4, 4, 4)'s cell starts half a voxel before its centre 1 + 4 * 0.1 = 1.4.
    assert "world bounds (1.35,2.7,4.05)-(2.15,4.3,6.45)" in density
    assert "type int32" in labels and "512 active voxels" in labels and "values 1 .. 3" in labels


def test_saved_volume_round_trips_through_openvdb(tmp_path):
    vdb = pytest.importorskip("pyopenvdb")  # Debian's python3-openvdb (not in a venv)
    fields = cube_fields()
    path = tmp_path / "cube.vdb"
    mfrt.Volume.from_numpy(fields, spacing=(0.1, 0.2, 0.3), origin=(1.0, 2.0, 3.0)).save(str(path))
    # pyopenvdb reads float grids only (the int32 labels are checked through `mfrt info`).
    density = vdb.read(str(path), "density")
    back = np.zeros_like(fields["density"])
    density.copyToArray(back, ijk=(0, 0, 0))
    np.testing.assert_array_equal(back, fields["density"])
    assert density.activeVoxelCount() == 512
    xf = density.transform
    assert xf.indexToWorld((0, 0, 0)) == pytest.approx((1.0, 2.0, 3.0))
    assert xf.indexToWorld((4, 5, 6)) == pytest.approx((1.4, 3.0, 4.8))


def test_render_from_numpy_matches_mfrt_convert(tmp_path):
    fields = cube_fields()
    scene_path = write_scene(tmp_path / "cube.json")
    scene = mfrt.Scene(scene_path)
    scene.set_volume(mfrt.Volume.from_numpy(fields, spacing=SPACING, origin=ORIGIN))
    assert scene.get("volume.file").endswith(".vdb") and os.path.exists(scene.get("volume.file"))
    frame = scene.render(threads=2)
    # The same voxels through `mfrt convert` (raw float32, x fastest in the file).
    raw = tmp_path / "density.raw"
    raw.write_bytes(np.ascontiguousarray(fields["density"].transpose(2, 1, 0)).tobytes())
    mfrt_cli("convert", "-q", "-o", str(tmp_path / "conv.vdb"), f"density={raw}", "--dims", f"{N}x{N}x{N}",
             "--type", "float32", "--spacing", str(SPACING), "--origin", ",".join(map(str, ORIGIN)))
    other = mfrt.Scene(scene_path)
    other.set("volume.file", str(tmp_path / "conv.vdb"))
    converted = other.render(threads=2)
    assert np.array_equal(frame.rgba, converted.rgba) and np.array_equal(frame.T, converted.T)
    assert frame.T[0, 0] == 1.0                     # a corner ray misses the cube
    assert 0.0 < frame.T[H // 2, W // 2] < 0.5      # the centre ray crosses 8 voxels of density 0.5
    # The colour is the transfer function's: premultiplied C / A is (0.9, 0.6, 0.3).
    c = frame.rgba[H // 2, W // 2]
    np.testing.assert_allclose(c[:3] / c[3], [0.9, 0.6, 0.3], rtol=1e-5)


def test_set_volume_to_a_path_and_the_label_field(tmp_path):
    scene = mfrt.Scene(write_scene(tmp_path / "cube.json"))
    target = tmp_path / "mine.vdb"
    scene.set_volume(mfrt.Volume.from_numpy(cube_fields(), spacing=SPACING, origin=ORIGIN), path=str(target))
    assert scene.get("volume.file") == str(target) and target.exists()
    scene.set("volume.grid", "labels")
    scene.set("volume.transferFunction.range", [0, 3])
    assert scene.render(threads=1).T[H // 2, W // 2] < 1.0


def test_frame_save_exr_and_png_read_back(tmp_path):
    OpenImageIO = pytest.importorskip("OpenImageIO")
    scene = mfrt.Scene(write_scene(tmp_path / "cube.json", aovs=("samples", "subdivisions")))
    scene.set_volume(mfrt.Volume.from_numpy(cube_fields(), spacing=SPACING, origin=ORIGIN))
    frame = scene.render(threads=2)
    exr = tmp_path / "frame.exr"
    frame.save(str(exr))
    image = OpenImageIO.ImageInput.open(str(exr))
    spec = image.spec()
    pixels = np.asarray(image.read_image(OpenImageIO.FLOAT)).reshape(spec.height, spec.width, spec.nchannels)
    image.close()
    names = list(spec.channelnames)
    assert names == ["R", "G", "B", "A", "T", "samples", "subdivisions"]
    np.testing.assert_array_equal(pixels[..., :4], frame.rgba)
    np.testing.assert_array_equal(pixels[..., 4], frame.T)
    np.testing.assert_array_equal(pixels[..., 5], frame.aovs["samples"])
    np.testing.assert_array_equal(pixels[..., 6], frame.aovs["subdivisions"])
    assert spec.getattribute("mfrt:writer") == "mfrt Python module (Frame.save)"

    png = tmp_path / "frame.png"
    frame.save(str(png))
    image = OpenImageIO.ImageInput.open(str(png))
    spec = image.spec()
    rgb = np.asarray(image.read_image(OpenImageIO.UINT8)).reshape(spec.height, spec.width, spec.nchannels)
    image.close()
    assert (spec.width, spec.height) == (W, H)
    assert rgb[0, 0, :3].tolist() == [0, 0, 0]  # the black background where the ray misses
    centre = rgb[H // 2, W // 2, :3].astype(int)
    assert centre[0] > centre[1] > centre[2] > 0  # the transfer function's orange

    with pytest.raises(mfrt.UnsupportedError):
        frame.save(str(tmp_path / "frame.unknownformat"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cube.json", "frame.exr", "frame.png"]


def test_aovs_are_arrays_that_add_up_to_the_counters(tmp_path):
    scene = mfrt.Scene(write_scene(tmp_path / "cube.json", aovs=("samples", "subdivisions")))
    scene.set_volume(mfrt.Volume.from_numpy(cube_fields(), spacing=SPACING, origin=ORIGIN))
    scene.set("integrator.maxSubdivisionDepth", 2)
    scene.set("integrator.transparencyThreshold", 0.01)
    frame = scene.render(threads=2)
    samples, subdivisions = frame.aovs["samples"], frame.aovs["subdivisions"]
    for a in (samples, subdivisions):
        assert isinstance(a, np.ndarray) and a.shape == (H, W) and a.dtype == np.float32
    assert samples.sum() == frame.stats["samples"]
    assert subdivisions.sum() == frame.stats["subdivisions"] > 0
    assert samples[0, 0] == 0.0 and subdivisions[0, 0] == 0.0  # a ray that misses takes no sample
    assert samples[H // 2, W // 2] > 0.0
    # Every pixel whose ray crossed the cube sampled it; none that missed did.
    np.testing.assert_array_equal(samples > 0, frame.T < 1.0)


def test_from_numpy_errors_name_the_field():
    good = np.zeros((4, 4, 4), dtype=np.float32)
    with pytest.raises(ValueError, match=r"field 'b'.*differs from the first field's \(4, 4, 4\)"):
        mfrt.Volume.from_numpy({"a": good, "b": np.zeros((4, 4, 5), np.float32)})
    bad = good.copy()
    bad[1, 2, 3] = np.nan
    bad[0, 0, 0] = np.inf
    with pytest.raises(ValueError, match=r"field 'density': 2 voxels are NaN or infinite"):
        mfrt.Volume.from_numpy(bad)
    with pytest.raises(ValueError, match="expected a 3-D array, got 2-D"):
        mfrt.Volume.from_numpy({"flat": np.zeros((4, 4))})
    with pytest.raises(ValueError, match="do not fit int32"):
        mfrt.Volume.from_numpy({"big": np.full((2, 2, 2), 2**31, dtype=np.uint32)})
    with pytest.raises(ValueError, match="spacing must be finite and > 0"):
        mfrt.Volume.from_numpy(good, spacing=(1, 0, 1))
    with pytest.raises(TypeError, match="unsupported dtype complex64"):
        mfrt.Volume.from_numpy(good.astype(np.complex64))
    with pytest.raises(mfrt.UnsupportedError, match="expected a .vdb path"):
        mfrt.Volume.from_numpy(good + 1).save("volume.nii")


def test_from_numpy_bad_argument_types_name_the_argument(tmp_path):
    """Issue 19, found by tests/fuzz/python_fuzz.py: pybind11's "Unable to cast" and OpenVDB's
    ArithmeticError escaped as bare RuntimeErrors."""
    a = np.ones((2, 2, 2), dtype=np.float32)
    with pytest.raises(TypeError, match=r"Volume.from_numpy: spacing must be a number or 3 numbers \(x, y, z\), got None"):
        mfrt.Volume.from_numpy(a, spacing=None)
    with pytest.raises(TypeError, match=r"origin must be a number or 3 numbers \(x, y, z\), got \{'x': 1\}"):
        mfrt.Volume.from_numpy(a, origin={"x": 1})
    with pytest.raises(ValueError, match="background must lie within the float range"):
        mfrt.Volume.from_numpy(a, background=1e39)
    with pytest.raises(mfrt.SceneError, match=r"spacing \(4.94066e-324, 4.94066e-324, 4.94066e-324\) gives a voxel volume of 0, which OpenVDB cannot invert"):
        mfrt.Volume.from_numpy(a, spacing=5e-324).save(str(tmp_path / "tiny.vdb"))
    with pytest.raises(mfrt.SceneError, match=r"gives a voxel volume of inf, which OpenVDB cannot invert"):
        mfrt.Volume.from_numpy(a, spacing=1e308).save(str(tmp_path / "huge.vdb"))
