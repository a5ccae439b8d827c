"""The cases of the pipeline's geometry and modes: shading, interpolation, filtering and
wrap modes, clipping and culling structure, analytic references, the shared models."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np

from rasterlab import shapes
from rasterlab.conformance.cases.base import (
    DEFAULT,
    EXACT_COVERAGE,
    NORMAL_MAP_NEAREST,
    Case,
    Reference,
    Skipped,
    Tolerance,
    checker_texture,
    make_scene,
    model_file,
    pixel_camera,
    pixel_rays,
    sphere_hits,
)
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject, load_scene


def mode_cases(tex: Path, nmap: Path) -> list[Case]:
    sphere = shapes.uv_sphere(48, 96)
    # uv 0..3 so that the wrap mode matters; 3 wide so that no vertex leaves the viewport
    # sideways (see the case "affine-offscreen-vertices")
    floor = shapes.grid_plane(4, 4, (3.0, 4.0), uv_repeat=3.0)
    back = shapes.grid_plane(1, 1, (1.2, 1.2), uv_repeat=1.5)  # turned away from the camera
    out = []
    combos = itertools.product(("flat", "gouraud", "phong"), ("perspective", "affine"),
                               ("nearest", "bilinear"), ("repeat", "clamp"), ("back", "none"))
    for shading, interp, filt, wrap, cull in combos:
        objs = [
            SceneObject(mesh=sphere, shading=shading, texture=tex, translate=(-0.5, 0.3, 0.0)),
            SceneObject(mesh=floor, shading=shading, texture=tex, rotate=(-80.0, 0.0, 0.0),
                        translate=(0.0, -0.8, -0.5), color=(255, 230, 200)),
            SceneObject(mesh=back, shading=shading, texture=tex, rotate=(0.0, 200.0, 0.0),
                        translate=(1.0, 0.2, 0.2)),
        ]
        name = f"mode-{shading}-{interp}-{filt}-{wrap}-cull{cull}"
        out.append(Case(
            name, f"{shading} shading, {interp} interpolation, {filt} {wrap} texture, "
            f"cull {cull}: a textured sphere, a receding floor (uv 0..3), a back-facing quad",
            make_scene(objs, render=RenderSettings(interp, filt, wrap, cull)),
        ))
    wide = shapes.grid_plane(1, 1, (4.0, 4.0))
    for interp in ("perspective", "affine"):
        objs = [SceneObject(mesh=wide, shading="flat", texture=tex, rotate=(-80.0, 0.0, 0.0),
                            translate=(0.0, -0.8, -0.5))]
        known = interp == "affine"
        out.append(Case(
            f"{'affine' if known else 'perspective'}-offscreen-vertices",
            f"{interp} texturing of a floor whose near corners lie far outside the viewport "
            "(x_ndc = +-1.8), so that the GPU's clipper cuts it against the side planes",
            make_scene(objs, render=RenderSettings(interpolation=interp, cull="none")),
            Tolerance("llvmpipe (Mesa 22.3) loses noperspective varyings (they read as 0) "
                      "on triangles its clipper cuts against the x/y planes; the CPU follows "
                      "the affine formula (checked against the screen-space reference in "
                      "tests/unit). Allowed: that triangle's share of the image.",
                      max_bad_fraction=0.30) if known else DEFAULT,
        ))
    for filt in ("nearest", "bilinear"):
        objs = [SceneObject(mesh=sphere, shading="phong", texture=tex, normal_map=nmap,
                            rotate=(10.0, 30.0, 0.0))]
        out.append(Case(f"normalmap-{filt}", f"tangent-space normal map, {filt}",
                        make_scene(objs, render=RenderSettings(filter=filt),
                               lights=(Light((0.6, -0.5, -0.6)),), ambient=0.15),
                        NORMAL_MAP_NEAREST if filt == "nearest" else DEFAULT))
    return out


def structure_cases(tex: Path) -> list[Case]:
    sphere = shapes.uv_sphere(32, 64)
    cube = shapes.box(0.9)
    objs = [SceneObject(mesh=cube, shading="flat", rotate=(20.0, 35.0, 0.0),
                        translate=(0.3, 0.0, -0.4), color=(90, 200, 120)),
            SceneObject(mesh=sphere, shading="phong", texture=tex, translate=(-0.3, 0.1, 0.2),
                        scale=(0.8, 0.8, 0.8)),
            SceneObject(mesh=cube, shading="gouraud", scale=(3.0, 0.2, 3.0),
                        translate=(0.0, -0.9, 0.0), color=(180, 180, 220))]
    near_cut = Camera(eye=(0.0, 0.0, 1.6), fov=70.0, near=1.0, far=10.0)
    inside = Camera(eye=(0.0, 0.0, 0.3), target=(0.0, 0.0, -1.0), fov=80.0, near=0.05)
    return [
        Case("objects-shared-zbuffer", "three objects interpenetrating in one z-buffer",
             make_scene(objs)),
        Case("near-plane-cut", "the near plane cuts a textured sphere (clipped in clip "
             "space, not distorted)", make_scene([SceneObject(mesh=sphere, texture=tex)],
                                             camera=near_cut,
                                             render=RenderSettings(cull="none"))),
        Case("camera-inside", "the camera inside a sphere with culling off: every triangle "
             "crosses or nears the near plane or the guard band",
             make_scene([SceneObject(mesh=sphere, texture=tex, scale=(2.0, 2.0, 2.0))],
                    camera=inside, render=RenderSettings(cull="none"))),
    ]


def _lambert_reference(w: int, h: int, cam: Camera, light: np.ndarray) -> Reference:
    """The exact Lambert image of a unit sphere at the origin (ray-sphere normals)."""
    # the hit point of a unit sphere is its normal; the interior is at least two pixels
    # from the silhouette (the tessellated outline differs)
    hit, n, _, _, mask = sphere_hits(w, h, cam)
    inten = np.clip(-(n @ light), 0.0, 1.0)
    img = np.floor(inten * 255.0 + 0.5).astype(np.uint8)
    return Reference(np.repeat(np.where(hit, img, 0)[..., None], 3, axis=2), mask, 1, 0.995,
                     "Phong on a 512x1024-segment sphere: interpolated normals are within "
                     "~1e-5 of the true normal, so the exact image is met to 1 LSB")


def _pixel_scene(base: Scene, pix: np.ndarray, tris: np.ndarray) -> Scene:
    """``base`` with one flat object made of triangles given in pixel coordinates."""
    w, h = base.image.width, base.image.height
    return replace(base, objects=(SceneObject(mesh=shapes.pixel_plane_mesh(pix, tris, w, h),
                                              shading="flat"),))


def analytic_cases(workdir: Path) -> list[Case]:
    out = []
    cam = Camera(eye=(0.0, 0.0, 3.0), fov=45.0, near=1.0, far=5.0)
    light = np.array([-0.3, -0.4, -0.866])
    light /= np.linalg.norm(light)
    sphere = shapes.uv_sphere(512, 1024)
    scene = Scene(Image(256, 256, (0, 0, 0)), cam, (Light(tuple(light)),), RenderSettings(),
                  (SceneObject(mesh=sphere, shading="phong", normals="file"),))
    out.append(Case("analytic-lambert-sphere", "Phong sphere against the exact Lambert "
                    "image from ray-sphere normals", scene,
                    reference=_lambert_reference(256, 256, cam, light)))
    # the tie-forcing tiling: every pixel exactly once, on both backends
    w = h = 64
    pix, tris, classes = shapes.lattice_tiling(w, h, cell=8, seed=3)
    flip = np.random.default_rng(4).random(len(tris)) < 0.5
    tris = np.where(flip[:, None], tris[:, [0, 2, 1]], tris)  # both windings
    base = Scene(Image(w, h, (0, 0, 0)), pixel_camera(w, h), (Light((0.0, 0.0, -1.0)),),
                 RenderSettings(cull="none"), ())
    base = _pixel_scene(base, pix, tris)
    passes = tuple(_pixel_scene(base, pix, tris[classes == k]) for k in np.unique(classes))
    out.append(Case("tie-fan-exactly-once", "a tiling with vertices on the half-pixel "
                    "lattice (every tie case): each pixel covered exactly once, both windings",
                    base, EXACT_COVERAGE, passes=passes))
    # a true fan around a center vertex, rim on the screen border
    step = np.arange(0.0, 64.0, 3.5)
    rim = np.concatenate([np.c_[step, 0 * step], np.c_[0 * step + 64, step],
                          np.c_[64 - step, 0 * step + 64], np.c_[0 * step, 64 - step]])
    fan_pix = np.r_[[[31.5, 32.5]], rim]
    k = np.arange(1, len(fan_pix))
    fan_tris = np.stack([np.zeros_like(k), k, k % (len(fan_pix) - 1) + 1], -1).astype(np.int32)
    fan_scene = _pixel_scene(base, fan_pix, fan_tris)
    # every triangle touches the center: count coverage one triangle at a time
    fan_passes = tuple(_pixel_scene(base, fan_pix, fan_tris[i:i + 1])
                       for i in range(len(fan_tris)))
    out.append(Case("tie-fan-center", "a triangle fan around a center vertex on a pixel "
                    "edge, rim on the screen border: each pixel exactly once", fan_scene,
                    EXACT_COVERAGE, passes=fan_passes))
    # piglit-style: random triangles with vertices on the 1/256 grid
    rng = np.random.default_rng(7)
    n = 300
    pts = rng.integers(-8 * 256, 72 * 256, size=(n * 3, 2)) / 256.0
    tri = np.arange(n * 3, dtype=np.int32).reshape(n, 3)
    objs = tuple(  # several objects so that overlapping triangles get distinct colors
        SceneObject(mesh=shapes.pixel_plane_mesh(pts, tri[c::6], w, h), shading="flat",
                    color=(40 * c + 40, 255 - 30 * c, 120))
        for c in range(6)
    )
    out.append(Case("subpixel-grid-triangles", "300 random triangles with vertices on the "
                    "1/256 sub-pixel grid, both windings, in the style of piglit's "
                    "triangle-rasterization test", replace(base, objects=objs),
                    EXACT_COVERAGE))
    # tilted checker plane under perspective, against ray-plane texture lookup
    tex = checker_texture(workdir / "checker8.png")
    out.append(checker_case(tex))
    return out


def checker_case(tex: Path) -> Case:
    w, h = 256, 192
    cam = Camera(eye=(0.0, 1.0, 2.5), target=(0.0, 0.0, -1.0), fov=50.0, near=0.2, far=20.0)
    plane = shapes.grid_plane(1, 1, (4.0, 8.0), uv_repeat=1.0)
    obj = SceneObject(mesh=plane, shading="flat", texture=tex, rotate=(-90.0, 0.0, 0.0),
                      translate=(0.0, 0.0, -2.0))
    scene = Scene(Image(w, h, (0, 0, 0)), cam, (Light((0.0, -1.0, 0.0)),), RenderSettings(),
                  (obj,))
    from rasterlab.prepare import load_texture

    texels = load_texture(tex)  # row 0 at the bottom
    th, tw = texels.shape[:2]
    eye, d = pixel_rays(cam, w, h)
    t = -eye[1] / np.where(d[..., 1] == 0, -1e-30, d[..., 1])
    p = eye + t[..., None] * d  # on y = 0
    # the plane's (x, y, 0) is rotated to (x, 0, -y) and moved to z - 2: u = (x + 2) / 4,
    # v = (y + 4) / 8 with y = -(z + 2)
    u = (p[..., 0] + 2.0) / 4.0
    v = (2.0 - p[..., 2]) / 8.0
    inside = (t > 0) & (u > 0) & (u < 1) & (v > 0) & (v < 1)
    col = np.clip(np.floor(u * tw), 0, tw - 1).astype(int)
    row = np.clip(np.floor(v * th), 0, th - 1).astype(int)
    img = np.where(inside[..., None], texels[row, col], 0).astype(np.uint8)
    # exact only away from texel edges: the uv of a pixel is exact to ~1e-5
    fu, fv = u * tw - np.floor(u * tw), v * th - np.floor(v * th)
    safe = inside & (np.minimum(fu, 1 - fu) > 0.02) & (np.minimum(fv, 1 - fv) > 0.02)
    ref = Reference(img, safe, 0, 0.999, "nearest sampling of the perspective-correct uv "
                    "from ray-plane intersection, away from texel edges")
    return Case("analytic-checker-plane", "a receding checker plane: perspective-correct "
                "nearest texturing against ray-plane intersection", scene, reference=ref)


def model_cases(skipped: list[Skipped] | None = None) -> list[Case]:
    """The real models of ../shared/models; each one missing goes to ``skipped``."""
    out = []

    def obj_case(name: str, rel: str, description: str, texture: str | None = None,
                 **kw) -> None:
        path = model_file(rel, name, skipped)
        if path is not None:
            s = load_scene(path)
            s = replace(s, image=Image(400, 300, (0, 0, 0)))
            if texture is not None:  # a file beside the model
                kw["texture"] = path.parent / texture
            if kw:
                s = replace(s, objects=tuple(replace(o, **kw) for o in s.objects))
            out.append(Case(name, description, s))

    obj_case("model-spot", "spot/spot.obj", "spot with vn and its MTL texture (bare OBJ "
             "default scene: seen from +z)")
    obj_case("model-spot-quads", "spot/spot_quadrangulated.obj", "spot as quads, averaged "
             "normals, Gouraud", shading="gouraud")
    obj_case("model-spot-ngons", "spot/spot_control_mesh.obj", "spot's control mesh: mixed "
             "n-gons triangulated as fans, flat", shading="flat")
    obj_case("model-bob", "bob/bob_tri.obj", "bob: vn from file, mtllib mid-file")
    obj_case("model-blub-quads", "blub/blub_quadrangulated.obj", "blub as quads, averaged "
             "normals, its 2048x2048 texture", texture="blub_texture.png")
    obj = model_file("african_head/african_head.obj", "model-african-head", skipped)
    if obj is not None:
        head = obj.parent
        cam = Camera(eye=(1.0, 0.5, 3.0), fov=40.0, near=1.0, far=10.0)
        objs = tuple(
            SceneObject(mesh=head / f"{m}.obj", shading="phong", texture=head / f"{m}_diffuse.tga",
                        normal_map=head / f"{m}_nm_tangent.tga")
            for m in ("african_head", "african_head_eye_inner")
        )
        out.append(Case("model-african-head", "african_head and its eyes (two meshes), "
                        "diffuse TGA and tangent-space normal map",
                        make_scene(objs, w=400, h=400, camera=cam,
                               lights=(Light((-0.4, -0.3, -1.0)),)), NORMAL_MAP_NEAREST))
    return out
