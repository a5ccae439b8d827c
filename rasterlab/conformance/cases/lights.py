"""The conformance cases of lights, materials and shadows (docs/contract.md §8): exact
ray-traced references for highlights, point lights and a shadow disc, a mirrored model,
and the shading modes with highlights and with shadows. Part of
:func:`rasterlab.conformance.cases.all_cases`, after the cases there."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from rasterlab import shapes
from rasterlab.conformance.cases.base import (
    Case,
    Reference,
    Skipped,
    Tolerance,
    make_scene,
    model_file,
    sphere_hits,
    sphere_rays,
    with_ambient,
)
from rasterlab.paths import assets_dir
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject


def lit_reference_image(hit, p, n, e, lights, ks: float, ns: float, model: str,
                        ambient: float, base=(1.0, 1.0, 1.0)) -> np.ndarray:
    """docs/contract.md §8's color, evaluated exactly (float64) per pixel: (H, W, 3) uint8.

    lights: Light list; p, n, e: (H, W, 3) points, unit normals, unit vectors to the
    eye; base: the base color in 0..1."""
    b = np.asarray(base, np.float64)
    c = np.broadcast_to(b * ambient, p.shape).copy()
    for src in lights:
        radiance = np.asarray(src.color, np.float64) / 255.0 * src.intensity
        if src.type == "point":
            v = p - np.asarray(src.position, np.float64)
            dist = np.linalg.norm(v, axis=-1, keepdims=True)
            l_dir = v / dist
            att = 1.0 / (src.attenuation[0] + src.attenuation[1] * dist
                         + src.attenuation[2] * dist * dist)
        else:
            l_dir = np.broadcast_to(np.asarray(src.direction, np.float64)
                                    / np.linalg.norm(src.direction), p.shape)
            att = np.ones(p.shape[:2] + (1,))
        ndl = -np.sum(n * l_dir, axis=-1, keepdims=True)
        diffuse = np.clip(ndl, 0.0, 1.0)
        if model == "blinn":
            hv = e - l_dir
            hv /= np.maximum(np.linalg.norm(hv, axis=-1, keepdims=True), 1e-300)
            cosine = np.sum(n * hv, axis=-1, keepdims=True)
        else:
            r = l_dir + 2.0 * ndl * n
            cosine = np.sum(r * e, axis=-1, keepdims=True)
        spec = np.where((ndl > 0) & (cosine > 0), np.maximum(cosine, 0.0) ** ns, 0.0)
        c += att * radiance * (b * diffuse + ks * spec)
    img = np.floor(np.clip(c, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    return np.where(hit[..., None], img, 0).astype(np.uint8)


def _lit_sphere_case(name: str, description: str, lights, ks: float, ns: float,
                     model: str, ambient: float) -> Case:
    w = h = 256
    cam = Camera(eye=(0.0, 0.0, 3.0), fov=45.0, near=1.0, far=5.0)
    sphere = shapes.uv_sphere(512, 1024)
    scene = Scene(Image(w, h, (0, 0, 0)), cam, with_ambient(lights, ambient),
                  RenderSettings(specular=model),
                  (SceneObject(mesh=sphere, shading="phong", normals="file",
                               specular=(ks, ks, ks), shininess=ns),))
    hit, p, n, e, interior = sphere_hits(w, h, cam)
    img = lit_reference_image(hit, p, n, e, lights, ks, ns, model, ambient)
    return Case(name, description, scene, reference=Reference(
        img, interior, 2, 0.99,
        "Phong shading of a 512x1024-segment sphere: interpolated normals and positions are "
        "within ~1e-5 of the ray-traced ones; a highlight of exponent Ns multiplies that "
        "error by Ns, so 2 LSB on 99% of the interior pixels (docs/contract.md §8)"))


def _mirror_case() -> Case:
    """A lumpy, textured, asymmetric mesh drawn with scale [-1, 1, 1] against the same
    mesh mirrored in its data (x negated, every face's winding reversed)."""
    import dataclasses

    from cpu_raster.render import render

    base = shapes.uv_sphere(24, 48)
    pos = base.positions.copy()
    pos[:, 0] = pos[:, 0] * 1.2 + 0.35 * pos[:, 1] ** 2 + 0.15 * pos[:, 2]
    lumpy = dataclasses.replace(base, positions=pos)
    flipped = pos * [-1.0, 1.0, 1.0]
    order = [0, 2, 1]
    mirrored_file = dataclasses.replace(
        lumpy, positions=flipped, face_pos=np.ascontiguousarray(lumpy.face_pos[:, order]),
        face_uv=np.ascontiguousarray(lumpy.face_uv[:, order]),
        face_nrm=np.ascontiguousarray(lumpy.face_nrm[:, order]))
    tex = assets_dir() / "demo" / "sphere_albedo.png"

    def scene(mesh, scale):
        obj = SceneObject(mesh=mesh, shading="phong", normals="average", texture=tex,
                          scale=scale, rotate=(0.0, 25.0, 0.0), specular=(0.4, 0.4, 0.4))
        return make_scene([obj])

    reference = render(scene(mirrored_file, (1.0, 1.0, 1.0))).color
    return Case("mirror-scale-x", "a lumpy asymmetric textured mesh with scale [-1, 1, 1] "
                "(negative determinant: front faces swapped) against the mesh mirrored in "
                "its data, drawn by the CPU backend", scene(lumpy, (-1.0, 1.0, 1.0)),
                reference=Reference(
                    reference, np.ones(reference.shape[:2], bool), 2, 0.999,
                    "the mirrored object and the mirrored mesh give the same corner arrays "
                    "(prepare reorders a mirrored object's corners), so the CPU image is "
                    "the same bytes and the GPU's is within DEFAULT's 2 LSB"))


def _sphere_and_floor(shading: str, sphere, floor, tex: Path, at, ks: float) -> list:
    """A textured sphere at ``at`` with highlight ks (Ns 24) and a receding textured floor
    (ks 0.3, Ns 8), both in ``shading``: the scene of the ``specular-*`` and ``shadow-*``
    mode cases."""
    return [
        SceneObject(mesh=sphere, shading=shading, texture=tex, translate=at,
                    specular=(ks, ks, ks), shininess=24.0),
        SceneObject(mesh=floor, shading=shading, texture=tex, rotate=(-80.0, 0.0, 0.0),
                    translate=(0.0, -0.8, -0.5), color=(255, 230, 200),
                    specular=(0.3, 0.3, 0.3), shininess=8.0),
    ]


def _fill_light():
    """The warm point light of the mode cases with lights."""

    return Light(type="point", position=(1.2, 1.0, 1.5), color=(255, 200, 160),
                       attenuation=(1.0, 0.2, 0.1))


def light_cases() -> list[Case]:
    """The cases of docs/contract.md §8: highlights and point lights against ray-traced
    spheres, a mirrored model, and mode cases with highlights."""

    key = Light(direction=(-0.3, -0.4, -0.866))
    out = [
        _lit_sphere_case("analytic-blinn-sphere", "sphere under a directional light, "
                         "Blinn highlight ks 0.5 Ns 32, against the exact ray-traced image",
                         [key], 0.5, 32.0, "blinn", 0.05),
        _lit_sphere_case("analytic-phong-highlight-sphere", "sphere under a directional "
                         "light, Phong (reflection) highlight ks 0.5 Ns 16, against the exact "
                         "ray-traced image", [key], 0.5, 16.0, "phong", 0.05),
        _lit_sphere_case("analytic-point-and-second-light", "sphere under a warm point "
                         "light with attenuation [1, 0.1, 0.05] plus a blue directional "
                         "light, Blinn Ns 24, against the exact ray-traced image",
                         [Light(type="point", position=(1.5, 1.2, 2.0),
                                      color=(255, 220, 180), intensity=1.6,
                                      attenuation=(1.0, 0.1, 0.05)),
                          Light(direction=(0.6, 0.2, -0.5), color=(90, 120, 255),
                                      intensity=0.7)], 0.4, 24.0, "blinn", 0.03),
        _mirror_case(),
    ]
    demo = assets_dir() / "demo"
    tex = demo / "sphere_albedo.png"
    sphere = shapes.uv_sphere(48, 96)
    floor = shapes.grid_plane(4, 4, (3.0, 4.0), uv_repeat=3.0)
    lights = (Light(direction=(-0.4, -0.5, -0.75)), _fill_light())
    for shading, interp, model in itertools.product(("flat", "gouraud", "phong"),
                                                    ("perspective", "affine"),
                                                    ("blinn", "phong")):
        objs = _sphere_and_floor(shading, sphere, floor, tex, (-0.5, 0.3, 0.0), 0.6)
        out.append(Case(
            f"specular-{shading}-{interp}-{model}",
            f"{shading} shading, {interp} interpolation, {model} highlights, a directional "
            "and a point light: a textured sphere and floor",
            make_scene(objs, lights=lights,
                   render=RenderSettings(interpolation=interp, specular=model)),
        ))
    return out


# --------------------------------------------------------------------------------------------
# Shadows (docs/contract.md §8, rasterlab.shadow), appended after the cases above
# --------------------------------------------------------------------------------------------


SHADOWS = Tolerance(
    "DEFAULT's float32 rounding, and on shadow edges: a pixel whose shadow-map coordinates "
    "land within float32 rounding of a texel boundary (or whose depth is within it of the "
    "stored one) can read the neighbouring texel on the GPU; both backends draw the same "
    "maps with the same coverage rules, so off the edges the shadows are the same.",
    max_bad_fraction=0.002,
)

DISC_FLOOR_Y = -1.5  # the floor under the unit sphere of the disc case


def _exact_shadow_disc(w: int, h: int, cam: Camera, ambient: float, floor_half: float,
                       floor_color) -> Reference:
    """The exact image of the shadow-disc case: a unit sphere at the origin lit from
    straight above (Lambert, no occluder), over a floor y = DISC_FLOOR_Y whose points with
    x^2 + z^2 < 1 are in the sphere's shadow (an exact disc of radius 1)."""
    eye, d, on_sphere, _, t_s = sphere_rays(cam, w, h)
    t_f = (DISC_FLOOR_Y - eye[1]) / np.where(d[..., 1] < 0, d[..., 1], -1.0)
    q = eye + t_f[..., None] * d
    on_floor = (d[..., 1] < 0) & (np.abs(q[..., 0]) < floor_half) \
        & (np.abs(q[..., 2]) < floor_half) & ~on_sphere
    n = eye + t_s[..., None] * d  # the unit sphere's point is its normal
    lit = np.clip(n[..., 1], 0.0, 1.0)  # -n.l with l = (0, -1, 0)
    shadowed = q[..., 0] ** 2 + q[..., 2] ** 2 < 1.0
    fc = np.asarray(floor_color, np.float64) / 255.0
    floor = fc * (ambient + np.where(shadowed, 0.0, 1.0))[..., None]
    sphere = (ambient + lit)[..., None] * np.ones(3)
    img = np.where(on_sphere[..., None], sphere, np.where(on_floor[..., None], floor, 0.0))
    img = np.floor(np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    # classes: 0 background, 1 sphere, 2 lit floor, 3 floor in shadow; exact where a pixel's
    # 5 x 5 neighbourhood is one class (two pixels from every edge, the tessellated outline
    # and the shadow map's texels), and off the sphere's band 0 < -n.l < 0.1, where the
    # slope bias is capped (tan > SHADOW_MAX_SLOPE) and self-shadowing may show
    cls = np.where(on_sphere, 1, np.where(on_floor, np.where(shadowed, 3, 2), 0))
    same = np.ones((h, w), bool)
    pad = np.pad(cls, 2, mode="edge")
    for dy in range(5):
        for dx in range(5):
            same &= pad[dy:dy + h, dx:dx + w] == cls
    grazing = on_sphere & (n[..., 1] > 0.0) & (n[..., 1] < 0.1)
    return Reference(img, same & ~grazing & (cls > 0), 2, 0.99,
                     "the floor is flat-shaded under a light along its normal (exact: "
                     "ambient, or ambient + 1 outside the disc); the sphere is Phong on "
                     "256x512 segments, within 1 LSB of Lambert; two pixels from every edge "
                     "and off the grazing band (0 < -n.l < 0.1, where the slope bias is "
                     "capped)")


def shadow_cases(skipped: list[Skipped] | None = None) -> list[Case]:
    """A sphere's shadow on a floor against the exact disc; the shading modes with a
    shadowing light; two shadowing lights; a real model's shadow (added to ``skipped`` when
    the model is missing)."""

    out = []
    w = h = 256
    cam = Camera(eye=(0.0, 3.0, 4.2), target=(0.0, -0.7, 0.0), fov=45.0, near=1.0, far=12.0)
    half, ambient, floor_color = 3.0, 0.25, (220, 200, 170)
    floor = shapes.grid_plane(6, 6, (2 * half, 2 * half))
    objs = (SceneObject(mesh=shapes.uv_sphere(256, 512), shading="phong", normals="file"),
            SceneObject(mesh=floor, shading="flat", color=floor_color, rotate=(-90.0, 0.0, 0.0),
                        translate=(0.0, DISC_FLOOR_Y, 0.0)))
    scene = Scene(Image(w, h, (0, 0, 0)), cam,
                  with_ambient((Light(direction=(0.0, -1.0, 0.0), shadows=True),), ambient),
                  RenderSettings(shadow_map_size=2048), objs)
    out.append(Case("analytic-shadow-disc", "a unit sphere lit from straight above casts "
                    "its shadow on a floor: against the exact disc of radius 1 (ray traced)",
                    scene, SHADOWS,
                    reference=_exact_shadow_disc(w, h, cam, ambient, half, floor_color)))
    demo = assets_dir() / "demo"
    tex = demo / "sphere_albedo.png"
    sphere = shapes.uv_sphere(48, 96)
    ground = shapes.grid_plane(4, 4, (3.0, 4.0), uv_repeat=3.0)
    key = Light(direction=(0.65, -0.7, 0.1), shadows=True)  # shadows to the right
    fill = _fill_light()
    for shading, interp in itertools.product(("flat", "gouraud", "phong"),
                                             ("perspective", "affine")):
        objs = _sphere_and_floor(shading, sphere, ground, tex, (-0.3, 0.1, 0.0), 0.5)
        out.append(Case(
            f"shadow-{shading}-{interp}",
            f"{shading} shading, {interp} interpolation: a textured sphere shadows a floor "
            "under a directional light, with a highlight and an unshadowed point light",
            make_scene(objs, lights=(key, fill),
                   render=RenderSettings(interpolation=interp, shadow_map_size=1024)),
            SHADOWS))
    objs = [SceneObject(mesh=sphere, shading="phong", texture=tex, translate=(0.0, 0.2, 0.0),
                        specular=(0.4, 0.4, 0.4)),
            SceneObject(mesh=shapes.box(0.6), shading="gouraud", color=(120, 200, 160),
                        translate=(0.9, -0.4, 0.4), rotate=(0.0, 30.0, 0.0),
                        specular=(0.5, 0.5, 0.5)),
            SceneObject(mesh=ground, shading="phong", color=(230, 230, 230),
                        rotate=(-90.0, 0.0, 0.0), translate=(0.0, -0.8, -0.3))]
    two = (Light(direction=(-0.5, -0.8, -0.3), color=(255, 230, 200), intensity=0.7,
                       shadows=True),
           Light(direction=(0.6, -0.7, -0.2), color=(160, 190, 255), intensity=0.6,
                       shadows=True), fill)
    out.append(Case("shadow-two-lights", "two shadowing directional lights of different "
                    "colors and a point light: a sphere and a Gouraud box on a floor (two "
                    "overlapping shadows, one of each color)",
                    make_scene(objs, lights=two, render=RenderSettings(shadow_map_size=1024)),
                    SHADOWS))
    spot = model_file("spot/spot_triangulated.obj", "shadow-model-spot", skipped)
    if spot is not None:
        objs = [SceneObject(mesh=spot, shading="phong", rotate=(0.0, 150.0, 0.0)),
                SceneObject(mesh=shapes.grid_plane(2, 2, (4.0, 4.0)), shading="phong",
                            color=(200, 200, 210), rotate=(-90.0, 0.0, 0.0),
                            translate=(0.0, -0.74, 0.0))]
        out.append(Case("shadow-model-spot", "the spot cow (CC0, ../shared/models) casts "
                        "its shadow on a floor under a directional light",
                        make_scene(objs, camera=Camera(eye=(0.4, 1.6, 4.4), fov=40.0,
                                                   target=(0.0, -0.3, 0.0)),
                               lights=(Light(direction=(0.5, -0.8, -0.4), shadows=True),)),
                        SHADOWS))
    return out
