"""``rasterlab render SCENE --turntable N`` (docs/contract.md §11): the camera orbits its
target about its up axis in N frames (:func:`rasterlab.views.turntable`), drawn over one
prepared scene (``Backend.render_views``) with a progress bar on stderr, and written as
an animated GIF or as a folder of PNG frames.

Choices made where the contract is silent:

- The orbit is about the camera's target, or, for an OpenCV camera (whose target is one
  unit in front of it), about the center of the scene's bounding box.
- ``-o`` defaults to ``turntable.gif``. A name ending in ``.gif`` is an animated GIF:
  every frame shown :data:`FRAME_MS` ms (25 frames a second), looping forever, one
  256-color palette for the whole animation (median cut and k-means over a sample of the
  frames' pixels; no dithering, so that a still part of the picture does not shimmer). Pillow merges
  identical consecutive frames into one longer frame (the animation looks the same).
- ``-o DIR/`` (a name ending in ``/``, or an existing folder) writes the exact 8-bit RGB
  frames as ``DIR/frame_000.png``, ``frame_001.png``, ...: numbered from 0, zero-padded
  to the digits of N - 1 and at least 3. The folder is made when missing (its parent must
  exist); other files in it are left alone, same-named frames are replaced.
- Any other ``-o`` with ``--turntable`` is a usage error, and so are ``--ids``,
  ``--normals`` and ``--depth`` (a turntable draws color frames only); a scene under the
  course conventions (one camera, the labs' formulas) is an error too (exit 2).
- Every file is written atomically; the frames are written after all were drawn.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from rasterlab.atomic import check_writable_dir, write_atomic
from rasterlab.backend import Backend, prepare_for_drawing
from rasterlab.errors import RasterlabError
from rasterlab.io.maps import save_rgb_png
from rasterlab.prepare import Prepared
from rasterlab.scene import Scene

#: ``-o`` of ``--turntable`` when none is given.
DEFAULT_OUTPUT = "turntable.gif"
#: How long each GIF frame is shown, in milliseconds.
FRAME_MS = 40
#: The label of the progress bar on stderr.
LABEL = "turntable"
_PALETTE_SAMPLE = 1 << 16  # pixels the GIF palette is chosen from, at most (k-means: slow)
_KMEANS = 3  # k-means passes refining the median cut


def is_folder(path: str) -> bool:
    """Whether ``-o path`` names a folder of frames: it ends in ``/`` (or the OS's
    separator) or is an existing directory."""
    return path.endswith(("/", os.sep)) or Path(path).is_dir()


def check_folder(path: str) -> Path:
    """The folder ``path`` for the frames, checked before drawing: an existing writable
    directory, or a missing one whose parent is an existing writable directory (it is made
    by :func:`save_frames`). RasterlabError naming the path otherwise."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise RasterlabError("is a file, not a folder for the turntable's frames", file=path)
    check_writable_dir(folder if folder.is_dir() else folder.parent, path)
    return folder


def frame_names(count: int) -> list[str]:
    """``frame_000.png`` ... for ``count`` frames: zero-padded to the digits of count - 1,
    at least 3."""
    digits = max(3, len(str(max(count - 1, 0))))
    return [f"frame_{k:0{digits}d}.png" for k in range(count)]


def draw_turntable(backend: Backend, scene: Scene, count: int,
                   progress: Callable[[int, int], None] | None = None,
                   prep: Prepared | None = None) -> list[np.ndarray]:
    """The (H, W, 3) uint8 color of each of ``count`` views of ``scene`` orbiting its
    camera (:func:`rasterlab.views.turntable`), drawn by ``backend`` over one prepared
    scene without the maps (``Backend.iter_views``: each Frame's depth and coverage let go
    as soon as it is drawn); ``progress(done, total)`` after each (the CLI's progress bar,
    labelled :data:`LABEL`); ``prep``: ``scene`` already prepared (the CLI's), not again.
    A scene under the course conventions is a RasterlabError."""
    from rasterlab.views import turntable

    if scene.render.conventions == "course":
        raise RasterlabError("--turntable draws scenes under the OpenGL conventions; a "
                             "course scene has one camera (docs/course.md)", file=scene.source)
    colors = []
    if prep is None:
        prep = prepare_for_drawing(scene)[0]
    cameras = turntable(scene.camera, count, center=orbit_center(scene, prep))
    for frame in backend.iter_views(scene, cameras, maps=False, prep=prep):
        colors.append(frame.color)  # only the color is kept (3 bytes a pixel a frame)
        if progress is not None:
            progress(len(colors), count)
    return colors


def orbit_center(scene: Scene, prep: Prepared | None = None
                 ) -> tuple[float, float, float] | None:
    """The point the turntable orbits: None (the camera's target) for a look-at camera;
    for an OpenCV camera (one with a ``size``: its target is one unit in front of it) the
    center of the scene's bounding box, so that the scene stays in view. ``prep``:
    ``scene`` already prepared."""
    if scene.camera.size is None:
        return None
    if prep is None:
        prep = prepare_for_drawing(scene)[0]
    world = prep.world.reshape(-1, 3)
    if len(world) == 0:
        return None
    lo, hi = world.min(axis=0).astype(np.float64), world.max(axis=0).astype(np.float64)
    return tuple(float(x) for x in (lo + hi) / 2.0)


def save_frames(folder: str | os.PathLike, frames: Sequence[np.ndarray]) -> list[Path]:
    """Each (H, W, 3) uint8 frame as an 8-bit RGB PNG ``folder/frame_NNN.png``
    (:func:`frame_names`), atomically; the folder is made when missing. Returns the paths."""
    folder = Path(folder)
    try:
        folder.mkdir(exist_ok=True)
    except OSError as e:
        raise RasterlabError(f"cannot make the folder: {e.strerror or e}", file=folder) from None
    names = frame_names(len(frames))
    return [save_rgb_png(folder / name, frame) for name, frame in zip(names, frames, strict=True)]


def gif_palette(frames: Sequence[np.ndarray]):
    """One 256-color palette image (PIL, mode P) for all ``frames`` ((H, W, 3) uint8):
    median cut, refined by 3 k-means passes, over at most 2**16 of their pixels (every
    s-th row and column of every frame)."""
    from PIL import Image

    h, w = frames[0].shape[:2]
    step = max(1, int(np.sqrt(len(frames) * h * w / _PALETTE_SAMPLE)))
    while step < max(h, w) and \
            len(frames) * (-(-h // step)) * (-(-w // step)) > _PALETTE_SAMPLE:
        step += 1
    sample = np.concatenate([f[::step, ::step].reshape(-1, 3) for f in frames])
    return Image.fromarray(sample.reshape(-1, 1, 3), mode="RGB").quantize(
        256, method=Image.Quantize.MEDIANCUT, kmeans=_KMEANS)


def save_gif(path: str | os.PathLike, frames: Sequence[np.ndarray]) -> Path:
    """``frames`` ((H, W, 3) uint8, at least one) as an animated GIF at ``path``, looping
    forever, :data:`FRAME_MS` ms a frame, one palette (:func:`gif_palette`, no dithering),
    atomically. Returns the path."""
    from PIL import Image

    if not frames:
        raise ValueError("save_gif: no frames")
    palette = gif_palette(frames)
    images = [Image.fromarray(np.ascontiguousarray(f), mode="RGB").quantize(
        palette=palette, dither=Image.Dither.NONE) for f in frames]

    def write(f) -> None:
        images[0].save(f, format="GIF", save_all=True, append_images=images[1:],
                       duration=FRAME_MS, loop=0)

    return write_atomic(path, write, "GIF")
