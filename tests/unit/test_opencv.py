"""The OpenCV camera (docs/cameras.md, docs/contract.md §11): Camera.from_opencv and
``[camera] convention = "opencv"`` give view and projection matrices under which a camera
point (X, Y, Z) lands at GL window x = u + 1/2 (u = fx X/Z + s Y/Z + cx), row v + 1/2 from
the top, depth Z; bad K / [R|t] raise RasterlabError naming them."""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab import Camera, Image, RasterlabError, Scene
from rasterlab.opencv import CV_TO_GL, to_opencv
from rasterlab.scene import apply_overrides, load_scene
from rasterlab.transform import look_at, projection

K = np.array([[500.0, 3.0, 319.0], [0.0, 480.0, 241.0], [0.0, 0.0, 1.0]])


def rotation(axis, deg: float) -> np.ndarray:
    """Rodrigues' rotation about the unit ``axis``."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    x = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    th = np.radians(deg)
    return np.eye(3) + np.sin(th) * x + (1 - np.cos(th)) * x @ x


def w2c(r: np.ndarray, t) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, t
    return m


M = w2c(rotation((1.0, 2.0, -0.5), 40.0), (0.3, -0.1, 4.0))


def test_view_matrix_is_the_world_to_camera_with_y_and_z_flipped():
    cam = Camera.from_opencv(K, M, 640, 480)
    view = look_at(cam.eye, cam.target, cam.up)
    np.testing.assert_allclose(view, CV_TO_GL @ M, rtol=0, atol=1e-12)
    assert (cam.fx, cam.fy, cam.skew, cam.cx, cam.cy) == (500.0, 480.0, 3.0, 319.5, 241.5)
    assert cam.size == (640, 480) and (cam.near, cam.far) == (0.01, 100.0)


def test_points_land_on_opencv_pixel_centers_with_depth_z():
    """u = fx X/Z + s Y/Z + cx, v = fy Y/Z + cy (by hand): the window position of the
    projection is (u + 1/2, H - (v + 1/2)) (GL rows run bottom-up) and depth maps from Z."""
    w, h = 640, 480
    cam = Camera.from_opencv(K, M, w, h, near=0.5, far=50.0)
    vp = projection(cam, w, h) @ look_at(cam.eye, cam.target, cam.up)
    rng = np.random.default_rng(2)
    cam_pts = np.c_[rng.uniform(-1, 1, (20, 2)), rng.uniform(1, 9, 20)]
    X, Y, Z = cam_pts.T
    u = (K[0, 0] * X + K[0, 1] * Y) / Z + K[0, 2]
    v = K[1, 1] * Y / Z + K[1, 2]
    world = (cam_pts - M[:3, 3]) @ M[:3, :3]  # Rᵀ (X_cam - t)
    clip = np.c_[world, np.ones(20)] @ vp.T
    ndc = clip[:, :3] / clip[:, 3:]
    np.testing.assert_allclose((ndc[:, 0] + 1) / 2 * w, u + 0.5, rtol=0, atol=1e-9)
    np.testing.assert_allclose((ndc[:, 1] + 1) / 2 * h, h - (v + 0.5), rtol=0, atol=1e-9)
    np.testing.assert_allclose(clip[:, 3], Z, rtol=1e-12)  # w_clip = camera Z
    near, far = 0.5, 50.0
    want = (far + near) / (far - near) - 2 * far * near / ((far - near) * Z)
    np.testing.assert_allclose(ndc[:, 2], want, rtol=0, atol=1e-12)


def test_to_opencv_inverts_from_opencv_and_reads_fov_cameras():
    k, m = to_opencv(Camera.from_opencv(K, M, 640, 480), 640, 480)
    np.testing.assert_allclose(k, K, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m, M, rtol=0, atol=1e-12)
    k, m = to_opencv(Camera(eye=(0.0, 0.0, 3.0), fov=90.0), 200, 100)
    np.testing.assert_allclose(k, [[50, 0, 99.5], [0, 50, 49.5], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(m, w2c(np.diag([1.0, -1.0, -1.0]), (0, 0, 3)), atol=1e-12)


def test_the_scene_takes_its_image_size_from_the_camera():
    cam = Camera.from_opencv(K, M, 320, 200)
    assert Scene(camera=cam).image == Image(320, 200)
    assert Scene(Image(320, 200, (1, 2, 3)), cam).image.background == (1, 2, 3)
    with pytest.raises(RasterlabError, match="800x600 but the camera's intrinsics are for "
                                             "320x200"):
        Scene(Image(), cam)
    resized = apply_overrides(Scene(camera=cam), size=(64, 40))
    assert resized.image.width == 64 and resized.camera.size == (64, 40)


def _bad(k=K, m=M, w=640, h=480, near=0.01, far=100.0):
    return lambda: Camera.from_opencv(k, m, w, h, near, far)


BAD = [
    ("K", _bad(k=np.eye(2)), "shape"),
    ("K", _bad(k=[[1, 0, 0], [0, 1, 0], [0, 0, np.nan]]), "finite"),
    ("K", _bad(k=[[0, 0, 5], [0, 1, 5], [0, 0, 1]]), "degenerate"),
    ("K", _bad(k=[[1, 0, 5], [0, -1, 5], [0, 0, 1]]), "degenerate"),
    ("K", _bad(k=[[1, 0, 5], [0, 1, 5], [0, 0, 2]]), "[0, 0, 1]"),
    ("K", _bad(k=[[1, 0, 5], [0.1, 1, 5], [0, 0, 1]]), "[0, 0, 1]"),
    ("K", _bad(k=[["a"] * 3] * 3), "real numbers"),
    ("world_to_camera", _bad(m=np.eye(3)), "shape"),
    ("world_to_camera", _bad(m=np.diag([2.0, 1, 1, 1])), "rotation"),
    ("world_to_camera", _bad(m=np.diag([-1.0, 1, 1, 1])), "rotation"),
    ("world_to_camera", _bad(m=np.full((4, 4), np.inf)), "finite"),
    ("world_to_camera", _bad(m=np.ones((4, 4))), "bottom row"),
    ("width", _bad(w=64.5), "integer"),
    ("width x height", _bad(h=0), "pixels per side"),
    ("near", _bad(near=0.0), "greater than 0"),
    ("far", _bad(far=0.001), "greater than near"),
]


@pytest.mark.parametrize(("name", "make", "why"), BAD,
                         ids=[f"{b[0]}-{i}" for i, b in enumerate(BAD)])
def test_bad_arguments_raise_rasterlab_error_naming_them(name, make, why):
    with pytest.raises(RasterlabError) as e:
        make()
    assert e.value.reason.startswith(name), e.value.reason
    assert why in e.value.reason, e.value.reason


def test_a_3x4_world_to_camera_is_accepted():
    a = Camera.from_opencv(K, M[:3], 640, 480)
    assert a == Camera.from_opencv(K, M, 640, 480)


def _toml(tmp_path, camera: str, image: str = "width = 64\nheight = 48") -> Scene:
    (tmp_path / "t.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = tmp_path / "s.toml"
    path.write_text(f"[image]\n{image}\n\n[camera]\n{camera}\n\n[[object]]\nmesh = 't.obj'\n")
    return load_scene(path)


def _rows(a) -> str:
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in r) + "]" for r in a) + "]"


def test_toml_opencv_camera_is_the_python_one(tmp_path):
    text = f'convention = "opencv"\nK = {_rows(K)}\nworld_to_camera = {_rows(M)}\nnear = 0.5'
    scene = _toml(tmp_path, text)
    assert scene.camera == Camera.from_opencv(K, M, 64, 48, near=0.5)
    assert scene.image == Image(64, 48)
    three = _toml(tmp_path, f'convention = "opencv"\nK = {_rows(K)}\n'
                            f'world_to_camera = {_rows(M[:3])}')
    assert three.camera == Camera.from_opencv(K, M, 64, 48)
    assert _toml(tmp_path, 'convention = "opengl"\nfov = 30.0').camera.fov == 30.0


@pytest.mark.parametrize(("camera", "message"), [
    ('convention = "opencv"\nK = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]', "needs world_to_camera"),
    ('convention = "opencv"\nworld_to_camera = []', "needs K"),
    ('convention = "opencv"\nK = [[1, 0, 0], [0, 1, 0]]\nworld_to_camera = []',
     "K must be 3 rows of 3 numbers"),
    ('convention = "opencv"\nK = [[0, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     'world_to_camera = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]', "K is degenerate"),
    ('convention = "opencv"\nK = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     'world_to_camera = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]',
     "world_to_camera: its 3x3 part R must be a rotation"),
    ('convention = "opencv"\nfov = 40.0', "fov has no meaning"),
    ('convention = "opencv"\neye = [0, 0, 1]', "eye has no meaning"),
    ('convention = "opencv"\nK = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     'world_to_camera = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\nfar = 0.001',
     "far (0.001) must be greater than near"),
    ('convention = "cv"', "convention must be one of"),
    ('K = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]', 'K is a key of [camera] convention = "opencv"'),
])
def test_toml_opencv_mistakes_name_the_key_and_line(tmp_path, camera, message):
    with pytest.raises(RasterlabError) as e:
        _toml(tmp_path, camera)
    assert message in e.value.reason, e.value.reason
    assert e.value.line is not None and e.value.line >= 5  # [camera] starts at line 5


def test_course_scenes_refuse_the_opencv_keys(tmp_path):
    with pytest.raises(RasterlabError, match="convention has no meaning under"):
        _toml(tmp_path, 'convention = "opencv"\nfx = 1.0\nfy = 1.0\ncx = 0.0\ncy = 0.0',
              image='width = 64\nheight = 48\n\n[render]\nconventions = "course"')
