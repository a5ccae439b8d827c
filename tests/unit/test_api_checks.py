"""The Python API's parts checked as the scene file's are (docs/contract.md §11,
rasterlab.scene.checks): a bad SceneObject, Light, Image or camera made in code is a
RasterlabError naming it, never a TypeError, ValueError or KeyError from a backend; numpy
arrays and scalars are taken where the file takes lists."""

from __future__ import annotations

import numpy as np
import pytest

import cpu_raster
from rasterlab import Camera, Image, Light, RasterlabError, Scene, SceneObject, shapes

BOX = shapes.box(1.0)


@pytest.mark.parametrize(("kw", "message"), [
    ({"color": (300, 0, 0)}, "SceneObject color components must be 0..255"),
    ({"color": (1, 2)}, "SceneObject color must be 3 integers"),
    ({"color": (0.5, 0.5, 0.5)}, "SceneObject color must be 3 integers"),
    ({"translate": (0, 0)}, "SceneObject translate must be 3 numbers"),
    ({"rotate": "abc"}, "SceneObject rotate must be 3 numbers"),
    ({"scale": (1, float("nan"), 1)}, "SceneObject scale must hold finite numbers"),
    ({"scale": 0}, "SceneObject scale must be non-zero"),
    ({"quaternion": (0, 0, 0, 0)}, "SceneObject quaternion must have a non-zero norm"),
    ({"shading": "toon"}, "SceneObject shading must be one of 'flat', 'gouraud', 'phong'"),
    ({"normals": "smooth"}, "SceneObject normals must be one of"),
    ({"shininess": -1.0}, "SceneObject shininess must be a finite number 0..10000"),
    ({"specular": 1.5}, r"SceneObject specular \(ks\) must be 0..1"),
    ({"specular": (0.1, 0.2)}, "SceneObject specular must be 3 numbers"),
    ({"texture": 3}, "SceneObject texture must be a file path or None"),
    ({"mesh": np.zeros(3)}, "SceneObject mesh must be a Mesh"),
])
def test_a_bad_scene_object_names_its_field(kw, message):
    args = {"mesh": BOX, **kw}
    with pytest.raises(RasterlabError, match=message):
        SceneObject(**args)


@pytest.mark.parametrize(("kw", "message"), [
    ({"direction": (0, 0, 0)}, "Light direction must not be the zero vector"),
    ({"direction": (0, 1)}, "Light direction must be 3 numbers"),
    ({"intensity": -1}, "Light intensity must be a finite number >= 0"),
    ({"intensity": float("inf")}, "Light intensity must be a finite number"),
    ({"color": (1.5, 0, 0)}, "Light color must be 3 integers"),
    ({"type": "spot"}, "Light type must be one of 'directional', 'point'"),
    ({"attenuation": (0, 0, 0)}, "Light attenuation must be >= 0 and not all 0"),
    ({"ambient": 2.0}, "Light ambient must be a finite number 0..1"),
    ({"shadows": "yes"}, "Light shadows must be True or False"),
])
def test_a_bad_light_names_its_field(kw, message):
    with pytest.raises(RasterlabError, match=message):
        Light(**kw)


@pytest.mark.parametrize(("kw", "message"), [
    ({"width": 0}, "Image size 0x600"),
    ({"width": 2.5}, "Image width must be an integer"),
    ({"height": True}, "Image height must be an integer"),
    ({"background": (0, 0, 256)}, "Image background components must be 0..255"),
])
def test_a_bad_image_names_its_field(kw, message):
    with pytest.raises(RasterlabError, match=message):
        Image(**kw)


@pytest.mark.parametrize(("cam", "message"), [
    (Camera(eye=(0, 0, 0), target=(0, 0, 0)), "Scene camera eye and target must differ"),
    (Camera(up=(0.0, 0.0, 1.0)), "Scene camera up .* is parallel"),
    (Camera(fov=None), "Scene camera has neither a fov nor"),
    (Camera(near=5.0, far=1.0), r"Scene camera far \(1\) must be greater than near"),
])
def test_a_bad_camera_is_refused_when_rendering(cam, message):
    scene = Scene(objects=[SceneObject(mesh=BOX)], camera=cam)
    with pytest.raises(RasterlabError, match=message):
        cpu_raster.render(scene)


def test_arrays_and_scalars_are_taken_as_the_file_takes_lists():
    obj = SceneObject(mesh=BOX, translate=np.array([0, 0, 1]), rotate=np.float32([1, 2, 3]),
                      scale=2, specular=0.25, color=np.array([10, 20, 30]), shininess=8)
    assert obj.translate == (0.0, 0.0, 1.0) and obj.rotate == (1.0, 2.0, 3.0)
    assert obj.scale == (2.0, 2.0, 2.0) and obj.specular == (0.25, 0.25, 0.25)
    assert obj.color == (10, 20, 30) and type(obj.color[0]) is int and obj.shininess == 8.0
    light = Light(direction=np.array([0.0, -1.0, 0.0]), color=np.uint8([1, 2, 3]))
    assert light.direction == (0.0, -1.0, 0.0) and light.color == (1, 2, 3)
    a = cpu_raster.render(Scene(image=Image(24, 16), objects=[obj], lights=(light,)))
    b = cpu_raster.render(Scene(image=Image(24, 16), lights=(Light((0, -1, 0), color=(1, 2, 3)),),
                                objects=[SceneObject(mesh=BOX, translate=(0, 0, 1),
                                                     rotate=(1, 2, 3), scale=(2, 2, 2),
                                                     specular=(0.25,) * 3, color=(10, 20, 30),
                                                     shininess=8.0)]))
    assert np.array_equal(a.color, b.color)


@pytest.mark.parametrize(("kw", "message"), [
    ({"specular": (0.5, 2.0, 0.5)}, r"SceneObject specular \(ks\) must be 0..1"),
    ({"scale": (1, 0, 1)}, "SceneObject scale must be non-zero"),
])
def test_one_bad_component_is_enough(kw, message):
    with pytest.raises(RasterlabError, match=message):
        SceneObject(mesh=BOX, **kw)


@pytest.mark.parametrize("value", [1, 0])
def test_light_shadows_must_be_a_bool(value):
    with pytest.raises(RasterlabError, match="Light shadows must be True or False"):
        Light((0, 0, -1), shadows=value)


def test_a_camera_near_of_zero_is_refused():
    from rasterlab.scene.camera_checks import check_cameras

    with pytest.raises(RasterlabError, match=r"cameras\[0\] near must be greater than 0, "
                                             r"got 0.0"):
        check_cameras([Camera(near=0.0)])
