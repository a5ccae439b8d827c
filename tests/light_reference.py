"""An independent reference for lights and materials (SPEC §8, docs/contract.md §8 and §4),
and the random scenes (hypothesis) both backends are held to it on.

Written from the contract alone: it calls none of the project's shading, raster or shadow
code. From the core it takes only the scene's geometry as both backends get it
(:func:`rasterlab.prepare.prepare_scene`: world corners, unit corner and face normals, uvs,
the camera matrix view_proj and the eye, the light rows' radiance color/255 · intensity).
Everything else is computed here, per pixel, in float64 numpy:

Visibility: a ray from the eye through the pixel center (column i + 0.5, row j + 0.5 from
the top; unprojected through the inverse of view_proj) against every front-facing
triangle (counter-clockwise seen from the eye: n_f · (p - eye) < 0); the nearest hit
gives the pixel's triangle and its world-space barycentrics. World-space barycentrics of
the hit point are exactly the perspective-correct weights (docs/contract.md §4: the
project's default interpolation).

Shading of a pixel with base color b = color/255, ks = specular · (specular-map texel/255,
nearest, v up, repeat), ambient A = Ka · ambient, Ka = 1:

    c = clamp(b · (D + A) + ks · S, 0, 1),   byte = floor(255 c + 0.5)

    Phong:   n = normalize(sum_c w_c n_c), p = sum_c w_c p_c, e = normalize(eye - p);
             D = sum_k s_k L_k a_k(p) max(0, -n·l_k(p)),
             S = sum_k s_k L_k a_k(p) spec_k(n, l_k(p), e)
    flat:    the same with n = the face normal and p = the face center (mean of the
             corners) for everything but the shadow factors, which are taken at the
             pixel's own world point
    Gouraud: at each corner c (unit normal n_c, point p_c, e_c = normalize(eye - p_c)):
             d_kc = a_k(p_c) (-n_c·l_k(p_c)) (signed), h_kc = a_k(p_c) spec_k(n_c, ...);
             at the pixel D = sum_k s_k L_k clamp(sum_c w_c d_kc, 0, 1) and
             S = sum_k s_k L_k sum_c w_c h_kc

with L_k = color_k/255 · intensity_k, a_k = 1 / (c + l d + q d^2) at distance d for a
point light (1 for a directional one), l_k the unit direction the light travels
(point: normalize(p - position)), spec_k = 0 where -n·l_k <= 0, else
max(0, n·h)^Ns with h = normalize(e - l_k) ("blinn") or max(0, r·e)^Ns with
r = l_k - 2 (n·l_k) n ("phong").

Shadows: s_k = 0 when the ray from the pixel's world point toward a shadowing
directional light (direction -l_k) hits any triangle of the scene (either face, its
own triangle left out), else 1. The backends use shadow maps instead (nearest texel,
slope-scaled bias); where the two may legitimately disagree is left out of the
comparison by :func:`compared_pixels`.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from hypothesis import strategies as st
from PIL import Image as PILImage

from rasterlab import shapes
from rasterlab.diff.image_check import assert_images_close
from rasterlab.prepare import LIGHT_RADIANCE, prepare_scene
from rasterlab.scene import Camera, Image, LightSource, RenderSettings, Scene, SceneObject

SIZE = 64  # the pictures are SIZE x SIZE pixels
SHADOW_MAP_SIZE = 512  # texels per side: a texel is about a sixth of a pixel on the floor

# The specular map: 2 x 2 texels, rows as a person sees them (top first), each texel's
# r, g and b different, so that a backend reading one channel for all three is seen.
SPEC_TEXELS = np.array([[(255, 110, 20), (40, 255, 150)],
                        [(190, 30, 255), (120, 230, 60)]], np.uint8)


def specular_map_file() -> Path:
    """SPEC_TEXELS as a PNG in a folder of this process (made once)."""
    path = Path(tempfile.gettempdir()) / f"rasterlab-light-reference-{os.getpid()}" / "ks.png"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        PILImage.fromarray(SPEC_TEXELS, "RGB").save(path)
    return path


# ------------------------------------------------------------------------- the scenes


@dataclass(frozen=True)
class LightSpec:
    """One drawn light: directional (direction) or point (position, attenuation)."""

    point: bool
    vector: tuple[float, float, float]  # direction of travel, or the position
    color: tuple[int, int, int]
    intensity: float
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    shadows: bool = False

    def source(self) -> LightSource:
        if self.point:
            return LightSource(type="point", position=self.vector, color=self.color,
                               intensity=self.intensity, attenuation=self.attenuation)
        return LightSource(direction=self.vector, color=self.color, intensity=self.intensity,
                           shadows=self.shadows)


@dataclass(frozen=True)
class LightScene:
    """A low-poly sphere (radius 1, at the origin) over a floor quad (y = -1.5), lit by
    ``lights`` in their order."""

    lights: tuple[LightSpec, ...]
    sphere_shading: str = "phong"
    floor_shading: str = "phong"
    model: str = "blinn"
    sphere_ks: tuple[float, float, float] = (0.8, 0.8, 0.8)
    floor_ks: tuple[float, float, float] = (0.5, 0.5, 0.5)
    shininess: float = 24.0
    ambient: float = 0.1

    def scene(self) -> Scene:
        ks_map = specular_map_file()
        sphere = SceneObject(mesh=shapes.uv_sphere(8, 16), shading=self.sphere_shading,
                             color=(200, 170, 150), specular=self.sphere_ks,
                             shininess=self.shininess, specular_map=ks_map)
        floor = SceneObject(mesh=shapes.grid_plane(2, 2, (7.0, 7.0), uv_repeat=2.0),
                            shading=self.floor_shading, color=(150, 190, 220),
                            rotate=(-90.0, 0.0, 0.0), translate=(0.0, -1.5, 0.0),
                            specular=self.floor_ks, shininess=self.shininess * 0.5,
                            specular_map=ks_map)
        cam = Camera(eye=(0.4, 2.2, 4.6), target=(0.0, -0.6, 0.0), fov=50.0, near=1.0,
                     far=14.0)
        lights = [k.source() for k in self.lights]
        lights[0] = replace(lights[0], ambient=self.ambient)  # the scene's ambient: their sum
        return Scene(Image(SIZE, SIZE, (0, 0, 0)), cam, tuple(lights),
                     RenderSettings(specular=self.model, shadow_map_size=SHADOW_MAP_SIZE),
                     (sphere, floor))


def _unit(v):
    v = np.asarray(v, np.float64)
    return tuple(float(x) for x in v / np.linalg.norm(v))


@st.composite
def light_specs(draw) -> LightSpec:
    """A directional light from above (y < -0.35: it reaches the floor) or a point light
    above the floor, outside the sphere; any color, intensity 0.3..1 (scaled by the
    scene)."""
    color = tuple(draw(st.integers(0, 255)) for _ in range(3))
    if max(color) < 60:
        color = (color[0], 200, color[2])
    intensity = draw(st.floats(0.3, 1.0))
    if draw(st.booleans()):
        pos = (draw(st.floats(-3.0, 3.0)), draw(st.floats(1.4, 3.5)), draw(st.floats(-2.5, 3.0)))
        att = (draw(st.floats(0.6, 1.5)), draw(st.floats(0.0, 0.3)), draw(st.floats(0.0, 0.1)))
        return LightSpec(True, pos, color, intensity, att)
    d = (draw(st.floats(-1.0, 1.0)), -draw(st.floats(0.35, 1.0)), draw(st.floats(-1.0, 1.0)))
    return LightSpec(False, _unit(d), color, intensity, shadows=draw(st.booleans()))


@st.composite
def light_scenes(draw) -> LightScene:
    """1 to 8 lights of random types, order and colors; at most 4 shadowing (directional)
    ones anywhere in the list; a random highlight model, ks per channel, shininess,
    shading mode per object and ambient term. Intensities are scaled by 1.6 / (number of
    lights) so that the sums do not saturate everywhere."""
    n = draw(st.integers(1, 8))
    lights = [draw(light_specs()) for _ in range(n)]
    shadowing = 0
    for i, k in enumerate(lights):
        keep = k.shadows and shadowing < 4
        shadowing += keep
        lights[i] = dataclasses.replace(k, shadows=keep,
                                        intensity=k.intensity * min(1.0, 1.6 / n))
    modes = st.sampled_from(("flat", "gouraud", "phong"))
    ks = st.tuples(*(st.floats(0.2, 1.0),) * 3)
    return LightScene(tuple(lights), draw(modes), draw(modes),
                      draw(st.sampled_from(("blinn", "phong"))), draw(ks), draw(ks),
                      draw(st.floats(6.0, 48.0)), draw(st.floats(0.0, 0.25)))


# Directed examples (hypothesis @example), each aimed at a bug random scenes might meet
# rarely: the shadowing lights not first, one of them grazing the floor; five lights or
# more of clearly different colors and directions under flat and Phong shading; six and
# eight lights, a shiny Gouraud floor in a shadow, ks without red (each says why below).
SHADOWS_NOT_FIRST = LightScene(
    (LightSpec(False, _unit((0.0, -1.0, 0.05)), (255, 255, 255), 0.45),
     LightSpec(True, (2.0, 2.5, 2.0), (60, 120, 255), 0.5, (1.0, 0.1, 0.02)),
     LightSpec(False, _unit((0.95, -0.3, 0.1)), (255, 160, 60), 0.9, shadows=True),
     LightSpec(False, _unit((-0.5, -0.8, -0.3)), (120, 255, 120), 0.6, shadows=True)),
    sphere_shading="phong", floor_shading="phong", model="blinn")
FIVE_LIGHTS = LightScene(
    (LightSpec(False, _unit((0.3, -1.0, -0.4)), (255, 60, 60), 0.3),
     LightSpec(False, _unit((-0.6, -0.5, 0.2)), (60, 255, 60), 0.3),
     LightSpec(False, _unit((0.2, -0.7, -0.9)), (60, 60, 255), 0.3),
     LightSpec(False, _unit((0.8, -0.6, 0.3)), (255, 255, 40), 0.5),
     LightSpec(True, (-2.0, 2.0, 2.5), (200, 60, 255), 0.6, (1.0, 0.0, 0.05))),
    sphere_shading="flat", floor_shading="phong", model="phong")
GOURAUD_SHADOWS = dataclasses.replace(SHADOWS_NOT_FIRST, sphere_shading="gouraud",
                                      floor_shading="flat", model="phong")
# Six lights, three of them shadowing (lights 1, 4 and 5: maps 0, 1 and 2), the fifth and
# sixth from clearly different sides, so that their shadows on the floor lie apart: a
# light that takes another's shadow factor or map (the sixth the fifth's, light k map k)
# darkens floor the other light reaches.
SIX_LIGHTS = LightScene(
    (LightSpec(False, _unit((0.3, -1.0, -0.4)), (255, 60, 60), 0.2),
     LightSpec(False, _unit((-0.2, -1.0, 0.3)), (60, 255, 60), 0.25, shadows=True),
     LightSpec(True, (2.0, 2.5, 2.0), (60, 60, 255), 0.4, (1.0, 0.1, 0.02)),
     LightSpec(False, _unit((0.2, -0.7, -0.9)), (255, 255, 40), 0.2),
     LightSpec(False, _unit((0.75, -0.6, 0.2)), (255, 160, 60), 0.35, shadows=True),
     LightSpec(False, _unit((-0.7, -0.65, -0.1)), (120, 200, 255), 0.45, shadows=True)),
    sphere_shading="phong", floor_shading="phong", model="blinn")
# A shiny Gouraud floor in the shadow of the sphere: the shadowing light (light 1, map 0)
# travels toward the camera and mirrors into it off the floor's middle vertex, so the
# floor's interpolated highlight is strong where the sphere's shadow falls; a Gouraud
# highlight left unshadowed (or shadowed by light 0's factor) shows there.
GOURAUD_FLOOR = LightScene(
    (LightSpec(False, _unit((0.2, -1.0, -0.3)), (255, 255, 255), 0.3),
     LightSpec(False, _unit((0.0, -0.6, 0.8)), (255, 230, 200), 0.7, shadows=True)),
    sphere_shading="gouraud", floor_shading="gouraud", model="phong",
    floor_ks=(0.9, 0.9, 0.9), shininess=16.0, ambient=0.05)
# ks without red on both objects (Phong sphere, Gouraud floor): a backend that decides
# "no highlights" from ks's red channel alone loses every green and blue highlight.
KS_WITHOUT_RED = dataclasses.replace(SHADOWS_NOT_FIRST, sphere_ks=(0.0, 0.9, 0.7),
                                     floor_ks=(0.0, 0.6, 0.8), floor_shading="gouraud")
# Eight lights (the most, docs/contract.md §8), the last the brightest: a loop that stops
# one light short loses most of the picture's light.
EIGHT_LIGHTS = LightScene(
    tuple(LightSpec(False, _unit((0.3 * k - 1.0, -1.0, 0.2 * k - 0.7)), (90, 90, 90), 0.15)
          for k in range(7))
    + (LightSpec(True, (-1.5, 3.0, 2.5), (255, 200, 120), 0.9, (1.0, 0.05, 0.02)),),
    sphere_shading="phong", floor_shading="flat", model="blinn")
# No highlights (ks 0) and a point light after a directional one, on Phong objects: a Phong
# pixel is lit at its interpolated world point only because of the point light (nothing
# else asks for it), so a backend that looks at the first light alone to decide whether
# any light is a point light lights every pixel from the world's origin.
MATTE_POINT_SECOND = LightScene(
    (LightSpec(False, _unit((0.2, -1.0, -0.3)), (255, 255, 255), 0.3),
     LightSpec(True, (1.5, 1.0, 1.5), (255, 200, 120), 0.9, (1.0, 0.1, 0.02))),
    sphere_shading="phong", floor_shading="phong", model="blinn",
    sphere_ks=(0.0, 0.0, 0.0), floor_ks=(0.0, 0.0, 0.0))
EXAMPLES = (SHADOWS_NOT_FIRST, FIVE_LIGHTS, GOURAUD_SHADOWS, SIX_LIGHTS, GOURAUD_FLOOR,
            KS_WITHOUT_RED, EIGHT_LIGHTS, MATTE_POINT_SECOND)


# -------------------------------------------------------------------------- the reference


@dataclass
class Reference:
    """The reference picture and what the comparison needs.

    color: (H, W, 3) uint8; value: (H, W, 3) float64 c before rounding;
    tri: (H, W) int the pixel's triangle (-1: background); obj: (H, W) its object;
    edge: (H, W) float the pixel center's distance in pixels to its triangle's nearest
    edge on screen; shadow: (H, W, L) the shadow factors s_k; graze: (H, W) the smallest
    |n_f · l_k| of the pixel's face over the shadowing lights (1 without); texel: (H, W)
    the specular-map texel index.
    """

    color: np.ndarray
    value: np.ndarray
    tri: np.ndarray
    obj: np.ndarray
    edge: np.ndarray
    shadow: np.ndarray
    graze: np.ndarray
    texel: np.ndarray


def _ray_hits(orig, dirs, tri, skip=None, cull=False, eps=1e-9):
    """Möller–Trumbore: rays (P, 3) origins and directions against triangles (T, 3, 3).
    Returns (t, index, b1, b2) of the nearest hit with t > eps (t = inf, index -1 where
    none). ``skip`` (P,) a triangle each ray ignores; ``cull``: only triangles whose
    corners wind counter-clockwise seen from the ray's origin."""
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pv = np.cross(dirs[:, None, :], e2[None])  # (P, T, 3)
    det = np.einsum("ptk,tk->pt", pv, e1)
    tv = orig[:, None, :] - v0[None]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        u = np.einsum("ptk,ptk->pt", tv, pv) * inv
        qv = np.cross(tv, e1[None])
        v = np.einsum("ptk,pk->pt", qv, dirs) * inv
        t = np.einsum("ptk,tk->pt", qv, e2) * inv
    ok = (np.abs(det) > 1e-14) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > eps)
    if cull:
        ok &= det > 0
    if skip is not None:
        ok[np.arange(len(orig)), skip] = False
    t = np.where(ok, t, np.inf)
    idx = np.argmin(t, axis=1)
    rows = np.arange(len(orig))
    best = t[rows, idx]
    hit = np.isfinite(best)
    return best, np.where(hit, idx, -1), u[rows, idx], v[rows, idx]


def _spec(model, n, l_dir, e, ns):
    """spec_k per row: n, l, e (P, 3) unit; 0 where -n·l <= 0."""
    nl = np.sum(n * l_dir, axis=-1)
    if model == "phong":
        r = l_dir - 2.0 * nl[..., None] * n
        c = np.sum(r * e, axis=-1)
    else:
        h = e - l_dir
        h = h / np.linalg.norm(h, axis=-1, keepdims=True)
        c = np.sum(n * h, axis=-1)
    return np.where((-nl > 0) & (c > 0), np.maximum(c, 0.0) ** ns, 0.0)


def _unit_rows(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _light_at(k: LightSpec, p):
    """(l, a): the unit direction of travel of light k at points p (P, 3) and its
    attenuation a (P,)."""
    if not k.point:
        return np.broadcast_to(np.asarray(k.vector, np.float64), p.shape), np.ones(len(p))
    d = p - np.asarray(k.vector, np.float64)
    dist = np.linalg.norm(d, axis=-1)
    c, lin, q = k.attenuation
    return d / dist[:, None], 1.0 / (c + lin * dist + q * dist * dist)


def reference(ls: LightScene) -> Reference:
    """The picture of scene ``ls`` by the formulas of the module's docstring."""
    scene = ls.scene()
    prep = prepare_scene(scene)
    w, h = prep.width, prep.height
    world = prep.world.astype(np.float64)
    normals = prep.normals.astype(np.float64)
    face_n = prep.face_normals.astype(np.float64)
    uvs = prep.uvs.astype(np.float64)
    eye = np.asarray(prep.eye, np.float64)
    vp = prep.view_proj.astype(np.float64)
    radiance = prep.lights[:, LIGHT_RADIANCE]  # color / 255 · intensity
    tri_obj = prep.tri_object
    objs = prep.objects

    # primary rays through the pixel centers
    jj, ii = np.mgrid[0:h, 0:w]
    ndc = np.stack([(ii + 0.5) / w * 2.0 - 1.0, 1.0 - (jj + 0.5) / h * 2.0], -1).reshape(-1, 2)
    inv = np.linalg.inv(vp)
    far = np.c_[ndc, np.ones(len(ndc)), np.ones(len(ndc))] @ inv.T
    far = far[:, :3] / far[:, 3:]
    dirs = _unit_rows(far - eye)
    orig = np.broadcast_to(eye, dirs.shape).copy()
    t, idx, b1, b2 = _ray_hits(orig, dirs, world, cull=True)
    hit = idx >= 0
    n_pix = len(idx)
    tri = np.where(hit, idx, 0)
    wts = np.stack([1.0 - b1 - b2, b1, b2], -1)
    p = orig + dirs * np.where(hit, t, 0.0)[:, None]

    # each pixel center's distance to its triangle's edges on screen
    clip = np.c_[world.reshape(-1, 3), np.ones(world.shape[0] * 3)] @ vp.T
    win = np.stack([(clip[:, 0] / clip[:, 3] * 0.5 + 0.5) * w,
                    (0.5 - clip[:, 1] / clip[:, 3] * 0.5) * h], -1).reshape(-1, 3, 2)
    c2 = np.stack([ii + 0.5, jj + 0.5], -1).reshape(-1, 2)
    corners = win[tri]
    edge = np.full(n_pix, np.inf)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        ab = corners[:, b] - corners[:, a]
        ap = c2 - corners[:, a]
        dist = np.abs(ab[:, 0] * ap[:, 1] - ab[:, 1] * ap[:, 0]) / np.linalg.norm(ab, axis=1)
        edge = np.minimum(edge, dist)

    # materials
    k_obj = tri_obj[tri]
    base = np.stack([objs[k].color for k in range(len(objs))]).astype(np.float64)[k_obj]
    ks = np.stack([objs[k].specular for k in range(len(objs))]).astype(np.float64)[k_obj]
    ns = np.array([objs[k].shininess for k in range(len(objs))], np.float64)[k_obj]
    mode = np.array([str(objs[k].shading.name).lower() for k in range(len(objs))])[k_obj]
    uv = np.einsum("pc,pcu->pu", wts, uvs[tri])
    th, tw = SPEC_TEXELS.shape[:2]
    col = np.floor(uv[:, 0] * tw).astype(np.int64) % tw
    row = np.floor(uv[:, 1] * th).astype(np.int64) % th  # from the bottom row
    texel = row * tw + col
    ks = ks * SPEC_TEXELS[::-1][row, col].astype(np.float64) / 255.0
    ambient = ls.ambient

    # shadow factors at the pixel's world point
    shadow = np.ones((n_pix, len(ls.lights)))
    graze = np.ones(n_pix)
    fn = face_n[tri]
    for k, spec in enumerate(ls.lights):
        if not spec.shadows:
            continue
        ldir = np.asarray(spec.vector, np.float64)
        todo = np.flatnonzero(hit)
        origin = p[todo]
        _, blk, _, _ = _ray_hits(origin, np.broadcast_to(-ldir, origin.shape).copy(), world,
                                 skip=tri[todo], eps=1e-7)
        shadow[todo, k] = np.where(blk >= 0, 0.0, 1.0)
        graze = np.minimum(graze, np.abs(fn @ ldir))

    # shading
    value = np.zeros((n_pix, 3))
    for m in ("flat", "gouraud", "phong"):
        sel = np.flatnonzero(hit & (mode == m))
        if len(sel) == 0:
            continue
        s_tri = tri[sel]
        diffuse = np.zeros((len(sel), 3))
        specular = np.zeros((len(sel), 3))
        if m in ("flat", "phong"):
            if m == "flat":
                n = fn[sel]
                q = world[s_tri].mean(axis=1)
            else:
                n = _unit_rows(np.einsum("pc,pck->pk", wts[sel], normals[s_tri]))
                q = p[sel]
            e = _unit_rows(eye - q)
            for k, spec in enumerate(ls.lights):
                l_dir, a = _light_at(spec, q)
                i = np.clip(-np.sum(n * l_dir, axis=1), 0.0, 1.0) * a * shadow[sel, k]
                hk = _spec(ls.model, n, l_dir, e, ns[sel]) * a * shadow[sel, k]
                diffuse += i[:, None] * radiance[k]
                specular += hk[:, None] * radiance[k]
        else:
            for k, spec in enumerate(ls.lights):
                dk = np.zeros(len(sel))
                hk = np.zeros(len(sel))
                for c in range(3):
                    pc = world[s_tri, c]
                    nc = _unit_rows(normals[s_tri, c])
                    ec = _unit_rows(eye - pc)
                    l_dir, a = _light_at(spec, pc)
                    dk += wts[sel, c] * a * -np.sum(nc * l_dir, axis=1)
                    hk += wts[sel, c] * a * _spec(ls.model, nc, l_dir, ec, ns[sel])
                diffuse += (np.clip(dk, 0.0, 1.0) * shadow[sel, k])[:, None] * radiance[k]
                specular += (hk * shadow[sel, k])[:, None] * radiance[k]
        value[sel] = np.clip(base[sel] * (diffuse + ambient) + ks[sel] * specular, 0.0, 1.0)

    bg = np.asarray(scene.image.background, np.float64) / 255.0
    value[~hit] = bg
    color = np.floor(value * 255.0 + 0.5).astype(np.uint8)
    return Reference(color.reshape(h, w, 3), value.reshape(h, w, 3),
                     np.where(hit, idx, -1).reshape(h, w),
                     np.where(hit, k_obj, -1).reshape(h, w), edge.reshape(h, w),
                     shadow.reshape(h, w, -1), graze.reshape(h, w), texel.reshape(h, w))


# -------------------------------------------------------------------------- the comparison

EDGE_PX = 0.05  # see compared_pixels
GRAZE = 0.2  # |n_f · l| below which a shadowing light grazes the face (78 degrees)


def _differs_from_a_neighbour(a: np.ndarray) -> np.ndarray:
    """(H, W) True where any of the 8 neighbours of a pixel holds another value of ``a``
    (H, W) or (H, W, C)."""
    a = a.reshape(a.shape[0], a.shape[1], -1)
    pad = np.pad(a, ((1, 1), (1, 1), (0, 0)), mode="edge")
    out = np.zeros(a.shape[:2], bool)
    h, w = a.shape[:2]
    for dj in (0, 1, 2):
        for di in (0, 1, 2):
            out |= np.any(pad[dj:dj + h, di:di + w] != a, axis=2)
    return out


def compared_pixels(ref: Reference, coverage: np.ndarray) -> np.ndarray:
    """The pixels where reference and backend must agree, (H, W) bool: drawn by both, and

    - the pixel center more than EDGE_PX pixels from its triangle's edges on screen: the
      backends snap corners to 1/256 pixel and decide centers on an edge by the tie rule,
      so nearer ones may belong to the neighbouring triangle (another face normal in flat
      shading, the other object at a silhouette);
    - no neighbour (of 8) with other shadow factors: the shadow maps quantise the shadow's
      edge to texels (nearest lookup, no filtering) and bias it, so a boundary can move by
      up to a texel plus the bias, less than a pixel here; one pixel either side is left out;
    - no neighbour on another specular-map texel: the backends' float32 uv may fall on the
      other side of a texel edge;
    - no shadowing light within GRAZE of the face's plane (|n_f · l| < GRAZE): there the
      map may shadow the face itself (docs/contract.md §8: faces within ~6° of grazing may
      self-shadow, and the texel-sized steps along the terminator do too), where the
      diffuse term is below GRAZE.
    """
    ok = coverage & (ref.tri >= 0) & (ref.edge > EDGE_PX) & (ref.graze >= GRAZE)
    ok &= ~_differs_from_a_neighbour(ref.shadow)
    ok &= ~_differs_from_a_neighbour(ref.texel)
    return ok


# Tolerances, in LSB of the 8-bit channels:
# - MAX_LSB on all but OUTLIERS of the compared pixels: the backends compute in float32
#   (GLSL, and the CPU's float32 attributes) where the reference uses float64; a value
#   within ~1e-6 of a rounding point (k + 0.5) / 255 rounds either way: 1 LSB. float32 uv,
#   normals and positions move a highlight of exponent up to 48 by far less than 1/255 on
#   these 64 x 64 pictures (measured: every compared pixel of every example within 1 LSB on
#   both backends, over 99% of them exact).
# - OUTLIERS: a fraction of the compared pixels allowed above MAX_LSB (0.2%, a handful of
#   pixels; none seen: the masks above take out every place a real difference is allowed).
#   The mutants of tools/mutants.py ("light-ref-*") put 5% to 38% of the pixels 50 to 144
#   LSB off.
MAX_LSB = 1
OUTLIERS = 0.002


def check_against_reference(color: np.ndarray, coverage: np.ndarray, ref: Reference,
                            name: str) -> tuple[int, int, float]:
    """Assert that a backend's picture matches the reference on :func:`compared_pixels`
    within MAX_LSB on all but OUTLIERS of them; on failure save actual, expected and a
    heat map of the compared pixels (the others blacked out in both) through
    rasterlab.diff.compare (into $RASTERLAB_FAILURE_DIR or ./image-failures).
    Returns (compared pixels, pixels above MAX_LSB, largest difference)."""
    ok = compared_pixels(ref, coverage)
    n = int(ok.sum())
    assert n >= 0.4 * coverage.sum(), f"{name}: only {n} of {coverage.sum()} pixels compared"
    diff = np.abs(color.astype(np.int64) - ref.color.astype(np.int64)).max(axis=2)
    bad = int((ok & (diff > MAX_LSB)).sum())
    worst = int(diff[ok].max()) if n else 0
    if bad > OUTLIERS * n:
        a = np.where(ok[..., None], color, 0).astype(np.uint8)
        b = np.where(ok[..., None], ref.color, 0).astype(np.uint8)
        assert_images_close(a, b, max_diff=MAX_LSB, max_bad_fraction=0.0, name=name)
    assert bad <= OUTLIERS * n, f"{name}: {bad} of {n} pixels > {MAX_LSB} LSB (max {worst})"
    return n, bad, worst
