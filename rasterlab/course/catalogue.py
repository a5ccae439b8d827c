"""The catalogue of ``rasterlab explain`` (docs/explain.md): the students' mistakes.

Each mistake is a switch of the one stage of the course pipeline it changes
(docs/course.md), so that explain turns them on one at a time and in pairs; a set of
mistakes is a bit set (``BIT``). For each name: a one-line ``SUMMARY``, the lab formula
it breaks (``DESCRIPTION``) and the line that mends it (``FIX``), which explain prints and
writes into its JSON and HTML (a pip install has no docs/ folder).

This module is plain data (no numpy, no backend): the core's course conventions
(:mod:`rasterlab.course.conventions`) and the kernels of :mod:`cpu_raster.course` read the bits from
here.
"""

from __future__ import annotations

from collections.abc import Iterable

#: The catalogue, in this order (the order of ties and of the bits).
MISTAKES: tuple[str, ...] = (
    "no-final-flip",
    "texture-not-flipped",
    "uv-swapped",
    "transposed",
    "cull-inverted",
    "no-culling",
    "no-zbuffer",
    "zbuffer-reversed",
    "light-sign",
    "no-clamp",
    "unnormalized-normals",
    "flat-instead-of-gouraud",
    "vertex-index-for-uv",
    "one-based-indices",
    "rotation-transposed",
    "pixel-centers",
    "perspective-correct",
)
BIT: dict[str, int] = {name: 1 << k for k, name in enumerate(MISTAKES)}

#: Which stage each mistake changes.
PREPARE_MISTAKES = ("vertex-index-for-uv", "one-based-indices", "rotation-transposed")
RASTER_MISTAKES = ("cull-inverted", "no-culling", "no-zbuffer", "zbuffer-reversed",
                   "pixel-centers")
SHADE_MISTAKES = ("texture-not-flipped", "uv-swapped", "light-sign", "no-clamp",
                  "unnormalized-normals", "flat-instead-of-gouraud", "perspective-correct")
OUTPUT_MISTAKES = ("no-final-flip", "transposed")

#: One line per mistake (what the picture shows).
SUMMARY: dict[str, str] = {
    "no-final-flip": "the image is not flipped vertically at the end (upside down)",
    "texture-not-flipped": "the texture is not flipped before tex[int(h v), int(w u)]",
    "uv-swapped": "texel read at tex[int(w u), int(h v)] instead of tex[int(h v), int(w u)]",
    "transposed": "pixels written to img[x, y] instead of img[y, x]",
    "cull-inverted": "back-face test reversed: drawn where cos(n, l) > 0",
    "no-culling": "no back-face culling",
    "no-zbuffer": "no z-buffer: every fragment overwrites, in file order",
    "zbuffer-reversed": "z-buffer test reversed: the farthest fragment wins",
    "light-sign": "I = +cos instead of -cos",
    "no-clamp": "no np.clip before astype(np.uint8): values wrap around",
    "unnormalized-normals": "cos(n, l) without dividing by |n| |l|",
    "flat-instead-of-gouraud": "the face normal used where Gouraud (or Phong) was asked",
    "vertex-index-for-uv": "vt looked up with the v index of the face",
    "one-based-indices": "OBJ indices used without the -1",
    "rotation-transposed": "the usual rotation matrices instead of the labs' ones",
    "pixel-centers": "pixels sampled at (x + 0.5, y + 0.5)",
    "perspective-correct": "attributes interpolated perspective-correctly, not in screen "
                           "space",
}

#: The lab formula each mistake breaks (docs/explain.md has a paragraph on each).
DESCRIPTION: dict[str, str] = {
    "no-final-flip": "The labs draw into img[v, u] with v counted from the bottom; the "
                     "picture must be flipped vertically at the end, or it is upside down.",
    "texture-not-flipped": "The lecture's texel T(w·u, h·v) counts v upward: it is "
                           "tex[int(h·v), int(w·u)] of the texture flipped vertically; read "
                           "as loaded, the texture is mirrored top to bottom on the model.",
    "uv-swapped": "T(w·u, h·v) names the column first, numpy indexing takes the row "
                  "first: the texel is tex[int(h·v), int(w·u)], not tex[int(w·u), int(h·v)].",
    "transposed": "A pixel (u, v) is img[v, u] (row v, column u); writing img[u, v] mirrors "
                  "the picture about its diagonal.",
    "cull-inverted": "Lab 2 draws a face only when cos(n, l) < 0, n = (v1 - v2) × (v1 - v0), "
                     "l = [0, 0, 1]; the reversed test draws only the back faces.",
    "no-culling": "Lab 2 skips the faces with cos(n, l) >= 0 (turned away from the "
                  "camera); without the test every face is filled.",
    "no-zbuffer": "Lab 2 keeps a z-buffer (start +inf) and draws a pixel only where "
                  "z = l0·z0 + l1·z1 + l2·z2 is below it; without it later faces overwrite.",
    "zbuffer-reversed": "The z-buffer test is z < zbuf[y, x] (the nearest wins); z > zbuf "
                        "shows the farthest surface.",
    "light-sign": "The intensity is I = -cos(n, l) (Gouraud: I = -(l0·I0 + l1·I1 + l2·I2)); "
                  "with +cos the lit side is negative and comes out black.",
    "no-clamp": "A color is stored as np.clip(value, 0, 255).astype(np.uint8); without the "
                "clip negative values wrap around to bright colors.",
    "unnormalized-normals": "The cosine is l·n / (||l|| ||n||); the dot product alone "
                            "depends on the lengths of the normals.",
    "flat-instead-of-gouraud": "Gouraud interpolates the corners' I_i = cos(n_i, l) (Phong: "
                               "the normals); lab 2's face normal gives faceted shading.",
    "vertex-index-for-uv": "In f v/vt/vn each stream has its own index: the texture "
                           "coordinate is vt[vt_index], not vt[v_index].",
    "one-based-indices": "OBJ indices start at 1: every index needs -1 before it is used.",
    "rotation-transposed": "The labs' R = Rx(a)·Ry(b)·Rz(c) has +sin above the diagonal "
                           "(Rx = [[1, 0, 0], [0, cos a, sin a], [0, -sin a, cos a]]); the "
                           "usual matrices turn the model the other way about x and z.",
    "pixel-centers": "The labs sample pixel (x, y) at the integer point (x, y), not at "
                     "(x + 0.5, y + 0.5).",
    "perspective-correct": "The labs interpolate every attribute with the screen-space "
                           "(l0, l1, l2), not with the perspective-correct (l_i/z_i) / "
                           "Σ(l_j/z_j).",
}

#: The line that mends each mistake.
FIX: dict[str, str] = {
    "no-final-flip": "img = np.flipud(img) before saving",
    "texture-not-flipped": "tex = np.flipud(np.array(Image.open(texture_file)))",
    "uv-swapped": "color = tex[int(h * v), int(w * u)]",
    "transposed": "img[y, x] = color (row first)",
    "cull-inverted": "if cos(n, l) < 0: draw the face",
    "no-culling": "skip the face unless cos(n, [0, 0, 1]) < 0",
    "no-zbuffer": "if z < zbuf[y, x]: zbuf[y, x] = z; img[y, x] = color "
                  "(zbuf = np.full((h, w), np.inf))",
    "zbuffer-reversed": "if z < zbuf[y, x]: ... with zbuf starting at +inf",
    "light-sign": "I = -(l0 * I0 + l1 * I1 + l2 * I2) (flat: I = -cos(n, l))",
    "no-clamp": "img[y, x] = np.clip(value, 0, 255).astype(np.uint8)",
    "unnormalized-normals": "cos = np.dot(n, l) / (np.linalg.norm(n) * np.linalg.norm(l))",
    "flat-instead-of-gouraud": "I_i = cos(n_i, l) at the three corners, "
                               "I = -(l0 * I0 + l1 * I1 + l2 * I2)",
    "vertex-index-for-uv": "uv = vt[int(vt_index) - 1] with the vt index of f v/vt/vn",
    "one-based-indices": "index = int(field) - 1",
    "rotation-transposed": "Rx = [[1, 0, 0], [0, cos a, sin a], [0, -sin a, cos a]] "
                           "(and Rz likewise, +sin above the diagonal)",
    "pixel-centers": "l0, l1, l2 of the integer point (x, y) of the bounding box",
    "perspective-correct": "u, v = l0 * uv0 + l1 * uv1 + l2 * uv2 (screen-space l_i)",
}

assert tuple(SUMMARY) == MISTAKES and tuple(DESCRIPTION) == MISTAKES
assert tuple(FIX) == MISTAKES


def mistake_bits(names: Iterable[str]) -> int:
    """The bit set of catalogue names (each must be one of ``MISTAKES``)."""
    bits = 0
    for name in names:
        if name not in BIT:
            raise ValueError(f"unknown mistake {name!r} (known: {', '.join(MISTAKES)})")
        bits |= BIT[name]
    return bits


def mistake_names(bits: int) -> tuple[str, ...]:
    """The catalogue names of a bit set, in catalogue order."""
    return tuple(name for name in MISTAKES if bits & BIT[name])


def stage_bits(bits: int, stage: tuple[str, ...]) -> int:
    """The part of ``bits`` that belongs to one stage (e.g. ``RASTER_MISTAKES``)."""
    return bits & mistake_bits(stage)


def variant_list() -> list[int]:
    """The bit sets explain renders: none, each mistake, each pair (catalogue order):
    1 + 17 + 136 = 154."""
    bits = [BIT[m] for m in MISTAKES]
    pairs = [a | b for i, a in enumerate(bits) for b in bits[i + 1:]]
    return [0] + bits + pairs


def names_text(names: Iterable[str]) -> str:
    """"a + b", or "correct" for no mistake."""
    names = tuple(names)
    return " + ".join(names) if names else "correct"
