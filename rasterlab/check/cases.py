"""The conformance cases: scenes both backends draw, each with its tolerance and reason.

A :class:`Case` builds a Scene (or several, for coverage counting) and states how close the
two backends must be. Analytic cases also carry an exact reference image that each backend
is held to. ``all_cases(workdir)`` lists them; the runner is :mod:`rasterlab.check.conformance`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from rasterlab import shapes
from rasterlab.check.compare import save_png
from rasterlab.paths import assets_dir, models_dir
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject, load_scene


@dataclass(frozen=True)
class Tolerance:
    """A case passes when, between the CPU and the GPU images, the fraction of pixels whose
    largest channel difference exceeds ``max_diff`` is at most ``max_bad_fraction``, the
    coverage mismatch is at most ``max_coverage_fraction`` of the pixels, and on every pixel
    both drew the two ``Frame.depth`` differ by at most ``max_depth_diff`` view-space units
    (``depth_reason`` says why). Of the maps (docs/contract.md §11): ``Frame.object_id`` is
    the same on every pixel both drew, and the two ``Frame.normal`` differ by more than
    ``max_normal_diff`` (the length of their difference) on at most
    ``max_normal_bad_fraction`` of those pixels (``normal_reason`` says why)."""

    reason: str
    max_diff: int = 2
    max_bad_fraction: float = 0.001
    max_coverage_fraction: float = 0.0001
    max_depth_diff: float = 0.005
    depth_reason: str = (
        "Frame.depth, the distance along the view axis, on the pixels both backends drew, "
        "in view-space units: the CPU takes it from its float64 1/w or window depth, the "
        "GPU from a float32 depth buffer written by llvmpipe's own setup and float32 "
        "interpolation, so a pixel on a steep triangle or next to a depth edge can differ "
        "by its depth gradient times a sub-pixel: at most 0.0024 measured (model-bob, at "
        "distance 2.5), 0.005 allowed; a wrong depth formula is off by far more."
    )
    max_normal_diff: float = 0.01
    max_normal_bad_fraction: float = 0.001
    normal_reason: str = (
        "Frame.normal, made by both from the same corner normals (flat: the same face "
        "normal, bit for bit); the GPU interpolates in float32 from its unsnapped corners, "
        "the CPU in float64 from the 1/256-snapped ones: |difference| at most 0.005 off the "
        "silhouette (about 0.3 degrees; measured on every case), more only on the sliver "
        "triangles of a silhouette, where the barycentrics swing; 0.01 allowed on all but "
        "0.1% of the pixels. A normal-mapped pixel also has llvmpipe's 8-bit bilinear "
        "weights (0.01 at most measured) and, where its uv lands at a texel edge, may read "
        "the neighbouring texel of the map."
    )

    def as_dict(self) -> dict:
        return {"max_diff": self.max_diff, "max_bad_fraction": self.max_bad_fraction,
                "max_coverage_fraction": self.max_coverage_fraction, "reason": self.reason,
                "max_depth_diff": self.max_depth_diff, "depth_reason": self.depth_reason,
                "max_normal_diff": self.max_normal_diff,
                "max_normal_bad_fraction": self.max_normal_bad_fraction,
                "normal_reason": self.normal_reason}


DEFAULT = Tolerance(
    "Same arrays and matrices on both; what differs is float32 rounding in the GPU's "
    "interpolation and 8-bit fixed-point filter weights in llvmpipe's bilinear sampler "
    "(1 LSB), and texel choice where an interpolated uv lands within ~1e-6 of a texel edge."
)
NORMAL_MAP_NEAREST = replace(
    DEFAULT, max_normal_bad_fraction=0.005,
    normal_reason=DEFAULT.normal_reason + " With GL_NEAREST every texel edge of the map is "
    "a jump of the normal (tens of degrees on this map), so a pixel whose uv lands within "
    "float32 rounding of one reads the other texel on the GPU: 0.10% of the pixels of "
    "normalmap-nearest, 0.34% of model-african-head measured; 0.5% allowed.")
EXACT_COVERAGE = Tolerance(
    "Vertices on the 1/256 sub-pixel grid with exact float arithmetic: both backends must "
    "make the same tie decisions (top-left rule) on every pixel.",
    max_coverage_fraction=0.0,
)


@dataclass(frozen=True)
class Reference:
    """An exact expected image that each backend is held to (on ``mask`` pixels)."""

    image: np.ndarray  # (H, W, 3) uint8
    mask: np.ndarray  # (H, W) bool: pixels the reference is exact for
    max_diff: int
    min_fraction: float  # of mask pixels within max_diff
    reason: str


@dataclass(frozen=True)
class Case:
    """name, one-line description, the scene, its tolerance; ``reference`` for analytic
    cases; ``passes`` for coverage-counting cases (scenes whose coverages must sum to
    exactly one per pixel)."""

    name: str
    description: str
    scene: Scene
    tolerance: Tolerance = DEFAULT
    reference: Reference | None = None
    passes: tuple[Scene, ...] = field(default=())


@dataclass(frozen=True)
class Skipped:
    """A case that could not be built here, and why (e.g. a shared model is missing)."""

    name: str
    reason: str


MODELS_HINT = "../shared/models beside the checkout, or RASTERLAB_MODELS"


def model_file(rel: str, case: str, skipped: list[Skipped] | None) -> Path | None:
    """The shared model file ``rel`` (a path below :func:`models_dir`), or None when it is
    not there, after adding ``case`` with the reason to ``skipped`` (if given)."""
    root = models_dir()
    path = None if root is None else root / rel
    if path is not None and path.is_file():
        return path
    if skipped is not None:
        where = f"no models folder ({MODELS_HINT})" if root is None else f"not in {root}"
        skipped.append(Skipped(case, f"needs the shared model {rel}: {where}"))
    return None


def pixel_camera(width: int, height: int) -> Camera:
    """A camera under which the point (x, -y, 0) lands exactly at column x, row y (w = 1):
    intrinsics fx = fy = 1, cx = cy = 0, eye (0, 0, 1). For exact 2D tests."""
    return Camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=None,
                  fx=1.0, fy=1.0, cx=0.0, cy=0.0, near=0.5, far=2.0)


def _scene(objects, w=320, h=240, camera=None, lights=None, ambient=0.1, render=None,
           bg=(20, 24, 32)):
    lights = _ambient(lights or (Light(direction=(-0.4, -0.5, -0.75)),), ambient)
    return Scene(Image(w, h, bg), camera or Camera(eye=(0.0, 0.6, 3.2), fov=45.0), lights,
                 render or RenderSettings(), tuple(objects))


def _ambient(lights, ambient: float) -> tuple[Light, ...]:
    """``lights`` with the scene's ambient term carried by the first one."""
    lights = tuple(lights)
    return (replace(lights[0], ambient=ambient),) + lights[1:]


def checker_texture(path: Path, n: int = 8, size: int = 64) -> Path:
    """An n x n checker PNG (row 0 at the top as stored), red-ish and white, with a blue
    marker in the top-left cell so orientation errors show."""
    cell = size // n
    ij = np.indices((size, size)) // cell
    img = np.where(((ij[0] + ij[1]) % 2 == 0)[..., None], [230, 230, 230], [200, 60, 50])
    img[:cell, :cell] = [40, 80, 220]
    save_png(path, img.astype(np.uint8))
    return path


def _mode_cases(tex: Path, nmap: Path) -> list[Case]:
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
            _scene(objs, render=RenderSettings(interp, filt, wrap, cull)),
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
            _scene(objs, render=RenderSettings(interpolation=interp, cull="none")),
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
                        _scene(objs, render=RenderSettings(filter=filt),
                               lights=(Light((0.6, -0.5, -0.6)),), ambient=0.15),
                        NORMAL_MAP_NEAREST if filt == "nearest" else DEFAULT))
    return out


def _structure_cases(tex: Path) -> list[Case]:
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
             _scene(objs)),
        Case("near-plane-cut", "the near plane cuts a textured sphere (clipped in clip "
             "space, not distorted)", _scene([SceneObject(mesh=sphere, texture=tex)],
                                             camera=near_cut,
                                             render=RenderSettings(cull="none"))),
        Case("camera-inside", "the camera inside a sphere with culling off: every triangle "
             "crosses or nears the near plane or the guard band",
             _scene([SceneObject(mesh=sphere, texture=tex, scale=(2.0, 2.0, 2.0))],
                    camera=inside, render=RenderSettings(cull="none"))),
    ]


def pixel_rays(cam: Camera, w: int, h: int) -> tuple[np.ndarray, np.ndarray]:
    """The eye (3,) and, for every pixel center, a direction (H, W, 3) float64 from the
    eye through it (to the far plane; not unit), for exact reference images."""
    from rasterlab.transform import look_at, projection

    inv = np.linalg.inv(projection(cam, w, h) @ look_at(cam.eye, cam.target, cam.up))
    jj, ii = np.mgrid[0:h, 0:w]
    ones = np.ones((h, w))
    ndc = np.stack([(ii + 0.5) / w * 2 - 1, 1 - (jj + 0.5) / h * 2, ones, ones], -1)
    far = ndc @ inv.T
    eye = np.asarray(cam.eye, np.float64)
    return eye, far[..., :3] / far[..., 3:] - eye


def _sphere_hits(w: int, h: int, cam: Camera):
    """Ray-traced unit sphere at the origin: (hit (H, W) bool, points (H, W, 3), unit
    normals, unit vectors to the eye, interior mask two pixels inside the silhouette)."""
    eye, d = pixel_rays(cam, w, h)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    b = d @ eye
    disc = b * b - (eye @ eye - 1.0)
    hit = disc > 0
    t = -b - np.sqrt(np.where(hit, disc, 0.0))
    p = eye + t[..., None] * d
    n = p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-300)
    e = -d
    return hit, p, n, e, hit & (np.sqrt(np.maximum(disc, 0.0)) > 0.03)


def _lambert_reference(w: int, h: int, cam: Camera, light: np.ndarray) -> Reference:
    """The exact Lambert image of a unit sphere at the origin (ray-sphere normals)."""
    # the hit point of a unit sphere is its normal; the interior is at least two pixels
    # from the silhouette (the tessellated outline differs)
    hit, n, _, _, mask = _sphere_hits(w, h, cam)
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


def _analytic_cases(workdir: Path) -> list[Case]:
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
    out.append(_checker_case(tex))
    return out


def _checker_case(tex: Path) -> Case:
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


def _model_cases(skipped: list[Skipped] | None = None) -> list[Case]:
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
                        _scene(objs, w=400, h=400, camera=cam,
                               lights=(Light((-0.4, -0.3, -1.0)),)), NORMAL_MAP_NEAREST))
    return out


COURSE_FILL = Tolerance(
    "Course mode (docs/contract.md section 7), the same camera-space arrays on both: GL "
    "decides a pixel center exactly on an edge by the top-left rule, after snapping the "
    "corners to 1/256 px, where the labs draw every pixel with all l >= 0 at the exact "
    "positions (inclusive edges, no snapping); the GPU's intensities and z are float32 "
    "where the labs' are float64, so a truncated channel can land 1 lower.")
COURSE_TIES = Tolerance(
    COURSE_FILL.reason + " Here every shared edge passes through sampled pixels: the labs "
    "give each such pixel to the first triangle in file order (both draw it, the second "
    "fails z < zbuf), GL to one of the two by the top-left rule, and the silhouette's "
    "ties are drawn by the labs and only on two of four sides by GL.",
    max_bad_fraction=0.06, max_coverage_fraction=0.015)
COURSE_LINES = Tolerance(
    "Lab 1's integer Bresenham against GL lines between the same integer end points: GL's "
    "diamond-exit rule steps the minor axis at the half-way point too, but it does not "
    "draw the last end point and it breaks ties at exactly half a pixel the other way, "
    "so a few percent of the line pixels differ (all of them coverage).",
    max_bad_fraction=0.02, max_coverage_fraction=0.02)
COURSE_POINTS = Tolerance(
    "Lab 1's points: the very integer pixels (int(u), int(v)) made in numpy, drawn by GL "
    "as 1-pixel points at their centers: exact.", max_diff=0, max_bad_fraction=0.0,
    max_coverage_fraction=0.0)


def _course_cases(workdir: Path, skipped: list[Skipped] | None = None) -> list[Case]:
    """The course conventions (docs/contract.md section 7) on both backends: the labs'
    pictures of a generated stand-in of the course's model, a tie grid, african_head."""
    from rasterlab.check.course_standins import write_standin

    folder = workdir / "course"
    folder.mkdir(parents=True, exist_ok=True)
    model, tex = (p.resolve() for p in write_standin(folder))
    grid = (folder / "ties.obj").resolve()
    lines = [f"v {i * 8} {j * 8} {1 + 0.05 * ((i * 7 + j * 3) % 5)}" for j in range(16)
             for i in range(21)]
    for j in range(15):
        for i in range(20):
            a = j * 21 + i + 1
            b, c, d = a + 1, a + 21, a + 22
            tris = ((a, b, d), (a, d, c)) if (i + j) % 2 else ((a, b, c), (b, d, c))
            # wound so that the labs' n = (v1 - v2) x (v1 - v0) faces the camera (n_z < 0)
            lines += [f"f {t[0]} {t[2]} {t[1]}" for t in tris]
    grid.write_text("\n".join(lines) + "\n", encoding="utf-8")

    lab_cam = Camera(fov=None, fx=560.0, fy=560.0, cx=160.0, cy=40.0, near=0.01)
    scale_cam = replace(lab_cam, fx=1800.0, fy=1800.0, cx=160.0, cy=41.0, projection="scale")
    pixel_cam = replace(lab_cam, fx=1.0, fy=1.0, cx=0.0, cy=0.0, projection="scale")
    placed = {"translate": (0.003, 0.0026, 0.324), "rotate": (15.0, 40.0, 5.0)}

    def scene(obj: SceneObject, camera: Camera = lab_cam, w: int = 320, h: int = 260,
              **render) -> Scene:
        return Scene(Image(w, h, (20, 24, 32)), camera, (Light(direction=(0.2, -0.3, 1.0)),),
                     RenderSettings(conventions="course", **render), (obj,))

    def standin(**obj) -> SceneObject:
        return SceneObject(mesh=model, **obj)

    cases = [
        Case("course-lab4-gouraud-texture", "course mode: the stand-in bunny, Gouraud, "
             "textured (lab 4)", scene(standin(shading="gouraud", texture=tex, **placed)),
             COURSE_FILL),
        Case("course-lab4-phong-texture", "course mode: the stand-in bunny, Phong, textured",
             scene(standin(shading="phong", texture=tex, **placed)), COURSE_FILL),
        Case("course-lab3-flat-rotated", "course mode: flat shading of the rotated, shifted "
             "stand-in, u = fx x/z + cx (lab 3)", scene(standin(shading="flat", **placed)),
             COURSE_FILL),
        Case("course-lab2-flat-scale", "course mode: lab 2's u = fx x + cx, flat, culling "
             "and z-buffer", scene(standin(shading="flat"), scale_cam), COURSE_FILL),
        Case("course-cull-none", "course mode: no culling, Gouraud, textured (the z-buffer "
             "alone hides the back)",
             scene(standin(shading="gouraud", texture=tex, **placed), cull="none"),
             COURSE_FILL),
        Case("course-ties", "course mode: a grid of 600 triangles with corners on integer "
             "pixels (u = x + 2, every shared edge through sampled pixels), flat, the "
             "faces tilted so that neighbours differ in color", scene(
                 SceneObject(mesh=grid, shading="flat", color=(255, 200, 120),
                             translate=(2.0, 3.0, 0.0)), pixel_cam, 176, 136), COURSE_TIES),
        Case("course-lab1-wireframe", "course mode: lab 1's Bresenham wireframe of the "
             "stand-in, u = fx x + cx", scene(standin(), scale_cam, mode="wireframe"),
             COURSE_LINES),
        Case("course-lab1-wireframe-perspective", "course mode: the wireframe of the "
             "rotated stand-in under u = fx x/z + cx",
             scene(standin(**placed), mode="wireframe"), COURSE_LINES),
        Case("course-lab1-points", "course mode: lab 1's vertices",
             scene(standin(), scale_cam, mode="points"), COURSE_POINTS),
    ]
    head = model_file("african_head/african_head.obj", "course-model-african-head", skipped)
    if head is not None:
        head = head.resolve()
        cases.append(Case(
            "course-model-african-head", "course mode: african_head, Gouraud, its diffuse "
            "TGA", scene(SceneObject(mesh=head, shading="gouraud",
                                     texture=head.parent / "african_head_diffuse.tga",
                                     translate=(0.0, 0.0, 2.6), rotate=(5.0, 200.0, 0.0)),
                         replace(lab_cam, fx=620.0, fy=620.0, cx=150.0, cy=170.0), 300, 340),
            COURSE_FILL))
    return cases


def all_cases(workdir: Path, skipped: list[Skipped] | None = None) -> list[Case]:
    """Every conformance case that can be built here. ``workdir`` receives generated inputs
    (textures); each case left out (a shared model missing) is added to ``skipped``, with
    the reason, when that list is given."""
    demo = assets_dir() / "demo"
    tex = demo / "sphere_albedo.png"
    nmap = demo / "sphere_normal.png"
    cases = _mode_cases(tex, nmap) + _structure_cases(tex) + _analytic_cases(workdir)
    cases += _model_cases(skipped)
    cases.append(Case("demo-scene", "the built-in demo scene", load_scene(None)))
    cases += _course_cases(workdir, skipped)
    from rasterlab.check.cases_lights import light_cases, shadow_cases  # they use this module

    cases += light_cases()
    cases += shadow_cases(skipped)
    from rasterlab.check.cases_cameras import opencv_cases  # it uses this module too

    cases += opencv_cases()
    return cases


CaseFilter = Callable[[Case], bool]
