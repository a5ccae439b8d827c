"""Generated stand-ins for the course's model and texture (which cannot be shipped).

The course's lab 4 draws ``model_1.obj`` (a bunny with ``v``, ``vt``, ``vn`` and
``f v/vt/vn``) textured with ``bunny-atlas.jpg``. :func:`write_standin` writes a model of
the same size and placement (a bumpy closed surface about the Stanford bunny's bounding
box: x -0.09..0.06, y 0.03..0.19, z -0.06..0.06) and an asymmetric texture under those
names, so that the scenes of examples/course/, the tests and the conformance cases run
without the course's files. Its ``vn`` are unit directions with lengths 0.5..1.5 (as some
exporters write them), so that a missing normalisation shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

CENTER = (-0.0168, 0.110, -0.0015)
RADIUS = 0.075


def standin_arrays(rings: int = 24, segments: int = 48):
    """(positions (P, 3), uvs (P, 2), normals (P, 3), faces (F, 3) 0-based, one index for
    all three streams) of the bumpy stand-in: 2 * segments * (rings - 1) triangles,
    counter-clockwise seen from outside."""
    th = np.linspace(0.0, np.pi, rings + 1)
    ph = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    t, p = np.meshgrid(th, ph, indexing="ij")
    n = np.stack([np.sin(t) * np.sin(p), np.cos(t), np.sin(t) * np.cos(p)], -1)
    bump = 1.0 + 0.12 * np.sin(3.0 * t) * np.cos(2.0 * p) + 0.05 * np.cos(5.0 * p)
    pos = np.asarray(CENTER) + RADIUS * n * bump[..., None] * np.array([1.0, 1.05, 0.8])
    length = 1.0 + 0.5 * np.sin(7.0 * t + 3.0 * p)
    nrm = n * length[..., None]
    uv = np.stack([p / (2 * np.pi), 1.0 - t / np.pi], -1)
    idx = np.arange((rings + 1) * (segments + 1)).reshape(rings + 1, segments + 1)
    a, b = idx[:-1, :-1], idx[:-1, 1:]
    c, d = idx[1:, :-1], idx[1:, 1:]
    tri = np.concatenate([np.stack([a, c, d], -1)[1:], np.stack([a, d, b], -1)[:-1]], 0)
    return (pos.reshape(-1, 3), uv.reshape(-1, 2), nrm.reshape(-1, 3), tri.reshape(-1, 3))


def standin_obj_text(rings: int = 24, segments: int = 48) -> str:
    """The stand-in as OBJ text (``f v/vt/vn``, 1-based). The v lines run ring by ring;
    the vt lines run the other way and the vn lines start a third of the way round, so a
    corner's three indices differ, as in a real export."""
    pos, uv, nrm, tri = standin_arrays(rings, segments)
    n = len(pos)
    orders = [np.arange(n), np.arange(n)[::-1], np.roll(np.arange(n), n // 3)]
    where = [np.argsort(o) for o in orders]  # old index -> line in the file
    lines = ["# rasterlab: a generated stand-in for the course's model_1.obj"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in pos[orders[0]]]
    lines += [f"vt {u:.9g} {v:.9g}" for u, v in uv[orders[1]]]
    lines += [f"vn {x:.9g} {y:.9g} {z:.9g}" for x, y, z in nrm[orders[2]]]
    fv, ft, fn = (w[tri] + 1 for w in where)
    for k in range(len(tri)):
        lines.append("f " + " ".join(f"{fv[k, i]}/{ft[k, i]}/{fn[k, i]}" for i in range(3)))
    return "\n".join(lines) + "\n"


def standin_texture(width: int = 192, height: int = 128) -> np.ndarray:
    """An asymmetric (H, W, 3) uint8 texture: color ramps along u and v, a checker, and a
    bright bar near the top-left, so that flips, swaps and transposes change the picture."""
    y, x = np.mgrid[0:height, 0:width]
    img = np.empty((height, width, 3), np.float64)
    img[..., 0] = 60 + 180 * x / max(width - 1, 1)
    img[..., 1] = 60 + 180 * y / max(height - 1, 1)
    img[..., 2] = np.where(((x // 16) + (y // 16)) % 2 == 0, 230.0, 40.0)
    img[: height // 6, : width // 3] = (250, 250, 60)
    return np.clip(img, 0, 255).astype(np.uint8)


def write_standin(folder: str | Path, model: str = "model_1.obj",
                  texture: str = "bunny-atlas.jpg", rings: int = 24,
                  segments: int = 48) -> tuple[Path, Path]:
    """Write the stand-in model and texture into ``folder``; returns their paths."""
    from PIL import Image

    folder = Path(folder)
    obj = folder / model
    obj.write_text(standin_obj_text(rings, segments), encoding="utf-8")
    tex = folder / texture
    Image.fromarray(standin_texture()).save(tex, quality=95)
    return obj, tex
