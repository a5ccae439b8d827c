"""The scene model: frozen dataclasses, the one description of a scene that every reader
makes (the TOML reader :mod:`rasterlab.scene.reader`, the bare OBJ, the Python API) and
both backends draw. The file format is docs/scene.md."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rasterlab import enums
from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_LIGHTS, MAX_PIXELS, MAX_SHININESS, MAX_SIDE
from rasterlab.mesh import Mesh

Vec3 = tuple[float, float, float]
Color = tuple[int, int, int]

# the choices of the scene file, declared once in rasterlab.enums: ("flat", "gouraud", ...)
SHADINGS = enums.choices(enums.Shading)
NORMALS = ("auto", "file", "average")
INTERPOLATIONS = enums.choices(enums.Interpolation)
FILTERS = enums.choices(enums.Filter)
WRAPS = enums.choices(enums.Wrap)
CULLS = enums.choices(enums.Cull)
SPECULARS = enums.choices(enums.Specular)
LIGHT_TYPES = enums.choices(enums.LightType)
# docs/contract.md §7 (rasterlab/course/conventions.py)
CONVENTIONS = enums.choices(enums.Conventions)
MODES = enums.choices(enums.Mode)
PROJECTIONS = enums.choices(enums.Projection)


@dataclass(frozen=True)
class Image:
    """Output size in pixels and the background color (RGB 0..255)."""

    width: int = 800
    height: int = 600
    background: Color = (0, 0, 0)

    def __post_init__(self) -> None:
        from rasterlab.scene.checks import image_values

        _store(self, image_values(self, MAX_SIDE, MAX_PIXELS))


@dataclass(frozen=True)
class Camera:
    """A look-at pinhole camera: either ``fov`` (vertical, degrees) or intrinsics fx, fy, cx, cy
    in pixels (cx, cy from the top-left corner). Exactly one of the two is set.

    ``skew`` (pixels, with the intrinsics) shears the pixel grid: a camera-space point
    (x, y, z), z < 0, lands at column cx + (fx x - skew y) / -z (OpenCV's K[0, 1]).
    ``size`` (width, height): the image the intrinsics were made for (set by
    :meth:`from_opencv`); a :class:`Scene` given no image takes its size from it."""

    eye: Vec3 = (0.0, 0.0, 3.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov: float | None = 45.0
    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None
    near: float = 0.1
    far: float = 100.0
    projection: str = "perspective"  # course only: "perspective" (u = fx x/z + cx) | "scale"
    skew: float = 0.0
    size: tuple[int, int] | None = None

    @classmethod
    def from_opencv(cls, K: Any, world_to_camera: Any, width: int, height: int,
                    near: float = 0.01, far: float = 100.0) -> Camera:
        """An OpenCV camera (docs/cameras.md): intrinsics ``K`` (3, 3)
        [[fx, s, cx], [0, fy, cy], [0, 0, 1]] and ``world_to_camera`` [R | t] (4, 4) or
        (3, 4), x right, y down, z forward; a point projecting to integer (u, v) lies at
        the center of pixel (column u, row v from the top). ``width`` x ``height`` is the
        image K is for (the scene's image size by default); near, far are distances
        along the view axis (camera Z). Skew K[0, 1] is supported. A bad argument (shape,
        NaN, a degenerate K, an R that is not a rotation) raises RasterlabError naming it."""
        from rasterlab.opencv import opencv_camera_fields

        return cls(**opencv_camera_fields(K, world_to_camera, width, height, near, far))


def _store(obj: Any, values: dict[str, Any]) -> None:
    """Set the checked ``values`` on the frozen dataclass ``obj`` (rasterlab.scene.checks:
    the stored forms of what the Python API was given)."""
    for key, value in values.items():
        object.__setattr__(obj, key, value)


@dataclass(frozen=True)
class Light:
    """One light (docs/contract.md §8): a ``[light]`` table or one of the ``[[light]]``.

    Directional: ``direction`` is where light travels (world space; under the course
    conventions the labs' l in camera space), None = the headlight (the camera's viewing
    direction; the labs' [0, 0, 1]). Point: ``position`` (world space) and ``attenuation``
    (c, l, q): radiance / (c + l d + q d^2) at distance d. ``color`` RGB 0..255 times
    ``intensity`` is the radiance; ``shadows``: a directional light casts shadows (a shadow
    map). ``ambient`` 0..1 is this light's share of the scene's ambient term
    (:attr:`Scene.ambient`, their sum). ``direction`` and ``ambient`` come first, so
    ``Light((0, 0, -1), 0.1)`` is a directional light with ambient 0.1."""

    direction: Vec3 | None = None
    ambient: float = 0.0
    type: str = "directional"
    position: Vec3 = (0.0, 0.0, 0.0)
    color: Color = (255, 255, 255)
    intensity: float = 1.0
    attenuation: Vec3 = (1.0, 0.0, 0.0)
    shadows: bool = False

    def __post_init__(self) -> None:
        from rasterlab.scene.checks import light_values

        _store(self, light_values(self, LIGHT_TYPES))


#: The name ``[[light]]`` code used for :class:`Light`: the same class.
LightSource = Light

@dataclass(frozen=True)
class RenderSettings:
    interpolation: str = "perspective"
    filter: str = "nearest"
    wrap: str = "repeat"
    cull: str = "back"
    mode: str = "fill"  # "fill" | "wireframe" | "points" (the last two: course only)
    conventions: str = "opengl"  # "opengl" (docs/contract.md §3-4) | "course" (§7)
    specular: str = "blinn"  # the highlight model: "blinn" | "phong"
    shadow_map_size: int = 2048  # texels per side of each shadow map


@dataclass(frozen=True)
class SceneObject:
    """One ``[[object]]``: a mesh file and how to draw it. Paths are absolute."""

    mesh: Path | Mesh  # a file (as loaded from a scene) or an in-memory Mesh (Python API)
    shading: str = "phong"
    normals: str = "auto"
    texture: Path | None = None  # None: the MTL's map_Kd if any, else plain color
    use_mtl_texture: bool = True  # False when the scene or CLI said texture = "none"
    normal_map: Path | None = None
    color: Color = (255, 255, 255)
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)
    quaternion: tuple[float, float, float, float] | None = None  # [w, x, y, z]; replaces rotate
    scale: Vec3 = (1.0, 1.0, 1.0)
    specular: Vec3 | None = None  # ks per channel 0..1; None: the MTL's Ks, else 0
    shininess: float | None = None  # Ns; None: the MTL's Ns, else 32
    specular_map: Path | None = None  # None: the MTL's map_Ks if any
    use_mtl_specular_map: bool = True  # False when the scene said specular_map = "none"

    def __post_init__(self) -> None:
        from rasterlab.scene.checks import object_values

        _store(self, object_values(self, SHADINGS, NORMALS, MAX_SHININESS))


@dataclass(frozen=True)
class Scene:
    """A scene: the image, the camera, 1 to MAX_LIGHTS lights (default: one white
    headlight), the render settings and the objects drawn into one z-buffer. Lists given
    for ``lights`` or ``objects`` are stored as tuples. ``image`` None (the default) is
    the 800x600 black :class:`Image`, or the camera's ``size`` when it has one (an
    :meth:`Camera.from_opencv`); an image of another size than the camera's is an error.
    """

    image: Image = None  # type: ignore[assignment]  # None -> resolved in __post_init__
    camera: Camera = Camera()
    lights: tuple[Light, ...] = (Light(),)
    render: RenderSettings = RenderSettings()
    objects: tuple[SceneObject, ...] = ()
    source: Path | None = None  # the scene file (or OBJ) it was loaded from

    def __post_init__(self) -> None:
        lights = tuple(self.lights) if isinstance(self.lights, (list, tuple)) else None
        if lights is None or not all(isinstance(x, Light) for x in lights):
            raise RasterlabError(f"Scene lights must be a tuple of Light, got {self.lights!r}")
        if not 1 <= len(lights) <= MAX_LIGHTS:
            raise RasterlabError(f"Scene lights: 1 to {MAX_LIGHTS} lights, got {len(lights)}")
        object.__setattr__(self, "lights", lights)
        object.__setattr__(self, "image", _scene_image(self.image, self.camera))
        object.__setattr__(self, "objects", tuple(self.objects))

    @property
    def ambient(self) -> float:
        """The ambient term: the sum of the lights' ``ambient`` (at most 1 in a file)."""
        return float(sum(x.ambient for x in self.lights))


def _scene_image(image: Image | None, camera: Camera) -> Image:
    """The image of a scene given ``image`` (None: the default, sized as the camera's
    ``size`` when it has one); an image whose size differs from the camera's is an error."""
    if image is None:
        if camera.size is None:
            return Image()
        return Image(width=camera.size[0], height=camera.size[1])
    if not isinstance(image, Image):
        raise RasterlabError(f"Scene image must be an Image, got {image!r}")
    if camera.size is not None and tuple(camera.size) != (image.width, image.height):
        w, h = camera.size
        raise RasterlabError(f"Scene image is {image.width}x{image.height} but the camera's "
                             f"intrinsics are for {w}x{h} (Camera.from_opencv width, "
                             "height); leave image out, or make them agree")
    return image
