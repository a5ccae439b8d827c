"""``rasterlab render --ids / --normals / --turntable`` (docs/contract.md §11): the files
written, their encodings, the checks before rendering and the exit codes.

main() runs in-process on small scenes (the demo at 32x24) with the CPU backend; the
expected arrays come from ``cpu_raster.render`` of the same scene.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageSequence

from cpu_raster.render import render
from rasterlab import cli
from rasterlab.io.maps import id_colors, ids_to_rgb, normals_to_rgb
from rasterlab.scene import apply_overrides, load_scene
from rasterlab.turntable import FRAME_MS, frame_names
from rasterlab.views import turntable
from tests.helpers import one_error_line
from tests.unit.test_cli import QUAD_OBJ, QUAD_SCENE

SMALL = ["--size", "32x24"]

# A flat quad filling columns 2-5, rows 1-4 of an 8x8 picture, facing the camera (+z):
# its normal is (0, 0, 1) (tests/unit/test_cli.py's hand-computed quad).
QUAD_PIXELS = (slice(1, 5), slice(2, 6))

COURSE_SCENE = """\
[image]
width = 8
height = 8

[camera]
fx = 4.0
fy = 4.0
cx = 4.0
cy = 4.0

[render]
conventions = "course"

[[object]]
mesh = "m.obj"
"""


def run(capsys, *argv: str | os.PathLike[str]) -> tuple[int, str, str]:
    rc = cli.main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def read_png(path: Path) -> tuple[str, np.ndarray]:
    with Image.open(path) as im:
        im.load()
        return im.mode, np.asarray(im)


def demo_frame(size=(32, 24), **overrides):
    return render(apply_overrides(load_scene(None), size=size, **overrides))


@pytest.fixture()
def quad(tmp_path: Path) -> Path:
    (tmp_path / "quad.obj").write_text(QUAD_OBJ, encoding="utf-8")
    path = tmp_path / "quad.toml"
    path.write_text(QUAD_SCENE, encoding="utf-8")
    return path


@pytest.fixture()
def course(tmp_path: Path) -> Path:
    (tmp_path / "m.obj").write_text("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n", encoding="utf-8")
    path = tmp_path / "course.toml"
    path.write_text(COURSE_SCENE, encoding="utf-8")
    return path


# --------------------------------------------------------------------------- the encodings


def test_normal_encoding_by_hand():
    n = np.array([[[0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 0]]], np.float32)
    rgb = normals_to_rgb(n)
    assert rgb.dtype == np.uint8 and rgb.shape == (1, 5, 3)
    assert rgb[0].tolist() == [[128, 128, 255], [255, 128, 128], [0, 128, 128],
                               [128, 0, 128], [0, 0, 0]]
    # with a coverage mask, a pixel not drawn is black whatever its normal
    rgb = normals_to_rgb(n, np.array([[True, False, True, True, True]]))
    assert rgb[0, 1].tolist() == [0, 0, 0] and rgb[0, 4].tolist() == [128, 128, 128]


def test_id_colors_distinct_stable_and_never_black():
    ids = np.arange(-1, 5000)
    colors = id_colors(ids)
    assert colors.dtype == np.uint8 and colors.shape == (5001, 3)
    assert colors[0].tolist() == [0, 0, 0]  # -1: nothing drawn
    assert colors[1:].min() >= 64  # every id is clearly visible on black
    packed = colors[1:].astype(np.int64) @ np.array([65536, 256, 1])
    assert len(np.unique(packed)) == 5000
    # stable: fixed values, documented in rasterlab.io.maps
    assert id_colors(np.array([0, 1, 2, 3])).tolist() == [
        [160, 64, 64], [64, 160, 64], [160, 160, 64], [64, 64, 160]]
    assert ids_to_rgb(np.array([[2, -1]], np.int32)).tolist() == [[[160, 160, 64], [0, 0, 0]]]


def test_frame_names_are_zero_padded_to_n_minus_1_at_least_3_digits():
    assert frame_names(1) == ["frame_000.png"]
    assert frame_names(12)[-1] == "frame_011.png"
    assert frame_names(1000)[-1] == "frame_999.png"
    names = frame_names(1001)
    assert names[0] == "frame_0000.png" and names[-1] == "frame_1000.png"


# --------------------------------------------------------------------------- --ids, --normals


def test_ids_and_normals_npy_equal_the_frame(tmp_path, capsys):
    ids, normals = tmp_path / "ids.npy", tmp_path / "n.npy"
    rc, out, err = run(capsys, "render", "-o", tmp_path / "c.png", "--ids", ids,
                       "--normals", normals, *SMALL)
    assert rc == 0, err
    assert out.splitlines() == [out.strip()]
    assert f", ids {ids}" in out and f", normals {normals}" in out
    frame = demo_frame()
    saved_ids, saved_n = np.load(ids), np.load(normals)
    assert saved_ids.dtype == np.int32 and saved_ids.shape == (24, 32)
    assert saved_n.dtype == np.float32 and saved_n.shape == (24, 32, 3)
    np.testing.assert_array_equal(saved_ids, frame.object_id)
    np.testing.assert_array_equal(saved_n, frame.normal)
    assert set(np.unique(saved_ids)) >= {-1, 0, 1}  # the background and two objects at least
    assert not list(tmp_path.glob(".*.tmp"))


def test_ids_png_is_color_coded(tmp_path, capsys):
    ids = tmp_path / "ids.png"
    rc, _, err = run(capsys, "render", "-o", tmp_path / "c.png", "--ids", ids, *SMALL)
    assert rc == 0, err
    mode, pixels = read_png(ids)
    assert (mode, pixels.shape) == ("RGB", (24, 32, 3))
    object_id = demo_frame().object_id
    np.testing.assert_array_equal(pixels, id_colors(object_id))
    assert (pixels[object_id == -1] == 0).all()
    assert (pixels[object_id >= 0].max(axis=1) > 0).all()
    present = [k for k in np.unique(object_id) if k >= 0]
    colors = {tuple(pixels[object_id == k][0]) for k in present}
    assert len(present) >= 2 and len(colors) == len(present)
    for k in present:  # one color per id
        assert (pixels[object_id == k] == pixels[object_id == k][0]).all()


def test_normals_png_encoding(tmp_path, capsys):
    normals = tmp_path / "n.png"
    rc, _, err = run(capsys, "render", "-o", tmp_path / "c.png", "--normals", normals,
                     *SMALL)
    assert rc == 0, err
    mode, pixels = read_png(normals)
    assert (mode, pixels.shape) == ("RGB", (24, 32, 3))
    frame = demo_frame()
    expected = np.floor((frame.normal.astype(np.float64) * 0.5 + 0.5) * 255 + 0.5)
    expected[~frame.coverage] = 0
    np.testing.assert_array_equal(pixels, expected.astype(np.uint8))
    assert (pixels[~frame.coverage] == 0).all() and (~frame.coverage).any()


def test_the_hand_computed_quad_maps(tmp_path, capsys, quad):
    ids, normals = tmp_path / "ids.png", tmp_path / "n.png"
    rc, _, err = run(capsys, "render", quad, "-o", tmp_path / "q.png", "--ids", ids,
                     "--normals", normals)
    assert rc == 0, err
    want_n = np.zeros((8, 8, 3), np.uint8)
    want_n[QUAD_PIXELS] = (128, 128, 255)  # n = (0, 0, 1)
    np.testing.assert_array_equal(read_png(normals)[1], want_n)
    want_ids = np.zeros((8, 8, 3), np.uint8)
    want_ids[QUAD_PIXELS] = (160, 64, 64)  # object 0
    np.testing.assert_array_equal(read_png(ids)[1], want_ids)


def test_maps_are_drawn_only_when_asked(tmp_path, capsys, monkeypatch):
    from rasterlab.backend import Backend

    asked = []
    draw_prepared = Backend.draw_prepared

    def spy(self, prep, maps=True):
        asked.append(maps)
        return draw_prepared(self, prep, maps)

    monkeypatch.setattr(Backend, "draw_prepared", spy)
    assert run(capsys, "render", "-o", tmp_path / "a.png", *SMALL)[0] == 0
    assert run(capsys, "render", "-o", tmp_path / "b.png", "--depth", tmp_path / "d.npy",
               *SMALL)[0] == 0
    assert run(capsys, "render", "-o", tmp_path / "c.png", "--ids", tmp_path / "i.npy",
               *SMALL)[0] == 0
    assert asked == [False, False, True]


@pytest.mark.parametrize(("flags", "needle"), [
    (["--ids", "ids.txt"], "--ids ids.txt"),
    (["--normals", "n.jpg"], "--normals n.jpg"),
    (["--ids", "ids"], "--ids"),
    (["--normals", "missing/n.npy"], "no such directory"),
])
def test_bad_map_outputs_exit_2_before_rendering(tmp_path, capsys, monkeypatch, flags, needle):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "render", *flags, *SMALL)
    assert rc == 2
    one_error_line(err, needle)
    assert out == "" and not (tmp_path / "render.png").exists()


@pytest.mark.parametrize("flags", [["--ids", "i.png"], ["--normals", "n.npy"],
                                   ["--ids", "i.npy", "--normals", "n.png"]])
def test_course_scene_with_maps_exit_2(tmp_path, capsys, course, flags):
    rc, out, err = run(capsys, "render", course, "-o", tmp_path / "c.png",
                       *(tmp_path / f if f.endswith(("png", "npy")) else f for f in flags))
    assert rc == 2
    one_error_line(err, str(course), "course conventions draw color only", flags[0])
    assert out == "" and not (tmp_path / "c.png").exists()


# --------------------------------------------------------------------------- --turntable


def test_turntable_gif(tmp_path, capsys):
    gif = tmp_path / "spin.gif"
    rc, out, err = run(capsys, "render", "--turntable", "4", "-o", gif, *SMALL)
    assert rc == 0, err
    assert out.startswith(f"wrote {gif} (4 frames, 32x24, cpu, ")
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.size == (32, 24)
        assert im.info.get("loop") == 0  # forever
        frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)]
        assert im.info.get("duration") == FRAME_MS
    assert len(frames) == 4
    # one 256-color palette for all frames: frame 0 is the plain render, within its error
    expected = demo_frame().color.astype(int)
    error = np.abs(frames[0].astype(int) - expected)
    assert error.mean() < 3.0 and error.max() <= 48
    assert not list(tmp_path.glob(".*.tmp"))


def test_turntable_frames_folder_equal_plain_renders(tmp_path, capsys):
    """Each PNG frame k is exactly the plain render with the camera of
    rasterlab.views.turntable (the other flags apply as for one render)."""
    folder = tmp_path / "frames"
    rc, out, err = run(capsys, "render", "--turntable", "5", "-o", f"{folder}/",
                       "--shading", "flat", *SMALL)
    assert rc == 0, err
    names = sorted(p.name for p in folder.iterdir())
    assert names == [f"frame_00{k}.png" for k in range(5)]
    assert out.startswith(f"wrote {folder / 'frame_000.png'} .. frame_004.png (5 frames, ")
    scene = apply_overrides(load_scene(None), size=(32, 24), shading="flat")
    cameras = turntable(scene.camera, 5)
    for k, name in enumerate(names):
        mode, pixels = read_png(folder / name)
        assert mode == "RGB"
        want = render(dataclasses.replace(scene, camera=cameras[k])).color
        np.testing.assert_array_equal(pixels, want, err_msg=name)
    np.testing.assert_array_equal(read_png(folder / names[0])[1], render(scene).color)
    assert not np.array_equal(read_png(folder / names[1])[1], render(scene).color)


def test_turntable_into_an_existing_folder_and_the_default_gif(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "keep.txt").write_text("mine")
    rc, _, err = run(capsys, "render", "--turntable", "2", "-o", "out", *SMALL)
    assert rc == 0, err
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "frame_000.png", "frame_001.png", "keep.txt"]
    rc, out, err = run(capsys, "render", "--turntable", "2", *SMALL)
    assert rc == 0, err
    assert out.startswith("wrote turntable.gif (2 frames, ")
    with Image.open(tmp_path / "turntable.gif") as im:
        assert im.n_frames == 2
    assert not (tmp_path / "render.png").exists()


def test_turntable_prints_a_progress_bar_on_stderr(tmp_path, capsys):
    rc, out, err = run(capsys, "render", "--turntable", "3", "-o", tmp_path / "s.gif", *SMALL)
    assert rc == 0, err
    lines = [s for s in err.splitlines() if s.startswith("turntable [")]
    assert lines and "3/3" in lines[-1]
    assert "[" not in out and out.count("\n") == 1  # stdout: the success line only


@pytest.mark.parametrize(("flags", "needle"), [
    (["--turntable", "0"], "--turntable"),
    (["--turntable", "-2"], "--turntable"),
    (["--turntable", "abc"], "--turntable"),
    (["--turntable", "2.5"], "--turntable"),
    (["--turntable", "3", "-o", "spin.png"], "spin.png"),
    (["--turntable", "3", "--ids", "i.png"], "--ids"),
    (["--turntable", "3", "--normals", "n.npy"], "--normals"),
    (["--turntable", "3", "--depth", "d.npy"], "--depth"),
    (["--turntable", "3", "-o", "no/such/dir/"], "no such directory"),
])
def test_bad_turntable_exit_2_with_one_line(tmp_path, capsys, monkeypatch, flags, needle):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "render", *flags, *SMALL)
    assert rc == 2
    one_error_line(err, needle)
    assert out == "" and list(tmp_path.iterdir()) == []


def test_turntable_of_a_course_scene_exit_2(tmp_path, capsys, course):
    rc, out, err = run(capsys, "render", course, "--turntable", "3", "-o", tmp_path / "s.gif")
    assert rc == 2
    one_error_line(err, str(course), "--turntable", "course")
    assert out == "" and not (tmp_path / "s.gif").exists()


def test_turntable_of_an_opencv_camera_orbits_the_scene(tmp_path):
    """An OpenCV camera's target is one unit in front of it: the turntable orbits the
    center of the scene's bounding box instead, so every frame shows the box (a camera
    orbiting the point one unit ahead would look away from it half of the turn)."""
    box = tmp_path / "box.obj"
    from rasterlab import shapes
    from rasterlab.turntable import orbit_center

    shapes.write_obj(box, shapes.box(1.0))
    w2c = "[[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 4.0]]"
    scene_path = tmp_path / "cv.toml"
    scene_path.write_text(
        '[image]\nwidth = 48\nheight = 32\n\n[camera]\nconvention = "opencv"\n'
        'K = [[40.0, 0.0, 23.5], [0.0, 40.0, 15.5], [0.0, 0.0, 1.0]]\n'
        f"world_to_camera = {w2c}\n\n[[object]]\nmesh = 'box.obj'\n")
    scene = load_scene(scene_path)
    assert scene.camera.size == (48, 32) and scene.camera.target == (0.0, 0.0, 3.0)
    assert orbit_center(scene) == (0.0, 0.0, 0.0)
    out = tmp_path / "frames"
    assert cli.main(["render", str(scene_path), "--turntable", "4", "-o", f"{out}/"]) == 0
    for name in frame_names(4):
        rgb = np.asarray(Image.open(out / name).convert("RGB"))
        assert (rgb.max(axis=2) > 0).sum() > 100, name  # the box (144 px) in every frame


def test_id_colors_use_all_21_bits():
    """k and k + 2**20 differ only in bit 20 of k + 1 (blue's lowest level bit here)."""
    np.testing.assert_array_equal(
        id_colors(np.array([0, 2**20, 2**20 - 1, 2**21 - 2])),
        [[160, 64, 64], [160, 64, 65], [64, 64, 65], [255, 255, 255]])


def test_the_opencv_orbit_center_is_the_middle_of_the_box_not_the_mean():
    """Two triangles far apart, one bigger: the middle of their bounding box, not the mean
    of the corners (which the three corners of the near one pull toward them)."""
    from rasterlab import Camera, Mesh, Scene, SceneObject
    from rasterlab.turntable import orbit_center

    mesh = Mesh.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 0, 0], [3.1, 0, 0],
                             [3, 0.1, 0]], [[0, 1, 2], [3, 4, 5]])
    w2c = np.diag([1.0, -1.0, -1.0, 1.0])
    w2c[2, 3] = 5.0
    cam = Camera.from_opencv([[50, 0, 32], [0, 50, 24], [0, 0, 1]], w2c, 64, 48)
    np.testing.assert_allclose(orbit_center(Scene(objects=[SceneObject(mesh=mesh)],
                                                   camera=cam)), (1.55, 0.5, 0.0))
