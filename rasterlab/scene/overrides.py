"""The command-line flags over a scene (docs/contract.md §2): :func:`apply_overrides`."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_SHADOWS, MAX_SHININESS
from rasterlab.scene.framing import DEPTH_MARGIN, _frame
from rasterlab.scene.model import (
    CULLS,
    FILTERS,
    INTERPOLATIONS,
    SHADINGS,
    WRAPS,
    Camera,
    Image,
    Light,
    Scene,
)
from rasterlab.scene.reader import _COURSE
from rasterlab.scene.values import (
    Invalid,
    _enum,
    _file,
    _int,
    _nonzero_direction,
    _norm,
    _num,
    _sub,
    _vec,
    check_size,
    show,
)


@dataclass(frozen=True)
class Overrides:
    """The command-line flags over a scene (docs/contract.md §2); None = not given.

    texture / normal_map: a path (relative to the current directory, must be a file) or
    "none" (texture "none": no texture, not even the MTL's). size: (width, height), checked
    like [image]; for a scene loaded from a bare OBJ a new size re-frames the default
    camera for the new aspect ratio, so the model still fits. light: a light direction
    (non-zero): the first light becomes a directional one of that direction (its color,
    intensity and ambient kept). specular: (ks, ns or None) for every object. shadows:
    every directional light casts shadows (the default headlight becomes one shadowing
    light; its shadows are hidden behind what casts them). The object flags apply to
    every object.
    """

    shading: str | None = None
    texture: str | os.PathLike[str] | None = None
    normal_map: str | os.PathLike[str] | None = None
    size: tuple[int, int] | None = None
    interpolation: str | None = None
    filter: str | None = None
    light: tuple[float, float, float] | None = None
    wrap: str | None = None
    cull: str | None = None
    specular: tuple[float, float | None] | None = None
    shadows: bool = False

    def apply(self, scene: Scene) -> Scene:
        """``scene`` with these flags; a bad flag is a RasterlabError naming it."""
        try:
            if scene.render.conventions == "course":
                self._check_course()
            image, camera = self._image_and_camera(scene)
            lights = scene.lights
            if self.light is not None:
                direction = _vec(self.light, "--light")
                _nonzero_direction(direction, "--light")
                lights = _override_light(lights, direction)
            if self.shadows:
                lights = _with_shadows(lights)
            obj_vals = {**self._object_values(), **_override_material(self.specular)}
            render_vals = self._render_values()
        except Invalid as e:
            raise RasterlabError(str(e)) from None
        objects = tuple(dataclasses.replace(o, **obj_vals) for o in scene.objects)
        render = dataclasses.replace(scene.render, **render_vals)
        return dataclasses.replace(scene, image=image, camera=camera, lights=lights,
                                   render=render, objects=objects)

    def _check_course(self) -> None:
        """The flags that have no meaning under the labs' conventions."""
        for flag, value in (("--interpolation", self.interpolation),
                            ("--filter", self.filter), ("--wrap", self.wrap)):
            if value is not None:
                raise Invalid(f"{flag} has no meaning under {_COURSE} (the labs "
                               "interpolate in screen space and read the nearest texel)")
        if self.normal_map not in (None, "none"):
            raise Invalid(f"--normal-map has no meaning under {_COURSE}")
        if self.shadows:
            raise Invalid(f"--shadows has no meaning under {_COURSE} (the labs draw no "
                           "shadows)")

    def _object_values(self) -> dict[str, Any]:
        """--shading, --texture, --normal-map as SceneObject values."""
        vals: dict[str, Any] = {}
        if self.shading is not None:
            vals["shading"] = _enum(self.shading, "--shading", SHADINGS)
        if self.texture is not None:
            if self.texture == "none":
                vals["texture"], vals["use_mtl_texture"] = None, False
            else:
                vals["texture"] = _file(self.texture, "--texture", Path.cwd())
                vals["use_mtl_texture"] = True
        if self.normal_map is not None:
            vals["normal_map"] = (None if self.normal_map == "none"
                                  else _file(self.normal_map, "--normal-map", Path.cwd()))
        return vals

    def _render_values(self) -> dict[str, Any]:
        """--interpolation, --filter, --wrap, --cull as RenderSettings values."""
        vals: dict[str, Any] = {}
        for value, key, choices in ((self.interpolation, "interpolation", INTERPOLATIONS),
                                    (self.filter, "filter", FILTERS),
                                    (self.wrap, "wrap", WRAPS), (self.cull, "cull", CULLS)):
            if value is not None:
                vals[key] = _enum(value, f"--{key}", choices)
        return vals

    def _image_and_camera(self, scene: Scene) -> tuple[Image, Camera]:
        """--size, and the re-framed default camera of a bare OBJ."""
        image, camera = scene.image, scene.camera
        if self.size is None:
            return image, camera
        size = self.size
        if not isinstance(size, (tuple, list)) or len(size) != 2:
            raise Invalid(f"--size must be (width, height), got {show(size)}")
        w, h = _int(size[0], "--size width"), _int(size[1], "--size height")
        check_size(w, h, "--size")
        image = dataclasses.replace(image, width=w, height=h)
        if camera.size is not None:  # the intrinsics stay in pixels, as for fx, fy, cx, cy
            camera = dataclasses.replace(camera, size=(w, h))
        from_obj = scene.source is not None and scene.source.suffix.lower() == ".obj"
        resized = (w, h) != (scene.image.width, scene.image.height)
        if from_obj and resized and camera.fov is not None:
            # Our own default camera: recover its sphere (target = c, far = d + 1.2 r).
            d = _norm(_sub(camera.eye, camera.target))
            r = (camera.far - d) / DEPTH_MARGIN
            if r > 0.0:
                camera = _frame(camera.target, r, w, h)
        return image, camera


def apply_overrides(scene: Scene, overrides: Overrides | None = None, **flags: Any) -> Scene:
    """``scene`` with the command-line flags: an :class:`Overrides`, or its fields as
    keywords (``apply_overrides(scene, shading="flat", size=(64, 64))``)."""
    if overrides is not None and flags:
        raise TypeError("apply_overrides: give an Overrides or keywords, not both")
    return (overrides if overrides is not None else Overrides(**flags)).apply(scene)


def _override_light(lights: tuple[Light, ...], direction: tuple[float, ...]
                    ) -> tuple[Light, ...]:
    """``--light``: the first light becomes a directional one of ``direction`` (its color,
    intensity, ambient and shadows kept)."""
    first = dataclasses.replace(lights[0], type="directional", direction=direction,
                                position=Light().position, attenuation=Light().attenuation)
    return (first,) + lights[1:]


def _with_shadows(lights: tuple[Light, ...]) -> tuple[Light, ...]:
    """``--shadows``: every directional light of ``lights`` casts shadows."""
    directional = sum(src.type == "directional" for src in lights)
    if directional == 0:
        raise Invalid("--shadows: the scene has no directional light (only directional "
                       "lights cast shadows)")
    if directional > MAX_SHADOWS:
        raise Invalid(f"--shadows: {directional} directional lights, but at most "
                       f"{MAX_SHADOWS} can cast shadows")
    return tuple(dataclasses.replace(src, shadows=True) if src.type == "directional" else src
                 for src in lights)


def _override_material(specular: tuple[float, float | None] | None) -> dict[str, Any]:
    """``--specular KS[,NS]`` as object values."""
    if specular is None:
        return {}
    ks = _num(specular[0], "--specular")
    if not 0.0 <= ks <= 1.0:
        raise Invalid(f"--specular: ks must be 0..1, got {ks:g}")
    vals: dict[str, Any] = {"specular": (ks, ks, ks)}
    if specular[1] is not None:
        ns = _num(specular[1], "--specular")
        if not 0.0 <= ns <= MAX_SHININESS:
            raise Invalid(f"--specular: the shininess must be 0..{MAX_SHININESS:g}, got {ns:g}")
        vals["shininess"] = ns
    return vals
