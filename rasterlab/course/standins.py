"""Generated stand-ins for the course's model and texture (which cannot be shipped).

The course's lab 4 draws ``model_1.obj`` (a bunny with ``v``, ``vt``, ``vn`` and
``f v/vt/vn``, each stream its own index) textured with ``bunny-atlas.jpg``.
:func:`write_standin` writes a model with the course file's facts (``COURSE_MODEL``):
the same bounding box (x -0.0500..0.0500, y -0.000013..0.0990, z -0.0485..0.0289), the
same numbers of ``v``, ``vt``, ``vn`` and ``f`` lines, every face ``f v/vt/vn`` with three
different indices, and the same ``mtllib spoilers.mtl`` / ``usemtl Shiny_Plastic`` lines
naming a material library the course does not give; and an asymmetric texture under
those names. So the scenes of examples/course/, the tests and the conformance cases run
without the course's files, framed as they will be with them.

The surface is a bumpy closed ellipsoid (a UV sphere of ``RINGS`` x ``SEGMENTS`` plus two
poles) stretched to the box; the lines the faces do not use make up the counts (unused
``v`` repeat surface points, so lab 1's points look the same). Its ``vn`` are unit
directions with lengths 0.5..1.5 (as some exporters write them), so that a missing
normalisation shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: What the course's model_1.obj has (counted in the file): lines and bounding box.
COURSE_MODEL = {
    "v": 15258, "vt": 16323, "vn": 15248, "f": 30338,
    "min": (-0.0500, -0.000013, -0.0485), "max": (0.0500, 0.0990, 0.0289),
    "mtllib": "spoilers.mtl", "usemtl": "Shiny_Plastic",
}
RINGS, SEGMENTS = 77, 197  # 2 * 77 * 197 = 30,338 triangles, 77 * 197 + 2 vertices used


#: The small stand-in of :func:`standin_arrays` (the stand-in's shape before it had the
#: course model's box; tests cut it open).
CENTER = (-0.0168, 0.110, -0.0015)
RADIUS = 0.075


def standin_arrays(rings: int = 24, segments: int = 48):
    """A small bumpy sphere about ``CENTER``, one index for all three streams:
    (positions (P, 3), uvs (P, 2), normals (P, 3), faces (F, 3) 0-based),
    2 * segments * (rings - 1) triangles, counter-clockwise seen from outside (for tests
    that cut it open)."""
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


def _surface(rings: int, segments: int):
    """The bumpy ellipsoid stretched to COURSE_MODEL's box: positions (P, 3), unit
    directions (P, 3), (theta, phi) (P, 2) with P = rings * segments + 2 (north pole
    first, then ring by ring, then the south pole)."""
    th = np.concatenate([[0.0], np.repeat(np.linspace(0, np.pi, rings + 2)[1:-1], segments),
                         [np.pi]])
    ph = np.concatenate([[0.0], np.tile(np.arange(segments) * 2 * np.pi / segments, rings),
                         [0.0]])
    n = np.stack([np.sin(th) * np.sin(ph), np.cos(th), np.sin(th) * np.cos(ph)], -1)
    # a bunny-ish lump: a bigger bottom, a head leaning forward, bumps
    bump = (1.0 + 0.10 * np.sin(3.0 * th) * np.cos(2.0 * ph) + 0.04 * np.cos(5.0 * ph)
            + 0.08 * np.cos(th) * np.sin(ph))
    raw = n * bump[:, None]
    lo, hi = np.array(COURSE_MODEL["min"]), np.array(COURSE_MODEL["max"])
    pos = lo + (raw - raw.min(0)) / (raw.max(0) - raw.min(0)) * (hi - lo)
    return pos, n, np.stack([th, ph], -1)


def course_standin(rings: int = RINGS, segments: int = SEGMENTS):
    """The stand-in's streams and faces as they go into the file:
    (v (V, 3), vt (T, 2), vn (N, 3), faces (F, 3, 3) 0-based (v, vt, vn) per corner).
    With the defaults V, T, N, F are COURSE_MODEL's counts."""
    pos, n, angles = _surface(rings, segments)
    used = len(pos)
    north, south = 0, used - 1

    def ring(r, s):
        return 1 + r * segments + s % segments

    s = np.arange(segments)
    tris = [np.stack([np.full(segments, north), ring(0, s), ring(0, s + 1)], -1)]
    for r in range(rings - 1):
        a, b, c, d = ring(r, s), ring(r, s + 1), ring(r + 1, s), ring(r + 1, s + 1)
        tris += [np.stack([a, c, d], -1), np.stack([a, d, b], -1)]
    tris.append(np.stack([ring(rings - 1, s), np.full(segments, south),
                          ring(rings - 1, s + 1)], -1))
    pos_idx = np.concatenate(tris)
    # texture coordinates: a seam column (the last quad of a ring reaches column
    # `segments`) and one coordinate per pole triangle, as an unwrapped sphere has
    seg_of = np.concatenate([[0], np.tile(np.arange(segments), rings), [0]])
    ring_of = np.concatenate([[-1], np.repeat(np.arange(rings), segments), [rings]])
    n_grid = rings * (segments + 1)
    tri_seg = np.concatenate([s] + [s, s] * (rings - 1) + [s])[:, None]
    col = seg_of[pos_idx] + np.where((seg_of[pos_idx] == 0) & (tri_seg == segments - 1),
                                     segments, 0)
    uv_idx = np.where(ring_of[pos_idx] < 0, n_grid + tri_seg,
                      np.where(ring_of[pos_idx] >= rings, n_grid + segments + tri_seg,
                               ring_of[pos_idx] * (segments + 1) + col))
    rr = np.repeat(np.arange(rings), segments + 1)
    ss = np.tile(np.arange(segments + 1), rings)
    th_r = np.linspace(0, np.pi, rings + 2)[1:-1]
    grid_uv = np.stack([ss / segments, 1.0 - th_r[rr] / np.pi], -1)
    pole_uv = np.concatenate([np.stack([(s + 0.5) / segments, np.ones(segments)], -1),
                              np.stack([(s + 0.5) / segments, np.zeros(segments)], -1)])
    vt = np.concatenate([grid_uv, pole_uv])
    # orientation: counter-clockwise seen from outside (the labs' n = (v1 - v2) x (v1 - v0)
    # points outward)
    v0, v1, v2 = (pos[pos_idx[:, k]] for k in range(3))
    outward = np.einsum("ij,ij->i", np.cross(v1 - v0, v2 - v0),
                        (v0 + v1 + v2) / 3 - pos.mean(0))
    flip = outward < 0
    pos_idx[flip] = pos_idx[flip][:, ::-1]
    uv_idx[flip] = uv_idx[flip][:, ::-1]
    length = 1.0 + 0.5 * np.sin(7.0 * angles[:, 0] + 3.0 * angles[:, 1])
    vn = n * length[:, None]
    nrm_idx = pos_idx.copy()
    if (rings, segments) == (RINGS, SEGMENTS):  # pad to the course file's counts
        extra_v = COURSE_MODEL["v"] - used
        pos = np.concatenate([pos, pos[1:1 + extra_v]])
        extra_t = COURSE_MODEL["vt"] - len(vt)
        vt = np.concatenate([vt, vt[:extra_t][::-1]])
        extra_n = COURSE_MODEL["vn"] - len(vn)
        vn = np.concatenate([vn, vn[1:1 + extra_n]])
    faces = np.stack([pos_idx, uv_idx, nrm_idx], -1)
    return pos, vt, vn, faces


def standin_obj_text(rings: int = RINGS, segments: int = SEGMENTS) -> str:
    """The stand-in as OBJ text (``f v/vt/vn``, 1-based). The v lines run ring by ring;
    the vt lines run the other way and the vn lines start a third of the way round, so a
    corner's three indices differ, as in a real export."""
    pos, vt, vn, faces = course_standin(rings, segments)
    orders = [np.arange(len(pos)), np.arange(len(vt))[::-1],
              np.roll(np.arange(len(vn)), len(vn) // 3)]
    where = [np.argsort(o) for o in orders]  # old index -> line in the file
    lines = ["# rasterlab: a generated stand-in for the course's model_1.obj",
             f"mtllib {COURSE_MODEL['mtllib']}"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in pos[orders[0]]]
    lines += [f"vt {u:.9g} {v:.9g}" for u, v in vt[orders[1]]]
    lines += [f"vn {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vn[orders[2]]]
    lines.append(f"usemtl {COURSE_MODEL['usemtl']}")
    idx = np.stack([where[k][faces[:, :, k]] + 1 for k in range(3)], -1)
    lines += ["f " + " ".join(f"{a}/{b}/{c}" for a, b, c in row) for row in idx.tolist()]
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
                  texture: str = "bunny-atlas.jpg", rings: int = RINGS,
                  segments: int = SEGMENTS) -> tuple[Path, Path]:
    """Write the stand-in model and texture into ``folder``; returns their paths."""
    from PIL import Image

    folder = Path(folder)
    obj = folder / model
    obj.write_text(standin_obj_text(rings, segments), encoding="utf-8")
    tex = folder / texture
    Image.fromarray(standin_texture()).save(tex, quality=95)
    return obj, tex
