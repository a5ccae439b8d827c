"""The checks of a :class:`~rasterlab.scene.Camera` made in code (docs/contract.md §11), the
same ones the scene file's reader makes: finite values, a fov or the intrinsics, eye !=
target, an up not parallel to the view, far > near, a size within the image limits."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.scene.model import Camera
from rasterlab.scene.values import Invalid, check_camera_fields, check_size


def check_cameras(cameras: Sequence[Camera], name: str = "cameras") -> tuple[Camera, ...]:
    """``cameras`` as a tuple of valid :class:`~rasterlab.scene.Camera`: a sequence (not
    a single camera), each one as :func:`check_camera` checks it. A bad one is a
    RasterlabError naming it (``cameras[3]: ...``)."""
    if isinstance(cameras, Camera) or not isinstance(cameras, Sequence) \
            or isinstance(cameras, (str, bytes)):
        raise RasterlabError(f"{name} must be a sequence of Camera, got "
                             f"{type(cameras).__name__}")
    out = tuple(cameras)
    for k, cam in enumerate(out):
        check_camera(cam, f"{name}[{k}]")
    return out


def check_camera(cam: Camera, where: str) -> None:
    """One camera of the Python API, as the scene file's reader checks one: its single
    values (:func:`_check_lens`), a fov or the intrinsics, eye != target, an up not
    parallel to the view, far > near, a size within the image limits. Errors start with
    ``where`` ("Scene camera", "cameras[2]")."""
    if not isinstance(cam, Camera):
        raise RasterlabError(f"{where} must be a Camera, got {type(cam).__name__}")
    if cam.fov is None and None in (cam.fx, cam.fy, cam.cx, cam.cy):
        raise RasterlabError(f"{where} has neither a fov nor the intrinsics fx, fy, cx, cy")
    _check_lens(cam, where)
    try:
        check_camera_fields(cam, where)
        if cam.size is not None:
            check_size(int(cam.size[0]), int(cam.size[1]), f"{where} size")
    except Invalid as e:
        raise RasterlabError(str(e)) from None


def _finite(value: object, name: str, n: int | None = None) -> None:
    """``value`` is n finite real numbers (n None: one), else a RasterlabError."""
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    shape = () if n is None else (n,)
    if a is None or a.shape != shape or not np.all(np.isfinite(a)) \
            or isinstance(value, (str, bytes, bool)):
        what = "a finite number" if n is None else f"{n} finite numbers"
        raise RasterlabError(f"{name} must be {what}, got {value!r}")


def _check_lens(cam: Camera, where: str) -> None:
    """The single values of a camera, as the scene file's reader checks them: eye,
    target and up three finite numbers; 0 < fov < 180 degrees, or fx, fy > 0 and cx, cy,
    skew finite; near > 0 and far finite."""
    for key in ("eye", "target", "up"):
        _finite(getattr(cam, key), f"{where} {key}", 3)
    if cam.fov is not None:
        _finite(cam.fov, f"{where} fov")
        if not 0.0 < float(cam.fov) < 180.0:
            raise RasterlabError(f"{where} fov must be between 0 and 180 degrees, "
                                 f"got {cam.fov!r}")
    else:
        for key in ("fx", "fy", "cx", "cy", "skew"):
            _finite(getattr(cam, key), f"{where} {key}")
        if not (cam.fx > 0.0 and cam.fy > 0.0):
            raise RasterlabError(f"{where} fx and fy must be greater than 0, got "
                                 f"{cam.fx!r} and {cam.fy!r}")
    for key in ("near", "far"):
        _finite(getattr(cam, key), f"{where} {key}")
    if not cam.near > 0.0:
        raise RasterlabError(f"{where} near must be greater than 0, got {cam.near!r}")
