"""Small, generic helpers shared by the tests: scene builders, exact cameras, textures,
image assertions that save the failing images.

The exact camera: an intrinsics camera at eye (0, 0, 1) looking at the origin with
fx = fy = 1, cx = 0, cy = height. A world point (x, y, 0) lands at column x and row
``height - y`` exactly (w = 1), so tests can place vertices at exact pixel positions with
:func:`px` (pixel coordinates, row 0 at the top -> world).
"""

from __future__ import annotations

import dataclasses
import os
import threading
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image as PILImage

from cpu_raster.raster import rasterize, setup_triangles
from cpu_raster.render import draw
from rasterlab import shapes
from rasterlab.diff.image_check import assert_images_close
from rasterlab.enums import Cull
from rasterlab.mesh import Mesh
from rasterlab.prepare import Prepared, prepare_scene
from rasterlab.scene import (
    Camera,
    Image,
    Light,
    RenderSettings,
    Scene,
    SceneObject,
)
from rasterlab.shapes import indexed_mesh

FAILURE_DIR = Path(__file__).resolve().parent.parent / "image-failures"


def exact_camera(width: int, height: int, near: float = 0.1, far: float = 100.0) -> Camera:
    """The intrinsics camera under which world (x, y, 0) is pixel (column x, row H - y)."""
    return Camera(
        eye=(0.0, 0.0, 1.0),
        target=(0.0, 0.0, 0.0),
        up=(0.0, 1.0, 0.0),
        fov=None,
        fx=1.0,
        fy=1.0,
        cx=0.0,
        cy=float(height),
        near=near,
        far=far,
    )


def px(points: Sequence[Sequence[float]], height: int, z: float = 0.0) -> np.ndarray:
    """Pixel positions (column, row from the top), (N, 2) -> world (N, 3) for
    :func:`exact_camera` (valid exactly for z = 0)."""
    p = np.asarray(points, np.float64).reshape(-1, 2)
    return np.c_[p[:, 0], height - p[:, 1], np.full(len(p), z)]


def triangles_mesh(corners: np.ndarray, uvs: np.ndarray | None = None) -> Mesh:
    """A Mesh of independent triangles: corners (F, 3, 3) world positions, optional uvs
    (F, 3, 2). No vn: normals are averaged (= the face normal for unshared corners)."""
    c = np.asarray(corners, np.float64).reshape(-1, 3, 3)
    f = np.arange(3 * len(c), dtype=np.int32).reshape(-1, 3)
    if uvs is None:
        return indexed_mesh(c.reshape(-1, 3), np.zeros((0, 2)), np.zeros((0, 3)), f)
    return indexed_mesh(
        c.reshape(-1, 3), np.asarray(uvs, np.float64).reshape(-1, 2), np.zeros((0, 3)), f, f
    )


def quad_mesh(p00, p10, p11, p01, uv00=(0.0, 0.0), uv11=(1.0, 1.0)) -> Mesh:
    """A quad of two triangles (p00, p10, p11) and (p00, p11, p01): counter-clockwise
    (front) when p00 -> p10 -> p11 -> p01 is counter-clockwise as seen by the camera.
    uv runs from uv00 at p00 to uv11 at p11 (u along p00 -> p10, v along p00 -> p01)."""
    (u0, v0), (u1, v1) = uv00, uv11
    pos = [p00, p10, p11, p01]
    uv = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)]
    f = [[0, 1, 2], [0, 2, 3]]
    return indexed_mesh(pos, uv, np.zeros((0, 3)), f, f)


def make_scene(
    objects: Sequence[Mesh | SceneObject],
    width: int,
    height: int,
    *,
    camera: Camera | None = None,
    light: Light | None = None,
    render: RenderSettings | None = None,
    background: tuple[int, int, int] = (0, 0, 0),
    **object_kw,
) -> Scene:
    """A Scene of in-memory meshes (wrapped in SceneObjects with ``object_kw``) or ready
    SceneObjects; camera defaults to :func:`exact_camera`."""
    objs = tuple(
        o if isinstance(o, SceneObject) else SceneObject(mesh=o, **object_kw) for o in objects
    )
    return Scene(
        image=Image(width, height, background),
        camera=camera if camera is not None else exact_camera(width, height),
        lights=(light if light is not None else Light(),),
        render=render if render is not None else RenderSettings(),
        objects=objs,
    )


def unlit() -> Light:
    """A light that leaves colors as they are on screen-facing (z-normal) or floor (y-normal)
    geometry: light along +x, so I = 0, and ambient 1."""
    return Light(direction=(1.0, 0.0, 0.0), ambient=1.0)


def texture_file(tmp_path: Path, array: np.ndarray, name: str = "tex.png") -> Path:
    """Write (h, w, 3) uint8 RGB as a PNG, row 0 at the top as a person sees it."""
    path = Path(tmp_path) / name
    PILImage.fromarray(np.ascontiguousarray(array, np.uint8), "RGB").save(path)
    return path


def _setup(prep: Prepared, world: np.ndarray):
    """raster.setup_triangles for some world corners of ``prep``."""
    return setup_triangles(world, prep.view_proj, prep.width, prep.height, prep.cull == Cull.BACK)


def visibility(prep: Prepared, nbands: int | None = None):
    """Run the coverage stages alone. Returns ``(owner, depth, n_cut)``: owner (H, W) int
    the index of the ORIGINAL triangle of ``prep`` that won each pixel, -1 for none; depth
    (H, W) float32 window depth; n_cut how many triangles were cut by a clip plane.
    (Each setup row knows its original triangle: ``Setup.tri``.)"""
    setup = _setup(prep, prep.world)
    ids, depth = rasterize(setup, prep.width, prep.height, nbands)
    orig = np.asarray(setup.tri)
    n_cut = int(np.sum(np.asarray(setup.status) == 2))
    owner = np.where(ids >= 0, orig[np.maximum(ids, 0)], -1)
    return owner, depth, n_cut


def subset(prep: Prepared, tris) -> Prepared:
    """``prep`` with only the triangles ``tris`` (indices, in order)."""
    t = np.asarray(tris, np.int64)
    return dataclasses.replace(
        prep,
        world=prep.world[t],
        normals=prep.normals[t],
        face_normals=prep.face_normals[t],
        uvs=prep.uvs[t],
        tangents=prep.tangents[t],
        tri_object=prep.tri_object[t],
        corner_index=None if prep.corner_index is None else prep.corner_index[t],
    )


def coverage_count(prep: Prepared) -> np.ndarray:
    """(H, W) int: how many triangles of ``prep`` cover each pixel, as if each were drawn
    alone (depth never hides one). Triangles are drawn in batches whose window bounding
    boxes (grown by a pixel) do not overlap, so one batch covers a pixel at most once; a
    triangle with a corner at w <= 0 (to be clipped) gets a batch of its own."""
    w, h = prep.width, prep.height
    world = prep.world.astype(np.float64)
    clip = np.concatenate([world, np.ones(world.shape[:2] + (1,))], -1) @ prep.view_proj.T
    cw = clip[..., 3]
    safe = np.all(cw > 0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        sx = (clip[..., 0] / cw + 1.0) * (w / 2.0)
        sy = (1.0 - clip[..., 1] / cw) * (h / 2.0)
    box = np.zeros((len(clip), 4), np.int64)  # x0, x1, y0, y1 (exclusive ends), grown
    if safe.any():
        box[safe, 0] = np.clip(np.floor(sx[safe].min(1)) - 1, 0, w)
        box[safe, 1] = np.clip(np.ceil(sx[safe].max(1)) + 2, 0, w)
        box[safe, 2] = np.clip(np.floor(sy[safe].min(1)) - 1, 0, h)
        box[safe, 3] = np.clip(np.ceil(sy[safe].max(1)) + 2, 0, h)
    batches: list[list[int]] = []
    taken: list[np.ndarray] = []
    for t in range(len(clip)):
        if not safe[t]:
            batches.append([t])
            taken.append(np.ones((h, w), bool))
            continue
        x0, x1, y0, y1 = box[t]
        free = [k for k, mask in enumerate(taken) if not mask[y0:y1, x0:x1].any()]
        if free:
            b = free[0]
        else:
            b = len(batches)
            batches.append([])
            taken.append(np.zeros((h, w), bool))
        batches[b].append(t)
        taken[b][y0:y1, x0:x1] = True
    count = np.zeros((h, w), np.int64)
    for idx in batches:
        count += draw(subset(prep, idx), nbands=1).coverage
    return count


def render_frame(scene: Scene, nbands: int | None = None):
    """draw(prepare_scene(scene))."""
    return draw(prepare_scene(scene), nbands=nbands)


def save_on_failure(ok: bool, name: str, images: dict[str, np.ndarray]) -> None:
    """Save ``images`` (name -> (H, W, 3) uint8 or (H, W) bool/float) under image-failures/
    when ``ok`` is False; returns nothing, the caller asserts."""
    if ok:
        return
    FAILURE_DIR.mkdir(parents=True, exist_ok=True)
    for key, im in images.items():
        a = np.asarray(im)
        if a.dtype == bool:
            a = a.astype(np.uint8) * 255
        elif a.dtype != np.uint8:
            top = float(np.nanmax(np.abs(a))) or 1.0
            a = np.clip(np.abs(a) / top * 255.0, 0, 255).astype(np.uint8)
        if a.ndim == 2:
            a = np.repeat(a[..., None], 3, axis=2)
        PILImage.fromarray(a, "RGB").save(FAILURE_DIR / f"{name}-{key}.png")


def assert_close(
    actual: np.ndarray,
    expected: np.ndarray,
    *,
    max_diff: int,
    max_bad_fraction: float = 0.0,
    name: str | None = None,
):
    """assert_images_close into tests' image-failures/ (actual, expected, heat map)."""
    return assert_images_close(
        actual,
        expected,
        max_diff=max_diff,
        max_bad_fraction=max_bad_fraction,
        out_dir=FAILURE_DIR,
        name=name,
    )


def one_error_line(err: str, *needles: str) -> str:
    """Assert that stderr is exactly one ``rasterlab: error: ...`` line containing every
    needle (and no traceback); return that line."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("rasterlab: error: "), err
    for needle in needles:
        assert needle in lines[0], (needle, err)
    return lines[0]


def quad_over_floor_scene() -> Scene:
    """A floor and, above it, a quad whose front face looks down (away from a light from
    straight above): both faces cast, so it shades the floor."""
    quad = SceneObject(mesh=shapes.grid_plane(1, 1, (1.5, 1.5)), shading="flat",
                       rotate=(90.0, 0.0, 0.0), translate=(0.4, 0.0, -0.3))
    floor = SceneObject(mesh=shapes.grid_plane(2, 2, (6.0, 6.0)), shading="flat",
                        color=(220, 200, 170), rotate=(-90.0, 0.0, 0.0),
                        translate=(0.0, -1.5, 0.0))
    cam = Camera(eye=(0.0, 3.0, 4.2), target=(0.0, -0.7, 0.0), fov=45.0, near=1.0, far=12.0)
    return Scene(Image(160, 120, (0, 0, 0)), cam,
                 (Light(direction=(0.0, -1.0, 0.0), ambient=0.25, shadows=True),),
                 RenderSettings(shadow_map_size=256), (quad, floor))



# The MTL's Ka on the ambient term (docs/contract.md §8: b · ambient, times the object's
# ambient color, the MTL's Ka, else 1): a quad filling the picture, facing the camera, its
# light travelling away from the camera (no diffuse term, no highlight), ambient 0.5,
# color (200, 100, 50), Kd 1, Ka (0.2, 0.4, 0.6). Every pixel is then
# floor(255 · (200, 100, 50) / 255 · 0.5 · (0.2, 0.4, 0.6) + 1/2) = (20, 20, 15);
# without Ka it would be (100, 50, 25).
KA_QUAD_PIXEL = (20, 20, 15)


def ka_quad_scene(folder: Path) -> Scene:
    (folder / "ka.mtl").write_text("newmtl a\nKd 1 1 1\nKa 0.2 0.4 0.6\n")
    (folder / "ka.obj").write_text("mtllib ka.mtl\nv -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\n"
                                   "usemtl a\nf 1 2 3 4\n")
    return Scene(Image(8, 8, (0, 0, 0)), Camera(eye=(0.0, 0.0, 3.0), near=1.0, far=5.0),
                 (Light((0.0, 0.0, 1.0), 0.5),), RenderSettings(),
                 (SceneObject(mesh=folder / "ka.obj", shading="flat", color=(200, 100, 50)),))


def release_later(fd: int, seconds: float) -> threading.Timer:
    """Close ``fd`` (releasing a lock it holds) ``seconds`` from now, in a timer thread."""
    timer = threading.Timer(seconds, os.close, (fd,))
    timer.start()
    return timer
