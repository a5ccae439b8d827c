"""``[camera] convention = "opencv"`` (docs/cameras.md): a scene file's camera given as
OpenCV's intrinsics K and world_to_camera [R | t], read into the model's Camera by
:func:`rasterlab.opencv.opencv_camera_fields`, for the image of the ``[image]`` table.

```toml
[camera]
convention = "opencv"
K = [[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]]
world_to_camera = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 3], [0, 0, 0, 1]]
near = 0.01     # optional, along the view axis (camera Z)
far = 100.0
```
"""

from __future__ import annotations

from typing import Any

from rasterlab import opencv
from rasterlab.errors import RasterlabError
from rasterlab.scene.model import Camera, Image
from rasterlab.scene.values import Invalid, _enum, _is_number, _num, _Table, show

CONVENTIONS = ("opengl", "opencv")
#: The keys of an OpenGL ``[camera]`` that an OpenCV one does not take.
_OPENGL_ONLY = ("eye", "target", "up", "fov", "fx", "fy", "cx", "cy", "projection")
#: The keys only an OpenCV ``[camera]`` takes.
OPENCV_ONLY = ("K", "world_to_camera")


def camera_convention(t: _Table) -> str:
    """The ``[camera] convention`` of the table: "opengl" (the default) or "opencv"."""
    if not t.has("convention"):
        return "opengl"
    return _enum(t.get("convention"), t.name("convention"), CONVENTIONS)


def check_opengl_keys(t: _Table) -> None:
    """An OpenGL ``[camera]`` (no convention, or "opengl") has no K or world_to_camera."""
    for key in OPENCV_ONLY:
        if t.has(key):
            raise Invalid(f'{t.name(key)} is a key of [camera] convention = "opencv"',
                           t.at(key))


def _rows(v: Any, name: str, rows: tuple[int, ...], columns: int) -> list[list[float]]:
    """A TOML matrix: a list of ``rows`` lists of ``columns`` numbers."""
    ok = isinstance(v, list) and len(v) in rows and all(
        isinstance(r, list) and len(r) == columns and all(_is_number(x) for x in r) for r in v)
    if not ok:
        count = " or ".join(str(r) for r in rows)
        raise Invalid(f"{name} must be {count} rows of {columns} numbers, got {show(v)}",
                       getattr(name, "at", None))
    return [[float(x) for x in r] for r in v]


def read_opencv_camera(t: _Table, image: Image) -> Camera:
    """``[camera] convention = "opencv"`` for ``image``: K (3 rows of 3 numbers) and
    world_to_camera (4 or 3 rows of 4) required, near (0.01) and far (100) optional; the
    OpenGL keys (eye, fov, fx, ...) are refused."""
    for key in _OPENGL_ONLY:
        if t.has(key):
            raise Invalid(f'{t.name(key)} has no meaning with [camera] convention = '
                           '"opencv" (give K and world_to_camera)', t.at(key))
    for key in OPENCV_ONLY:
        if not t.has(key):
            raise Invalid(f'[camera] convention = "opencv" needs {key}', t.at())
    k = _rows(t.get("K"), t.name("K"), (3,), 3)
    m = _rows(t.get("world_to_camera"), t.name("world_to_camera"), (4, 3), 4)
    near = _num(t.get("near"), t.name("near")) if t.has("near") else 0.01
    far = _num(t.get("far"), t.name("far")) if t.has("far") else 100.0
    for key, check in (("K", lambda: opencv.check_intrinsics(k)),
                       ("world_to_camera", lambda: opencv.check_world_to_camera(m))):
        try:
            check()
        except RasterlabError as e:
            raise Invalid(f"[camera] {e.reason}", t.at(key)) from None
    try:
        fields = opencv.opencv_camera_fields(k, m, image.width, image.height, near, far)
    except RasterlabError as e:
        key = "far" if e.reason.startswith("far") else "near"
        raise Invalid(f"[camera] {e.reason}", t.at(key)) from None
    return Camera(**fields)
