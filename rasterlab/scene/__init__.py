"""The scene: its model (:mod:`~rasterlab.scene.model`), the reader of scene files, bare
OBJs and the demo (:mod:`~rasterlab.scene.reader`, :func:`load_scene`; the format is
docs/scene.md) and the command-line overrides (:mod:`~rasterlab.scene.overrides`).

Everything is importable from here: ``from rasterlab.scene import Scene, load_scene``.
"""

from rasterlab.limits import MAX_LIGHTS, MAX_PIXELS, MAX_SHADOW_MAP, MAX_SHADOWS, MAX_SIDE
from rasterlab.scene.framing import default_camera
from rasterlab.scene.model import (
    CONVENTIONS,
    CULLS,
    FILTERS,
    INTERPOLATIONS,
    LIGHT_TYPES,
    MODES,
    NORMALS,
    PROJECTIONS,
    SHADINGS,
    SPECULARS,
    WRAPS,
    Camera,
    Color,
    Image,
    Light,
    LightSource,
    RenderSettings,
    Scene,
    SceneObject,
    Vec3,
)
from rasterlab.scene.overrides import Overrides, apply_overrides
from rasterlab.scene.reader import key_line, load_scene
from rasterlab.scene.values import Invalid, check_size, show

__all__ = [
    "CONVENTIONS", "CULLS", "FILTERS", "INTERPOLATIONS", "LIGHT_TYPES", "MAX_LIGHTS",
    "MAX_PIXELS", "MAX_SHADOWS", "MAX_SHADOW_MAP", "MAX_SIDE", "MODES", "NORMALS",
    "PROJECTIONS", "SHADINGS", "SPECULARS", "WRAPS", "Camera", "Color", "Image", "Light",
    "LightSource", "Overrides", "RenderSettings", "Scene", "SceneObject", "Vec3",
    "Invalid", "check_size", "show", "apply_overrides", "default_camera", "key_line",
    "load_scene",
]
