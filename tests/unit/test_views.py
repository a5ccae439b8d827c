"""Many views of one scene (docs/contract.md §11, rasterlab.views): render_views draws each
camera over one prepared scene and gives exactly the Frames of rendering the scene with
each camera; the turntable's cameras orbit the target about the up axis."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import cpu_raster
from rasterlab import Camera, Image, Light, RasterlabError, Scene, SceneObject, shapes
from rasterlab.scene import RenderSettings
from rasterlab.scene.camera_checks import check_cameras
from rasterlab.views import turntable, view_prepared

FIELDS = ("color", "depth", "coverage", "object_id", "normal")


def small_scene(lights: tuple[Light, ...] | None = None) -> Scene:
    """A sphere and a box on a floor, 48x40, the default headlight (no direction: it
    travels along each view's axis) unless ``lights`` says otherwise."""
    return Scene(
        image=Image(48, 40), camera=Camera(eye=(0.5, 1.0, 4.0), fov=45.0, near=0.5),
        lights=(Light(),) if lights is None else lights,
        render=RenderSettings(shadow_map_size=128),
        objects=(SceneObject(mesh=shapes.uv_sphere(10, 20), shading="phong",
                             specular=(0.4, 0.4, 0.4)),
                 SceneObject(mesh=shapes.box(0.6), shading="flat", translate=(0.9, 0, 0.3)),
                 SceneObject(mesh=shapes.grid_plane(2, 2, (4.0, 4.0)), shading="gouraud",
                             rotate=(-90.0, 0.0, 0.0), translate=(0.0, -1.0, 0.0))))


def assert_same(a, b, label: str) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and np.array_equal(x, y), f"{label}: {name} differs"


def cameras() -> list[Camera]:
    k = np.array([[40.0, 0.0, 15.5], [0.0, 40.0, 11.5], [0.0, 0.0, 1.0]])
    w2c = np.diag([1.0, -1.0, -1.0, 1.0])  # from (0, 0, 5) down -z (OpenCV: y down,
    w2c[2, 3] = 5.0                           # z forward)
    return [*turntable(small_scene().camera, 3),
            Camera(eye=(0.0, 3.0, 0.5), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), fov=60),
            Camera.from_opencv(k, w2c, 32, 24)]  # another size than the scene's image


@pytest.mark.parametrize("lights", [
    (Light(),),  # a headlight: moves with each view
    (Light(direction=(0.3, -1.0, -0.4), shadows=True), Light(type="point",
                                                              position=(1, 2, 2))),
    (Light(shadows=True),),  # a shadowing headlight: its shadow map moves too
], ids=["headlight", "fixed-shadows-point", "shadowing-headlight"])
def test_render_views_equals_one_render_per_camera(lights):
    sc = small_scene(lights)
    cams = cameras()
    frames = cpu_raster.render_views(sc, cams)
    assert len(frames) == len(cams)
    for k, (cam, frame) in enumerate(zip(cams, frames, strict=True)):
        alone = cpu_raster.render(dataclasses.replace(sc, camera=cam, image=None
                                                      if cam.size else sc.image))
        assert_same(frame, alone, f"view {k}")
        assert frame.coverage.sum() > 100, f"view {k} draws next to nothing"
    assert frames[-1].color.shape == (24, 32, 3)


def test_views_differ_and_maps_can_be_left_out():
    frames = cpu_raster.render_views(small_scene(), cameras()[:2], maps=False)
    assert frames[0].object_id is None and frames[1].normal is None
    assert not np.array_equal(frames[0].color, frames[1].color)


def test_view_prepared_shares_the_geometry():
    from rasterlab.prepare import prepare_scene

    sc = small_scene((Light(direction=(0.0, -1.0, 0.0), shadows=True),))
    prep = prepare_scene(sc)
    view = view_prepared(prep, sc, cameras()[1])
    for name in ("world", "normals", "uvs", "tangents", "face_normals", "tri_object",
                 "positions", "corner_index"):
        assert getattr(view, name) is getattr(prep, name), name
    assert view.objects is prep.objects
    assert view.shadow_view_proj is prep.shadow_view_proj  # a fixed light: the same fit
    assert not np.array_equal(view.view_proj, prep.view_proj)


def test_turntable_orbits_the_target_about_up():
    cam = Camera(eye=(1.0, 2.0, 3.0), target=(0.5, 0.0, -1.0), up=(0.0, 1.0, 0.0), fov=30)
    views = turntable(cam, 4)
    assert len(views) == 4 and views[0] is cam
    target = np.array(cam.target)
    rel = [np.array(v.eye) - target for v in views]
    for r in rel:
        assert math.isclose(np.linalg.norm(r), np.linalg.norm(rel[0]), rel_tol=1e-12)
        assert math.isclose(r[1], rel[0][1], abs_tol=1e-12)  # the height along up stays
    # a quarter turn counter-clockwise seen from above (+y toward the viewer): (x, z) ->
    # (z, -x)
    np.testing.assert_allclose(rel[1], (rel[0][2], rel[0][1], -rel[0][0]), atol=1e-12)
    np.testing.assert_allclose(rel[2], (-rel[0][0], rel[0][1], -rel[0][2]), atol=1e-12)
    assert all(v.target == cam.target and v.up == cam.up and v.fov == 30 for v in views)


def test_turntable_about_a_tilted_up_axis_keeps_the_distance_to_the_axis():
    cam = Camera(eye=(0.0, 0.0, 5.0), target=(0.0, 0.0, 0.0), up=(1.0, 1.0, 0.0))
    axis = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    for v in turntable(cam, 7):
        e = np.array(v.eye)
        assert math.isclose(e @ axis, 0.0, abs_tol=1e-12)
        assert math.isclose(np.linalg.norm(e), 5.0, rel_tol=1e-12)


def test_turntable_about_another_center_turns_the_target_too():
    """An OpenCV camera (its target one unit ahead) orbiting the origin, 5 units ahead of
    it: every view still looks at the origin, from 5 units away."""
    w2c = np.diag([1.0, -1.0, -1.0, 1.0])
    w2c[2, 3] = 5.0
    cam = Camera.from_opencv(np.array([[40.0, 0, 15.5], [0, 40.0, 11.5], [0, 0, 1]]), w2c,
                             32, 24)
    for v in turntable(cam, 6, center=(0.0, 0.0, 0.0)):
        eye, target = np.array(v.eye), np.array(v.target)
        assert math.isclose(np.linalg.norm(eye), 5.0, rel_tol=1e-12)
        forward = target - eye
        np.testing.assert_allclose(forward / np.linalg.norm(forward), -eye / 5.0, atol=1e-12)
        assert v.size == (32, 24) and v.fx == 40.0
    frames = cpu_raster.render_views(small_scene(), turntable(cam, 4, center=(0, 0, 0)))
    assert all(f.coverage.sum() > 100 for f in frames)


@pytest.mark.parametrize("center", [(0.0, 1.0), (0.0, float("nan"), 0.0)])
def test_turntable_center_must_be_a_point(center):
    with pytest.raises(RasterlabError, match="center"):
        turntable(Camera(), 3, center=center)


@pytest.mark.parametrize("frames", [0, -2, 2.5, True, "3"])
def test_turntable_needs_a_positive_integer(frames):
    with pytest.raises(RasterlabError, match="turntable"):
        turntable(Camera(), frames)


@pytest.mark.parametrize(("cams", "message"), [
    (Camera(), "sequence of Camera"),
    ("cams", "sequence of Camera"),
    ([Camera(), "x"], r"cameras\[1\] must be a Camera"),
    ([Camera(eye=(0, 0, 0), target=(0, 0, 0))], r"cameras\[0\] eye and target must differ"),
    ([Camera(up=(0.0, 0.0, 2.0))], r"cameras\[0\] up .* parallel"),
    ([Camera(near=2.0, far=1.0)], r"cameras\[0\] far"),
    ([Camera(fov=None)], r"cameras\[0\] has neither a fov nor"),
    ([Camera(size=(64, 0))], r"cameras\[0\] size: image size 64x0 must be at least 1x1"),
    ([Camera(size=(64, 100000))], r"cameras\[0\] size: image size 64x100000 is too large"),
    ([Camera(near=-1.0)], r"cameras\[0\] near must be greater than 0"),
    ([Camera(far=float("inf"))], r"cameras\[0\] far must be a finite number"),
    ([Camera(eye=(0.0, float("nan"), 3.0))], r"cameras\[0\] eye must be 3 finite numbers"),
    ([Camera(up=(0.0, 1.0))], r"cameras\[0\] up must be 3 finite numbers"),
    ([Camera(fov=float("nan"))], r"cameras\[0\] fov must be a finite number"),
    ([Camera(fov=-5.0)], r"cameras\[0\] fov must be between 0 and 180"),
    ([Camera(fov=200.0)], r"cameras\[0\] fov must be between 0 and 180"),
    ([Camera(fov=None, fx=0.0, fy=1.0, cx=0.0, cy=0.0)], r"cameras\[0\] fx and fy must be"),
    ([Camera(fov=None, fx=1.0, fy=1.0, cx=float("inf"), cy=0.0)],
     r"cameras\[0\] cx must be a finite number"),
])
def test_bad_cameras_are_refused_naming_the_camera(cams, message):
    with pytest.raises(RasterlabError, match=message):
        check_cameras(cams)
    with pytest.raises(RasterlabError, match=message):
        cpu_raster.render_views(small_scene(), cams)


def test_render_views_of_no_cameras_is_no_frames():
    assert cpu_raster.render_views(small_scene(), []) == []


def test_a_course_scene_is_refused():
    course = Scene(Image(16, 16), Camera(fx=8.0, fy=8.0, cx=8.0, cy=8.0), (Light(),),
                   RenderSettings(conventions="course"),
                   (SceneObject(shapes.grid_plane(1, 1), translate=(0.0, 0.0, 2.0)),))
    with pytest.raises(RasterlabError, match="OpenGL conventions"):
        cpu_raster.render_views(course, [course.camera])


def test_progress_is_called_after_each_view():
    from cpu_raster import CpuBackend

    calls = []
    CpuBackend().render_views(small_scene(), cameras()[:3], maps=False,
                              progress=lambda d, t: calls.append((d, t)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
