"""An acceptance corpus for rasterlab's grader (``rasterlab explain`` / ``grade``),
made without the grader: course scenes, each drawn by ``student_lab`` correctly, with
harmless choices, with mistakes outside the catalogue and with catalogue mistakes, each
picture saved the ways students save them (``encoders``).

    python -m tests.corpus.make_corpus OUT_DIR

writes the scenes, the course model stand-in, the pictures, OUT_DIR/manifest.json and
OUT_DIR/summary.md (the pixels each variant changes).
``build_corpus(out_dir)`` does the same and returns the manifest (one dict per file).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tests.corpus import encoders
from tests.corpus.student_lab import drawn_mask, read_obj, read_scene, read_texture, render

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples" / "course"
SHARED_MODELS = REPO.parent / "shared" / "models"

MIN_CHANGED = 150  # a defect of the corpus changes at least this many pixels

# which variants each scene gets (None: all that apply); the corpus is kept to about
# 500 files and 90 s on two cores: lab 4 gets every defect, lab 2 all but two of the
# global ones (f-times-1.02, light-tilted), the others a few
DEFECTS_OF: dict[str, set[str] | None] = {
    "lab4-gouraud-texture": None,
    "lab2-flat": {"holes-every-40th-face", "hole-region", "dark-patch", "dark-patch-small",
                  "bright-patch", "wrong-texture-region", "cx-plus-2", "wound-region",
                  "no-zbuffer", "cull-inverted", "light-sign", "no-final-flip",
                  "pixel-centers"},
    "lab3-rotated": {"dark-patch-small", "wound-region", "no-zbuffer"},
    "corpus-lab4-small": {"dark-patch", "dark-patch-small", "hole-region",
                          "wrong-texture-region", "wound-region"},
    "corpus-phong-texture": {"wrong-texture-region", "abs-intensity",
                             "flat-instead-of-gouraud"},
    "corpus-african-head": {"dark-patch-small", "holes-every-40th-face",
                            "wrong-texture-region", "texture-row-plus-1", "no-zbuffer",
                            "texture-not-flipped"},
}
# which harmless choices each scene gets (strict edges and the other barycentric formula
# change no pixel of lab 4 and the Phong scene: there they are left out)
HARMLESS_OF: dict[str, set[str]] = {
    "lab4-gouraud-texture": {"float32", "round-color"},
    "lab2-flat": {"strict-edges", "float32", "round-color", "alt-barycentric"},
    "corpus-phong-texture": {"float32", "round-color"},
    "corpus-african-head": {"strict-edges", "float32", "round-color", "alt-barycentric"},
}


# ---------------------------------------------------------------------------- scenes

PHONG_SCENE = """\
# The corpus's own scene: the stand-in turned about all three axes, textured Phong
# (n = l0·n0 + l1·n1 + l2·n2, I = -cos(n, l)), a light from the upper left, 640 x 480.
[image]
width = 640
height = 480

[camera]
fx = 900.0
fy = 900.0
cx = 320.0
cy = 240.0
near = 0.01

[light]
direction = [0.25, -0.3, 1.0]

[render]
conventions = "course"

[[object]]
mesh = "model_1.obj"
texture = "bunny-atlas.jpg"
shading = "phong"
rotate = [12.0, 205.0, -8.0]
translate = [0.0, -0.047, 0.25]
"""

HEAD_SCENE = """\
# The corpus's african_head scene (../shared/models beside the checkout): textured
# Gouraud from its vn, turned to face the camera (the labs' camera looks along +z).
[image]
width = 512
height = 512
background = [0, 0, 0]

[camera]
fx = 600.0
fy = 600.0
cx = 256.0
cy = 256.0

[render]
conventions = "course"

[[object]]
mesh = "{mesh}"
texture = "{texture}"
shading = "gouraud"
rotate = [0.0, 180.0, 0.0]
translate = [0.0, 0.0, 3.2]
"""


def write_scenes(out_dir: Path) -> list[Path]:
    """The course scenes of the corpus, written into out_dir with the model stand-in."""
    from rasterlab.course.standins import write_standin

    out_dir.mkdir(parents=True, exist_ok=True)
    write_standin(out_dir)
    scenes = []
    for stem in ("lab4-gouraud-texture", "lab2-flat", "lab3-rotated"):
        path = out_dir / f"{stem}.toml"
        path.write_text((EXAMPLES / f"{stem}.toml").read_text(encoding="utf-8"),
                        encoding="utf-8")
        scenes.append(path)
    # lab 4 with half the focal length: the model covers about 6% of the picture, so a
    # defect of 5% of the model is 0.3% of the image
    lab4 = (EXAMPLES / "lab4-gouraud-texture.toml").read_text(encoding="utf-8")
    small = lab4.replace("fx = 1200.0", "fx = 600.0").replace("fy = 1200.0", "fy = 600.0")
    if small == lab4:
        raise ValueError("examples/course/lab4-gouraud-texture.toml: no fx = 1200.0 to halve")
    path = out_dir / "corpus-lab4-small.toml"
    path.write_text("# The corpus's lab 4 at half the focal length (ax = ay = 600): a small "
                    "model.\n" + small, encoding="utf-8")
    scenes.append(path)
    path = out_dir / "corpus-phong-texture.toml"
    path.write_text(PHONG_SCENE, encoding="utf-8")
    scenes.append(path)
    head = SHARED_MODELS / "african_head"
    if (head / "african_head.obj").is_file() and (head / "african_head_diffuse.tga").is_file():
        path = out_dir / "corpus-african-head.toml"
        path.write_text(HEAD_SCENE.format(
            mesh=(head / "african_head.obj").resolve().as_posix(),
            texture=(head / "african_head_diffuse.tga").resolve().as_posix()), encoding="utf-8")
        scenes.append(path)
    return scenes


# ---------------------------------------------------------------------------- variants


@dataclass(frozen=True)
class Variant:
    name: str
    truth: str  # "correct" | "catalogue" | "outside"
    names: tuple[str, ...]  # catalogue names, or the defect's own name
    options: dict[str, Any] = field(default_factory=dict)
    why: str = ""


HARMLESS = [
    Variant("strict-edges", "correct", (), {"strict_edges": True},
            "l0, l1, l2 > 0 instead of >= 0: only pixels exactly on an edge change"),
    Variant("float32", "correct", (), {"float32": True},
            "float32 arithmetic: ties along edges and +-1 after the truncation"),
    Variant("round-color", "correct", (), {"round_color": True},
            "np.round before the uint8 cast: every value at most 1 higher"),
    Variant("alt-barycentric", "correct", (), {"alt_barycentric": True},
            "edge functions with l2 computed directly: the same coordinates up to rounding"),
]


def _box_around(cov: np.ndarray, side: int, anchor: tuple[float, float]) -> tuple[int, ...]:
    """A side x side box (row0, row1, col0, col1) at least 90% on the drawn model,
    the nearest to anchor (fractions of the model's bounding box)."""
    rows, cols = np.nonzero(cov)
    r0, r1, c0, c1 = rows.min(), rows.max(), cols.min(), cols.max()
    ar = r0 + anchor[0] * (r1 - r0)
    ac = c0 + anchor[1] * (c1 - c0)
    ii = np.zeros((cov.shape[0] + 1, cov.shape[1] + 1), np.int64)
    ii[1:, 1:] = cov.astype(np.int64).cumsum(0).cumsum(1)
    best: tuple[float, int, int] | None = None
    step = max(1, side // 4)
    for r in range(max(0, r0 - side), min(cov.shape[0] - side, r1) + 1, step):
        for c in range(max(0, c0 - side), min(cov.shape[1] - side, c1) + 1, step):
            inside = ii[r + side, c + side] - ii[r, c + side] - ii[r + side, c] + ii[r, c]
            if inside < 0.9 * side * side:
                continue
            d = (r + side / 2 - ar) ** 2 + (c + side / 2 - ac) ** 2
            if best is None or d < best[0]:
                best = (d, r, c)
    if best is None:
        raise ValueError("no box of that size on the model")
    _, r, c = best
    return (int(r), int(r + side), int(c), int(c + side))


def defects(cov: np.ndarray, textured: bool, shading: str) -> list[Variant]:
    """The mistakes for a scene whose correct render covers `cov`."""
    drawn = int(cov.sum())

    def side(frac: float) -> int:
        return max(8, int(round(np.sqrt(frac * drawn))))

    out = [
        Variant("holes-every-40th-face", "outside", ("holes-every-40th-face",),
                {"skip_every": 40},
                "every 40th face of the file is not filled: the lab fills every triangle"),
        Variant("hole-region", "outside", ("hole-region",),
                {"skip_box": _box_around(cov, side(0.02), (0.3, 0.5))},
                "the faces of one small region are not filled (a hole of about 2% of the "
                "model): the lab fills every front face"),
        Variant("dark-patch", "outside", ("dark-patch",),
                {"patch_box": _box_around(cov, side(0.05), (0.55, 0.45)), "patch_factor": 0.5},
                "a square of about 5% of the model at half brightness: I is -cos(n, l) "
                "everywhere"),
        Variant("dark-patch-small", "outside", ("dark-patch-small",),
                {"patch_box": _box_around(cov, 18, (0.7, 0.6)), "patch_factor": 0.5},
                "an 18 x 18 square at half brightness (about 0.03% of a 1000 x 1000 image)"),
        Variant("bright-patch", "outside", ("bright-patch",),
                {"patch_box": _box_around(cov, side(0.03), (0.4, 0.7)), "patch_factor": 1.6},
                "a square of about 3% of the model 1.6 times too bright (clipped at 255)"),
        Variant("wrong-texture-region", "outside", ("wrong-texture-region",),
                {"wrong_texture_box": _box_around(cov, side(0.05), (0.5, 0.25))},
                "the faces of one region read another part of the atlas (the texture "
                "turned by half its width)" if textured else
                "the faces of one region drawn in another color (orange instead of white)"),
        Variant("cx-plus-2", "outside", ("cx-plus-2",), {"cx_offset": 2.0},
                "u0 two pixels too large: u = ax·x/z + u0 with the lab's u0"),
        Variant("f-times-1.02", "outside", ("f-times-1.02",), {"f_scale": 1.02},
                "ax and ay 2% too large: the model is 2% too big (below a 3% scale hint)"),
        Variant("wound-region", "outside", ("wound-region",),
                {"flip_winding_box": _box_around(cov, side(0.05), (0.6, 0.7))},
                "the faces of one region read with two corners exchanged, so their normal "
                "(v1 - v2) x (v1 - v0) points the other way and culling removes them"),
        Variant("light-tilted", "outside", ("light-tilted",), {"light": (0.2, 0.0, 1.0)},
                "l = [0.2, 0, 1] (normalised by the cosine) instead of the scene's light"),
    ]
    if textured:
        out.append(Variant("texture-row-plus-1", "outside", ("texture-row-plus-1",),
                           {"tex_row_offset": 1},
                           "the texel row int(h·v) + 1 instead of int(h·v)"))
    if shading != "flat":
        out.append(Variant("abs-intensity", "outside", ("abs-intensity",),
                           {"abs_intensity": True},
                           "|I| instead of clipping negative intensities to 0: the silhouette "
                           "where the interpolated I < 0 is lit instead of black"))
    out += [
        Variant("no-zbuffer", "catalogue", ("no-zbuffer",), {"no_zbuffer": True}),
        Variant("cull-inverted", "catalogue", ("cull-inverted",), {"cull_inverted": True}),
        Variant("light-sign", "catalogue", ("light-sign",), {"light_sign": True}),
        Variant("no-final-flip", "catalogue", ("no-final-flip",), {"no_final_flip": True}),
        Variant("pixel-centers", "catalogue", ("pixel-centers",), {"pixel_centers": True}),
    ]
    if textured:
        out.append(Variant("texture-not-flipped", "catalogue", ("texture-not-flipped",),
                           {"texture_not_flipped": True}))
    if shading != "flat":
        out.append(Variant("flat-instead-of-gouraud", "catalogue",
                           ("flat-instead-of-gouraud",), {"flat_instead_of_gouraud": True}))
    return out


# ---------------------------------------------------------------------------- writing


def changed_pixels(a: np.ndarray, b: np.ndarray, above: int = 0) -> int:
    """Pixels whose largest channel difference exceeds `above`."""
    return int((np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > above).sum())


def _write(pixels: np.ndarray, out_dir: Path, scene: Path, variant: Variant,
           formats: tuple[str, ...], changed: tuple[int, int, int],
           drawn: int) -> list[dict[str, Any]]:
    rows = []
    folder = out_dir / scene.stem
    folder.mkdir(parents=True, exist_ok=True)
    for name in formats:
        if name == "png-palette" and not encoders.palette_ok(pixels):
            continue
        fmt = encoders.FORMATS[name]
        path = encoders.encode(pixels, name, folder / f"{variant.name}__{name}")
        rows.append({
            "file": str(path),
            "scene": str(scene),
            "truth": variant.truth,
            "names": list(variant.names),
            "variant": variant.name,
            "format": name,
            "quality": fmt.quality,
            "lossy": fmt.lossy,
            "changed_pixels": changed[0],
            "changed_pixels_above_2": changed[1],
            "changed_pixels_above_6": changed[2],
            "drawn_pixels": drawn,
            "options": {k: list(v) if isinstance(v, tuple) else v
                        for k, v in variant.options.items()},
        })
    return rows


_REFS: dict[str, np.ndarray] = {}


def _job(args: tuple[Path, Path, Variant, tuple[str, ...]]) -> tuple[list[dict[str, Any]], float]:
    out_dir, scene, variant, formats = args
    t = time.perf_counter()
    ref = _REFS[str(scene)] if str(scene) in _REFS else render(scene)
    pixels = render(scene, **variant.options)
    changed = tuple(changed_pixels(pixels, ref, above) for above in (0, 2, 6))
    drawn = int(drawn_mask(ref, read_scene(scene).background).sum())
    rows = _write(pixels, out_dir, scene, variant, formats, changed, drawn)
    return rows, time.perf_counter() - t


def _correct_job(args: tuple[Path, Path]) -> tuple[list[dict[str, Any]], np.ndarray, float]:
    """The correct render of a scene, saved in every format."""
    out_dir, scene = args
    t = time.perf_counter()
    ref = render(scene)
    drawn = int(drawn_mask(ref, read_scene(scene).background).sum())
    rows = _write(ref, out_dir, scene, Variant("correct", "correct", ()), encoders.ALL_FORMATS,
                  (0, 0, 0), drawn)
    return rows, ref, time.perf_counter() - t


def build_corpus(out_dir: Path, jobs: int | None = None,
                 only: set[str] | None = None) -> list[dict[str, Any]]:
    """Write the corpus into out_dir; one manifest dict per file written.

    `only`: only the scenes of these stems (default: all); `jobs`: processes (2).

    Each dict: ``file`` and ``scene`` (paths), ``truth`` ("correct", "catalogue",
    "outside"), ``names`` (the catalogue names, or the defect's name; [] for correct),
    ``variant``, ``format``, ``quality`` (None for lossless and custom tables), ``lossy``,
    ``changed_pixels`` (pixels the variant changes against the correct render, any
    channel), ``changed_pixels_above_2`` and ``_above_6`` (by more than 2 or 6 levels:
    the grader's thresholds for lossless and lossy files), ``drawn_pixels`` (of the
    correct render: not the background color) and ``options`` (student_lab's switches).
    """
    out_dir = Path(out_dir)
    scenes = [s for s in write_scenes(out_dir) if only is None or s.stem in only]
    jobs = jobs or min(2, os.cpu_count() or 1)
    ctx = multiprocessing.get_context("fork" if sys.platform != "win32" else "spawn")
    for scene in scenes:  # read once here: the processes forked below inherit them
        for obj in read_scene(scene).objects:
            read_obj(obj["mesh"])
            if obj.get("texture") is not None:
                read_texture(obj["texture"])
    with ctx.Pool(jobs) as pool:
        first = pool.map(_correct_job, [(out_dir, s) for s in scenes], chunksize=1)
    tasks = []
    manifest: list[dict[str, Any]] = []
    for scene, (rows, ref, cost) in zip(scenes, first, strict=True):
        manifest += rows
        _REFS[str(scene)] = ref
        sc = read_scene(scene)
        cov = drawn_mask(ref, sc.background)
        textured = any(o.get("texture") is not None for o in sc.objects)
        shading = sc.objects[0].get("shading", "phong")
        for v in HARMLESS:
            if v.name in HARMLESS_OF.get(scene.stem, set()):
                tasks.append((cost, (out_dir, scene, v, encoders.HARMLESS_FORMATS)))
        wanted = DEFECTS_OF.get(scene.stem)
        for v in defects(cov, textured, shading):
            if wanted is None or v.name in wanted:
                tasks.append((cost, (out_dir, scene, v, encoders.DEFECT_FORMATS)))
    # the slowest scenes first, so that the processes end together
    tasks.sort(key=lambda t: -t[0])
    with ctx.Pool(jobs) as pool:
        results = pool.map(_job, [t for _, t in tasks], chunksize=1)
    for rows, _ in results:
        manifest += [r for r in rows
                     if r["truth"] == "correct" or r["changed_pixels"] >= MIN_CHANGED]
    # a defect that changes too little is no defect of this corpus: its files go
    kept = {r["file"] for r in manifest}
    for rows, _ in results:
        for r in rows:
            if r["file"] not in kept:
                Path(r["file"]).unlink()
    return manifest


def relative_manifest(manifest: list[dict[str, Any]], root: Path) -> list[dict[str, Any]]:
    """The manifest with `file` and `scene` relative to root (for manifest.json)."""
    out = []
    for r in manifest:
        r = dict(r)
        r["file"] = os.path.relpath(r["file"], root)
        r["scene"] = os.path.relpath(r["scene"], root)
        out.append(r)
    return out


def summary_table(manifest: list[dict[str, Any]]) -> str:
    """A markdown table: per scene and variant, its truth and the pixels it changes."""
    seen: dict[tuple[str, str], dict[str, Any]] = {}
    count: dict[tuple[str, str], int] = {}
    for r in manifest:
        key = (Path(r["scene"]).stem, r["variant"])
        seen.setdefault(key, r)
        count[key] = count.get(key, 0) + 1
    lines = ["| scene | variant | truth | changed | > 2 | > 6 | drawn | files |",
             "|---|---|---|---:|---:|---:|---:|---:|"]
    for (scene, variant), r in seen.items():
        lines.append(f"| {scene} | {variant} | {r['truth']} | {r['changed_pixels']:,} | "
                     f"{r['changed_pixels_above_2']:,} | {r['changed_pixels_above_6']:,} | "
                     f"{r['drawn_pixels']:,} | {count[(scene, variant)]} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m tests.corpus.make_corpus OUT_DIR", file=sys.stderr)
        return 2
    out_dir = Path(argv[0])
    t = time.perf_counter()
    manifest = build_corpus(out_dir)
    (out_dir / "manifest.json").write_text(
        json.dumps(relative_manifest(manifest, out_dir), indent=1), encoding="utf-8")
    (out_dir / "summary.md").write_text(summary_table(manifest), encoding="utf-8")
    dt = time.perf_counter() - t
    print(f"{len(manifest)} files in {out_dir} ({dt:.1f} s); manifest.json written")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
