"""Generate rasterlab's built-in demo scene: ``assets/demo/``.

Run ``python assets/make_demo.py`` (optionally ``--out DIR``). Everything is procedural and
deterministic (numpy + pillow, one fixed seed), so the same files come out every time.

The scene (docs/contract.md §3, ``demo/demo.toml``):

- ``sphere.obj`` + ``sphere.mtl``: a UV sphere, radius 1, ``f v/vt/vn`` with the ``vt`` indices
  differing from the ``v``/``vn`` ones (the seam and the poles have their own texture
  coordinates). ``map_Kd sphere_albedo.png``: colorful ceramic tiles in hue bands, ivory polar
  caps. ``sphere_normal.png``: the matching tangent-space normal map (OpenGL convention, +y up),
  derived from the tiles' height field, so the grout lines read as grooves with bevelled edges.
- ``plane.obj``: the ground, an 8 x 8 quad grid (128 triangles) with uvs running 0..8, so the
  scene's ``texture = "plane_parquet.png"`` repeats (wrap = repeat); a tileable parquet.
- ``cube.obj``: a unit cube with one ``vn`` per face (24 corners), drawn Gouraud with no
  texture: it looks faceted because its normals are per face.

Conventions (docs/contract.md §4): right-handed, y up, counter-clockwise triangles seen from
outside, texture v up (row 0 of a PNG is v = 1), normal map texel rgb / 255 * 2 - 1 in the
(T, B, N) frame where T points along +u and B along +v. The script checks all of this
before it exits.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
from PIL import Image

if __name__ == "__main__" and __package__ in (None, ""):  # python assets/make_demo.py
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the checkout's core

from rasterlab.io.obj import load_obj  # noqa: E402
from rasterlab.mesh import Mesh, corner_tangents  # noqa: E402 - after the path above
from rasterlab.shapes import indexed_mesh, write_obj  # noqa: E402

try:  # Python 3.11+; on 3.10 the TOML read-back check is skipped
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    tomllib = None

SEED = 20240611
DEFAULT_OUT = Path(__file__).resolve().parent / "demo"

# Sphere mesh: stacks (latitude) x slices (longitude); 2 * slices * (stacks - 1) triangles.
SPHERE_STACKS = 72
SPHERE_SLICES = 144

# Sphere textures (square, although equirectangular: v has twice the angular resolution of u).
SPHERE_TEX = 1024
TILE_BANDS = 16  # latitude bands of 180/16 = 11.25 degrees
TILES_AT_EQUATOR = 32  # 11.25 degrees of longitude: square tiles at the equator
CAP_BANDS = 2  # bands nearest each pole that form a smooth polar cap (|lat| > 67.5 degrees)
GROUT_HALF = 0.008  # half width of a grout line, sphere-radius units
BEVEL = 0.022  # width of a tile's bevelled edge, sphere-radius units
BUMP = 0.012  # height of a tile above the grout, sphere-radius units

# Ground plane.
PLANE_HALF = 4.0
PLANE_CELLS = 8
PLANE_UV_REPEAT = 8.0
PLANE_TEX = 512

SCENE_TOML = """\
# rasterlab demo scene, written by assets/make_demo.py (do not edit by hand: rerun the script).
# A tiled, normal-mapped, shiny sphere (Phong, Blinn highlight), a parquet floor (Phong,
# repeating texture) and a faceted cube (Gouraud with per-face normals), sharing one
# z-buffer, under a white key light that casts shadows and a warm point light.
# Paths are relative to this file.

[image]
width = 800
height = 600
background = [28, 32, 42]          # dark blue-gray

[camera]
eye = [0.7, 2.0, 4.6]
target = [0.3, 0.85, -0.3]
up = [0.0, 1.0, 0.0]
fov = 40.0
near = 0.1
far = 100.0

[[light]]                          # the key light
direction = [0.7, -0.55, -0.35]    # travels right, down, away: comes from the upper left front
ambient = 0.15
shadows = true                     # a shadow map: the sphere and cube shade the floor

[[light]]                          # a warm fill, low on the right
type = "point"
position = [2.6, 1.6, 1.6]
color = [255, 196, 140]
intensity = 0.9
attenuation = [1.0, 0.15, 0.08]

[render]
interpolation = "perspective"
filter = "bilinear"
wrap = "repeat"
cull = "back"
specular = "blinn"

[[object]]                          # texture from sphere.mtl (map_Kd sphere_albedo.png)
mesh = "sphere.obj"
shading = "phong"
normals = "file"
normal_map = "sphere_normal.png"
color = [255, 255, 255]
translate = [0.0, 1.0, 0.0]
rotate = [0.0, 20.0, 15.0]         # spun 20 degrees, axis tilted 15 degrees toward -x
scale = 1.0
specular = 0.55                    # glazed tiles: a highlight (sphere.mtl's Ks is 0)
shininess = 48.0

[[object]]
mesh = "plane.obj"
shading = "phong"
texture = "plane_parquet.png"
color = [255, 255, 255]

[[object]]
mesh = "cube.obj"
shading = "gouraud"
normals = "file"
color = [232, 116, 92]             # coral, no texture
translate = [1.25, 0.4, -1.5]      # on the floor, partly behind the sphere
rotate = [0.0, -25.0, 0.0]
scale = 0.8
specular = 0.2
shininess = 12.0
"""


# --------------------------------------------------------------------------------------------
# small helpers


def smoothstep(edge0: float, edge1: float, x: np.ndarray) -> np.ndarray:
    """GLSL smoothstep: 0 below edge0, 1 above edge1, a cubic Hermite ramp in between."""
    t = np.clip((x - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """HSV (each in 0..1, any shape) to RGB floats 0..1, shape (..., 3)."""
    h = np.mod(h, 1.0) * 6.0
    c = v * s
    x = c * (1.0 - np.abs(np.mod(h, 2.0) - 1.0))
    zero = np.zeros_like(c)
    sector = np.floor(h).astype(int) % 6
    choices = [
        np.stack([c, x, zero], -1),
        np.stack([x, c, zero], -1),
        np.stack([zero, c, x], -1),
        np.stack([zero, x, c], -1),
        np.stack([x, zero, c], -1),
        np.stack([c, zero, x], -1),
    ]
    rgb = np.zeros(h.shape + (3,))
    for k, choice in enumerate(choices):
        rgb = np.where((sector == k)[..., None], choice, rgb)
    return rgb + (v - c)[..., None]


def texel_grid(size: int) -> tuple[np.ndarray, np.ndarray]:
    """Texel-center (u, v) of a size x size texture, each (size, size), row 0 at v bottom."""
    centers = (np.arange(size) + 0.5) / size
    v, u = np.meshgrid(centers, centers, indexing="ij")
    return u, v


def to_uint8(rgb: np.ndarray) -> np.ndarray:
    """Float RGB 0..1 to uint8, rounded."""
    return np.clip(np.rint(rgb * 255.0), 0, 255).astype(np.uint8)


def sphere_point(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit-sphere point at (u, v): u = longitude going east, v = latitude going north.

    u = 0 (the seam) faces -z, u = 0.5 faces +z (the camera's side); v = 0 south pole, 1 north.
    East at longitude lam is d/dlam (cos lam, 0, -sin lam): counter-clockwise seen from +y.
    """
    lat = math.pi * (np.asarray(v) - 0.5)
    lam = 2.0 * math.pi * np.asarray(u) + 0.5 * math.pi
    return np.stack([np.cos(lat) * np.cos(lam), np.sin(lat), -np.cos(lat) * np.sin(lam)], -1)


# --------------------------------------------------------------------------------------------
# meshes


def make_sphere(stacks: int, slices: int) -> Mesh:
    """UV sphere of radius 1: shared positions/normals, seam and pole corners own their uvs.

    Positions: south pole, (stacks - 1) rings of ``slices``, north pole. Uvs: the rings with
    u = 0 and u = 1 both present (the seam), plus one pole uv per slice at the slice's middle.
    Quads (ring i, slice j) split as (a, b, c), (a, c, d) with a, b, c, d counter-clockwise in
    (u, v), which is counter-clockwise seen from outside because (east, north, out) is a
    right-handed frame.
    """
    ring_v = np.arange(1, stacks) / stacks
    ring_u = np.arange(slices) / slices
    vv, uu = np.meshgrid(ring_v, ring_u, indexing="ij")
    rings = sphere_point(uu, vv).reshape(-1, 3)
    positions = np.vstack([[0.0, -1.0, 0.0], rings, [0.0, 1.0, 0.0]])
    north = len(positions) - 1

    uv_u = np.arange(slices + 1) / slices
    vv, uu = np.meshgrid(ring_v, uv_u, indexing="ij")
    pole_u = (np.arange(slices) + 0.5) / slices
    uvs = np.vstack(
        [
            np.stack([uu, vv], -1).reshape(-1, 2),
            np.stack([pole_u, np.zeros(slices)], -1),
            np.stack([pole_u, np.ones(slices)], -1),
        ]
    )
    south_uv0 = (stacks - 1) * (slices + 1)
    north_uv0 = south_uv0 + slices

    def pos(i: int, j: int) -> int:
        """Position index of ring i (1..stacks-1, from the south), slice j (wraps)."""
        if i == 0:
            return 0
        if i == stacks:
            return north
        return 1 + (i - 1) * slices + (j % slices)

    def tex(i: int, j: int) -> int:
        """Uv index of ring i (1..stacks-1), seam column j (0..slices)."""
        return (i - 1) * (slices + 1) + j

    faces = []
    for j in range(slices):
        # south cap: pole, then ring 1 going east
        faces.append([(0, south_uv0 + j), (pos(1, j + 1), tex(1, j + 1)), (pos(1, j), tex(1, j))])
        for i in range(1, stacks - 1):
            a = (pos(i, j), tex(i, j))
            b = (pos(i, j + 1), tex(i, j + 1))
            c = (pos(i + 1, j + 1), tex(i + 1, j + 1))
            d = (pos(i + 1, j), tex(i + 1, j))
            faces.append([a, b, c])
            faces.append([a, c, d])
        i = stacks - 1
        top = (north, north_uv0 + j)
        faces.append([(pos(i, j), tex(i, j)), (pos(i, j + 1), tex(i, j + 1)), top])
    return _corners_mesh(positions, uvs, positions.copy(), faces, normal_is_position=True)


def make_plane(half: float, cells: int, uv_repeat: float) -> Mesh:
    """The ground: y = 0, x and z in [-half, half], a cells x cells grid, one normal +y.

    u runs along +x and v along -z (away from a camera on the +z side), both 0..uv_repeat, so
    (T, B, N) = (+x, -z, +y) is right-handed like the sphere's.
    """
    n = cells + 1
    t = np.linspace(0.0, 1.0, n)
    tv, tu = np.meshgrid(t, t, indexing="ij")  # row = v (toward -z), column = u (toward +x)
    x = -half + 2.0 * half * tu
    z = half - 2.0 * half * tv
    positions = np.stack([x, np.zeros_like(x), z], -1).reshape(-1, 3)
    uvs = np.stack([tu, tv], -1).reshape(-1, 2) * uv_repeat
    normals = np.array([[0.0, 1.0, 0.0]])
    faces = []
    for r in range(cells):
        for c in range(cells):
            a, b = r * n + c, r * n + c + 1
            d, e = (r + 1) * n + c, (r + 1) * n + c + 1
            for tri in ((a, b, e), (a, e, d)):
                faces.append([(k, k, 0) for k in tri])
    return _corners_mesh(positions, uvs, normals, faces)


def make_cube() -> Mesh:
    """Unit cube centered at the origin (edge 1): 8 positions, 6 face normals, 4 uvs.

    Each face is two triangles counter-clockwise seen from outside; its uvs run 0..1 with u
    along the face's first in-plane axis so that (T, B, N) is right-handed on every face.
    """
    positions = np.array(
        [[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)], dtype=float
    )
    uvs = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    axes = [  # (normal, u axis, v axis) with u x v = normal
        ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
        ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
        ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
        ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
        ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
        ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
    ]
    normals = np.array([a[0] for a in axes], dtype=float)
    faces = []
    for k, (nrm, ax_u, ax_v) in enumerate(axes):
        nrm, ax_u, ax_v = (np.array(a, dtype=float) for a in (nrm, ax_u, ax_v))
        corners = []
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):  # uv (0,0) (1,0) (1,1) (0,1)
            p = 0.5 * (nrm + su * ax_u + sv * ax_v)
            corners.append(int(np.flatnonzero(np.all(np.isclose(positions, p), axis=1))[0]))
        quad = [(corners[m], m, k) for m in range(4)]
        faces.append([quad[0], quad[1], quad[2]])
        faces.append([quad[0], quad[2], quad[3]])
    return _corners_mesh(positions, uvs, normals, faces)


def _corners_mesh(positions, uvs, normals, faces, normal_is_position: bool = False) -> Mesh:
    """The core's Mesh of corner tuples ``faces`` (F, 3) of (position, uv, normal) index,
    0-based (or (position, uv) with ``normal_is_position``)."""
    f = np.array(faces, dtype=np.int64)
    nrm = f[:, :, 0] if normal_is_position else f[:, :, 2]
    return indexed_mesh(positions, uvs, normals, f[:, :, 0], f[:, :, 1], nrm)


# --------------------------------------------------------------------------------------------
# textures (arrays with row 0 at v = 0, the bottom; flipped when written as PNG)


def sphere_tiles(size: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """The sphere's albedo (size, size, 3) floats 0..1 and height field (size, size) in
    sphere-radius units, both v-up, from tile distances measured on the surface.

    Bands of latitude hold round(32 cos(lat)) tiles each, alternate bands offset by half a tile
    (a brick bond); the bands nearest the poles are smooth ivory caps with painted rings.
    """
    rng = np.random.default_rng(seed)
    jitter = rng.uniform(-1.0, 1.0, size=(TILE_BANDS, 2 * TILES_AT_EQUATOR, 3))

    u, v = texel_grid(size)
    lat = math.pi * (v - 0.5)
    band_h = math.pi / TILE_BANDS
    band = np.clip(np.floor((lat + 0.5 * math.pi) / band_h).astype(int), 0, TILE_BANDS - 1)
    band_lo = -0.5 * math.pi + band * band_h
    band_mid = band_lo + 0.5 * band_h
    count = np.maximum(6, np.rint(TILES_AT_EQUATOR * np.cos(band_mid))).astype(int)
    t = u * count + 0.5 * (band % 2)
    tile = np.floor(t).astype(int) % count
    fu = t - np.floor(t)
    width = 2.0 * math.pi * np.cos(lat) / count  # tile width on the surface at this latitude
    dist = np.minimum.reduce(
        [fu * width, (1.0 - fu) * width, lat - band_lo, band_lo + band_h - lat]
    )
    cap_edge = 0.5 * math.pi - CAP_BANDS * band_h
    in_cap = np.abs(lat) > cap_edge
    dist = np.where(in_cap, np.abs(lat) - cap_edge, dist)

    texel = math.pi / size  # angular texel height; AA ramps over about one texel
    height = BUMP * smoothstep(GROUT_HALF, GROUT_HALF + BEVEL, dist)
    tile_mask = smoothstep(GROUT_HALF - 0.5 * texel, GROUT_HALF + 0.5 * texel, dist)

    j = jitter[band, tile]
    tiled_band = np.clip(band - CAP_BANDS, 0, TILE_BANDS - 2 * CAP_BANDS - 1)
    hue = 0.60 - 0.085 * tiled_band + 0.02 * j[..., 0] + 0.015 * np.sin(2.0 * math.pi * u)
    sat = 0.62 + 0.10 * j[..., 1]
    val = 0.74 + 0.07 * j[..., 2]
    val = val * (0.93 + 0.07 * smoothstep(GROUT_HALF, GROUT_HALF + 2.5 * BEVEL, dist))
    tiles_rgb = hsv_to_rgb(hue, sat, val)

    ivory = np.array([0.86, 0.82, 0.72])
    ring_lat = np.abs(np.abs(lat) - math.radians(78.0))
    ring = smoothstep(0.012 + texel, 0.012, ring_lat)
    ring_rgb = np.array([0.16, 0.27, 0.52])
    cap_rgb = ivory * (1.0 - ring[..., None]) + ring_rgb * ring[..., None]
    tiles_rgb = np.where(in_cap[..., None], cap_rgb, tiles_rgb)

    grout = np.array([0.50, 0.48, 0.45])
    albedo = grout + (tiles_rgb - grout) * tile_mask[..., None]
    return albedo, height


def normal_map_from_height(height: np.ndarray) -> np.ndarray:
    """Tangent-space normals (size, size, 3), v-up, of a sphere height field (radius units).

    Gradients are per surface length: dx = 2 pi cos(lat) du along T (east), dy = pi dv along B
    (north). n = normalize(-dh/dx, -dh/dy, 1), OpenGL convention (+y = +v = up).
    """
    size_v, size_u = height.shape
    dh_du = (np.roll(height, -1, axis=1) - np.roll(height, 1, axis=1)) * (size_u / 2.0)
    dh_dv = np.gradient(height, 1.0 / size_v, axis=0)
    v = (np.arange(size_v) + 0.5) / size_v
    cos_lat = np.maximum(np.cos(math.pi * (v - 0.5)), 1e-3)[:, None]
    dh_dx = dh_du / (2.0 * math.pi * cos_lat)
    dh_dy = dh_dv / math.pi
    n = np.stack([-dh_dx, -dh_dy, np.ones_like(height)], -1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def encode_normals(n: np.ndarray) -> np.ndarray:
    """Unit normals to uint8 rgb = round((n * 0.5 + 0.5) * 255)."""
    return to_uint8(n * 0.5 + 0.5)


def parquet(size: int, seed: int) -> np.ndarray:
    """A tileable parquet (size, size, 3) floats 0..1, v-up: one texture repeat is 2 x 2
    squares of 4 planks, the grain turning 90 degrees from square to square (a checkerboard).
    Every periodic term has an integer frequency per repeat, so wrap = repeat is seamless."""
    rng = np.random.default_rng(seed + 1)
    planks_per_square = 4
    tint = rng.uniform(-1.0, 1.0, size=(2, 2, planks_per_square))
    phase = rng.uniform(0.0, 2.0 * math.pi, size=(2, 2, planks_per_square, 5))
    freq = rng.integers(4, 8, size=(2, 2, planks_per_square))
    u, v = texel_grid(size)
    su, sv = np.floor(u * 2).astype(int), np.floor(v * 2).astype(int)
    lu, lv = u * 2 - su, v * 2 - sv  # 0..1 inside a square
    along_u = (su + sv) % 2 == 0
    across = np.where(along_u, lv, lu) * planks_per_square  # planks side by side
    length = np.where(along_u, lu, lv)  # 0..1 along a plank
    plank = np.minimum(np.floor(across).astype(int), planks_per_square - 1)
    t = across - plank  # 0..1 across one plank
    ph = phase[sv, su, plank]
    k = freq[sv, su, plank]
    # the grain: growth rings cut along the plank, bent by a smooth periodic wobble
    wobble = sum(
        amp * np.sin(2.0 * math.pi * f * length + ph[..., m])
        for m, (f, amp) in enumerate(((1, 0.050), (2, 0.025), (5, 0.008)))
    )
    warp = t + wobble + 0.03 * np.sin(2.0 * math.pi * 2.0 * t + ph[..., 3])
    rings = 0.5 + 0.5 * np.sin(2.0 * math.pi * k * warp + ph[..., 4])
    fibers = 0.5 + 0.5 * np.sin(2.0 * math.pi * (31.0 * warp + 0.5 * rings))
    light = np.array([0.78, 0.58, 0.37])
    dark = np.array([0.52, 0.33, 0.18])
    mix = (0.6 * rings**4 + 0.12 * fibers)[..., None]
    wood = light + (dark - light) * mix
    square_tone = np.where(along_u, 1.0, 0.86)[..., None]
    wood = wood * square_tone * (1.0 + 0.06 * tint[sv, su, plank])[..., None]
    px = 1.0 / size
    edge = np.minimum.reduce(
        [
            np.minimum(t, 1.0 - t) / planks_per_square / 2.0,
            np.minimum(lu, 1 - lu) / 2.0,
            np.minimum(lv, 1 - lv) / 2.0,
            np.minimum(length, 1 - length) / 2.0,
        ]
    )
    gap = smoothstep(0.6 * px, 1.6 * px, edge)[..., None]
    gap_rgb = np.array([0.20, 0.12, 0.07])
    return gap_rgb + (wood - gap_rgb) * gap


# --------------------------------------------------------------------------------------------
# writing


def write_png(path: Path, rgb: np.ndarray) -> None:
    """Write a v-up float (0..1) or uint8 RGB array as an 8-bit PNG, row 0 = top = v = 1."""
    data = rgb if rgb.dtype == np.uint8 else to_uint8(rgb)
    Image.fromarray(np.ascontiguousarray(data[::-1]), "RGB").save(path, optimize=True)


def write_demo_obj(path: Path, mesh: Mesh, header: str, mtl: tuple[str, str] | None = None
                   ) -> None:
    """The core's OBJ writer with six decimals, a header with the counts and an optional
    (mtllib, usemtl); numbers that would print as -0.000000 are written as 0.000000."""
    counts = (f"{len(mesh.positions)} v, {len(mesh.uvs)} vt, {len(mesh.normals)} vn, "
              f"{len(mesh.face_pos)} triangles, counter-clockwise seen from outside")

    def unsigned(a: np.ndarray) -> np.ndarray:
        return np.where(np.abs(a) < 5e-7, 0.0, a)

    clean = replace(mesh, positions=unsigned(mesh.positions), uvs=unsigned(mesh.uvs),
                    normals=unsigned(mesh.normals))
    write_obj(path, clean, "%.6f", header=f"{header}\n{counts}", mtl=mtl)


def write_mtl(path: Path, name: str, texture: str) -> None:
    """A one-material MTL: white Kd, no specular, ``map_Kd`` relative to the MTL file."""
    path.write_text(
        "# written by assets/make_demo.py\n"
        f"newmtl {name}\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {texture}\n",
        encoding="ascii",
    )


# --------------------------------------------------------------------------------------------
# checks (raise AssertionError with a reason)


def check_mesh(name: str, mesh: Mesh, uv_range: tuple[float, float]) -> None:
    """Indices in range, unit normals, no degenerate triangles, counter-clockwise winding (the
    face normal agrees with the corners' normals), uvs inside ``uv_range``."""
    streams = ((mesh.face_pos, mesh.positions), (mesh.face_uv, mesh.uvs),
               (mesh.face_nrm, mesh.normals))
    for index, arr in streams:
        assert index.min() >= 0 and index.max() < len(arr), f"{name}: index range"
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5), f"{name}: |vn|"
    p = mesh.positions[mesh.face_pos]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    assert area.min() > 1e-7, f"{name}: degenerate triangle, area {area.min():.3g}"
    corner_n = mesh.normals[mesh.face_nrm].sum(axis=1)
    agree = np.einsum("ij,ij->i", cross, corner_n) / (2 * area * np.linalg.norm(corner_n, axis=1))
    assert agree.min() > 0.5, f"{name}: {np.sum(agree <= 0.5)} triangles not CCW from outside"
    lo, hi = uv_range
    assert mesh.uvs.min() >= lo - 1e-9 and mesh.uvs.max() <= hi + 1e-9, f"{name}: uv range"


def check_sphere_tangent_space(mesh: Mesh) -> None:
    """u increases eastward, v northward, uv winding positive, and (T, B, N) right-handed."""
    t = mesh.uvs[mesh.face_uv]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    assert np.all(d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1] > 0), "uv triangles not CCW"
    # the core's tangents (as prepare makes them for a normal map): per corner, averaged
    # over the corners that share a (position, uv) pair, with the handedness w
    corners = mesh.positions[mesh.face_pos]
    keys = mesh.face_pos.astype(np.int64) * (len(mesh.uvs) + 1) + mesh.face_uv
    normals = mesh.normals[mesh.face_nrm]
    tw = corner_tangents(corners, t, keys, normals)
    tan = tw[..., :3].mean(axis=1)
    bit = (np.cross(normals, tw[..., :3]) * tw[..., 3:]).mean(axis=1)
    c = corners.mean(axis=1)
    east = np.cross([0.0, 1.0, 0.0], c)  # y x r: counter-clockwise seen from +y
    east /= np.linalg.norm(east, axis=1, keepdims=True)
    north = np.cross(c, east)
    north /= np.linalg.norm(north, axis=1, keepdims=True)
    tan_n = tan / np.linalg.norm(tan, axis=1, keepdims=True)
    bit_n = bit / np.linalg.norm(bit, axis=1, keepdims=True)
    body = np.abs(c[:, 1]) < 0.99  # away from the pole fans
    assert np.all(np.einsum("ij,ij->i", tan_n, east)[body] > 0.99), "u is not eastward"
    assert np.all(np.einsum("ij,ij->i", bit_n, north)[body] > 0.9), "v is not northward"
    handed = np.einsum("ij,ij->i", np.cross(tan, bit), c)
    assert np.all(handed > 0), "(T, B, N) is not right-handed"
    front = mesh.uvs[np.argmax(np.einsum("ij,j->i", sphere_point(*mesh.uvs.T), [0, 0, 1.0]))]
    assert abs(front[0] - 0.5) < 0.01, "u = 0.5 should face +z"


def check_normal_map(path: Path) -> dict[str, float]:
    """Read the PNG back: decoded normals are unit (to 8-bit precision) with z > 0, and the
    bevels at an equator tile lean the right way in the file's own rows: the north bevel
    (toward row 0, v up) has +y (green > 128), the east bevel (+u) has +x (red > 128)."""
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(np.float64)
    n = rgb / 255.0 * 2.0 - 1.0
    length = np.linalg.norm(n, axis=-1)
    assert np.abs(length - 1.0).max() < 0.02, f"{path.name}: |n| off by {length.max() - 1:.3f}"
    assert n[..., 2].min() > 0.2, f"{path.name}: normal with z <= 0.2"
    size = rgb.shape[0]
    # the tile whose centre is nearest to the sphere's front: band 8 (just north of the
    # equator, even: no offset), tile 16 spans u in [0.5, 0.53125]
    band_h = size // TILE_BANDS
    row_mid = size // 2 - band_h // 2  # middle of band 8, counted from the top
    col_mid = int((16.5 / TILES_AT_EQUATOR) * size)
    bevel_rows = int(round((GROUT_HALF + 0.5 * BEVEL) / math.pi * size))
    north_g = rgb[row_mid - band_h // 2 + bevel_rows, col_mid, 1]
    south_g = rgb[row_mid + band_h // 2 - bevel_rows, col_mid, 1]
    assert north_g > 150 and south_g < 105, f"north/south bevel G = {north_g}, {south_g}"
    tile_w = size // TILES_AT_EQUATOR
    bevel_cols = int(round((GROUT_HALF + 0.5 * BEVEL) / (2 * math.pi) * size))
    east_r = rgb[row_mid, col_mid + tile_w // 2 - bevel_cols, 0]
    west_r = rgb[row_mid, col_mid - tile_w // 2 + bevel_cols, 0]
    assert east_r > 150 and west_r < 105, f"east/west bevel R = {east_r}, {west_r}"
    flat = rgb[row_mid, col_mid]
    assert np.all(np.abs(flat - [128, 128, 255]) <= 1), f"tile top {flat} is not flat"
    return {"max_tilt_deg": float(np.degrees(np.arccos(n[..., 2].min() / length.max())))}


def check_scene(path: Path) -> None:
    """The TOML parses and every file it names exists beside it."""
    if tomllib is None:
        return
    scene = tomllib.loads(path.read_text(encoding="utf-8"))
    assert set(scene) == {"image", "camera", "light", "render", "object"}, sorted(scene)
    for obj in scene["object"]:
        for key in ("mesh", "texture", "normal_map"):
            if key in obj:
                assert (path.parent / obj[key]).is_file(), f"{path.name}: missing {obj[key]}"


# --------------------------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """Write the demo scene into --out (default assets/demo/), check it, print a summary."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    args = parser.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)

    sphere = make_sphere(SPHERE_STACKS, SPHERE_SLICES)
    plane = make_plane(PLANE_HALF, PLANE_CELLS, PLANE_UV_REPEAT)
    cube = make_cube()

    write_demo_obj(
        out / "sphere.obj",
        sphere,
        f"UV sphere, radius 1, {SPHERE_STACKS} stacks x {SPHERE_SLICES} slices; "
        "u east (u = 0.5 faces +z), v north\nwritten by assets/make_demo.py",
        mtl=("sphere.mtl", "tiles"),
    )
    write_mtl(out / "sphere.mtl", "tiles", "sphere_albedo.png")
    write_demo_obj(
        out / "plane.obj",
        plane,
        f"ground plane y = 0, {2 * PLANE_HALF:g} x {2 * PLANE_HALF:g}, "
        f"uv 0..{PLANE_UV_REPEAT:g} (u along +x, v along -z)\nwritten by assets/make_demo.py",
    )
    write_demo_obj(
        out / "cube.obj",
        cube,
        "unit cube centered at the origin, one vn per face\nwritten by assets/make_demo.py",
    )

    albedo, height = sphere_tiles(SPHERE_TEX, SEED)
    write_png(out / "sphere_albedo.png", albedo)
    write_png(out / "sphere_normal.png", encode_normals(normal_map_from_height(height)))
    write_png(out / "plane_parquet.png", parquet(PLANE_TEX, SEED))
    (out / "demo.toml").write_text(SCENE_TOML, encoding="utf-8")

    meshes = {"sphere.obj": (0.0, 1.0), "plane.obj": (0.0, PLANE_UV_REPEAT), "cube.obj": (0, 1)}
    counts = {}
    for name, uv_range in meshes.items():
        mesh = load_obj(out / name)
        check_mesh(name, mesh, uv_range)
        counts[name] = len(mesh.face_pos)
    sphere_back = load_obj(out / "sphere.obj")
    check_sphere_tangent_space(sphere_back)
    assert np.allclose(sphere_back.positions, sphere.positions, atol=1e-6)
    nm = check_normal_map(out / "sphere_normal.png")
    check_scene(out / "demo.toml")

    total = 0
    print(f"rasterlab demo scene -> {out}")
    for path in sorted(out.iterdir()):
        size = path.stat().st_size
        total += size
        extra = f"  {counts[path.name]:6d} triangles" if path.name in counts else ""
        print(f"  {path.name:20s} {size / 1024:8.1f} KiB{extra}")
    print(
        f"  total {total / 1024 / 1024:.2f} MiB, {sum(counts.values())} triangles; "
        f"normal map steepest tilt {nm['max_tilt_deg']:.1f} deg; all checks passed"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
