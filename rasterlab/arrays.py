"""Meshes built in memory (docs/contract.md §11): :meth:`Mesh.from_arrays
<rasterlab.mesh.Mesh.from_arrays>` and :meth:`Mesh.from_trimesh
<rasterlab.mesh.Mesh.from_trimesh>`, with every array checked.

A bad array (its shape, its dtype, a NaN or infinity, an index out of range) raises
:class:`~rasterlab.errors.RasterlabError` naming the argument, never a TypeError,
ValueError or IndexError. trimesh is optional (the ``bench`` extra): nothing here imports
it; :func:`trimesh_fields` reads a Trimesh's attributes.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_COORDINATE, MAX_PIXELS, MAX_SIDE


def _array(value: Any, name: str) -> np.ndarray:
    """``value`` as a numpy array, or a RasterlabError naming ``name``."""
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as e:  # ragged lists and the like
        raise RasterlabError(f"{name}: not an array ({e})") from None


def real_rows(value: Any, name: str, columns: int, rows: int | None = None) -> np.ndarray:
    """``value`` checked as an (n, columns) array of finite real numbers (any integer or
    float dtype; bool, complex, strings and objects are refused), |x| <= MAX_COORDINATE,
    with ``rows`` rows when given -> (n, columns) float64, a copy, read-only."""
    a = _array(value, name)
    want = f"({'n' if rows is None else rows}, {columns})"
    if a.ndim != 2 or a.shape[1] != columns or (rows is not None and a.shape[0] != rows):
        raise RasterlabError(f"{name} must have shape {want}, got {a.shape}")
    if a.dtype.kind not in "iuf":
        raise RasterlabError(f"{name} must hold real numbers (an integer or float dtype), "
                             f"got dtype {a.dtype}")
    out = np.array(a, dtype=np.float64)
    bad = ~np.isfinite(out) | (np.abs(out) > MAX_COORDINATE)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise RasterlabError(f"{name}[{r}, {c}] is {a[r, c].item()!r}: every value must be "
                             f"finite (and at most {MAX_COORDINATE:g} in size)")
    out.flags.writeable = False
    return out


def index_rows(value: Any, name: str, count: int, what: str) -> np.ndarray:
    """``value`` checked as an (m, 3) integer array of indices 0 .. count - 1 into ``what``
    (negative indices are out of range too) -> (m, 3) int32, read-only."""
    a = _array(value, name)
    if a.ndim != 2 or a.shape[1] != 3:
        raise RasterlabError(f"{name} must have shape (m, 3) (triangles), got {a.shape}")
    if a.dtype.kind not in "iu":
        raise RasterlabError(f"{name} must hold integers (an integer dtype), got dtype "
                             f"{a.dtype}")
    bad = (a < 0) | (a >= count)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise RasterlabError(f"{name}[{r}, {c}] = {int(a[r, c])} is out of range: {what} "
                             f"has {count} rows, so indices are 0 .. {count - 1}")
    out = a.astype(np.int32)
    out.flags.writeable = False
    return out


def texture_array(value: Any, name: str = "texture") -> np.ndarray:
    """An image in memory: a PIL image (any mode, converted to RGB) or an array (h, w)
    grey, (h, w, 3) RGB or (h, w, 4) RGBA (alpha dropped) of uint8, row 0 at the TOP as
    an image file is stored -> (h, w, 3) uint8, row 0 at the top, read-only."""
    if hasattr(value, "convert") and hasattr(value, "size"):  # a PIL image
        value = value.convert("RGB")
    a = _array(value, name)
    if a.ndim == 2:
        a = np.repeat(a[..., None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise RasterlabError(f"{name} must have shape (h, w), (h, w, 3) or (h, w, 4), got "
                             f"{np.shape(value)}")
    if a.dtype != np.uint8:
        raise RasterlabError(f"{name} must hold uint8 (0..255), got dtype {a.dtype}")
    h, w = a.shape[:2]
    if not (1 <= h <= MAX_SIDE and 1 <= w <= MAX_SIDE and h * w <= MAX_PIXELS):
        raise RasterlabError(f"{name} is {w}x{h}: 1 to {MAX_SIDE} texels per side and at "
                             f"most {MAX_PIXELS} in all")
    out = np.array(a[..., :3], order="C")  # a copy: never the caller's array
    out.flags.writeable = False
    return out


def mesh_fields(positions: Any, faces: Any, uvs: Any = None, normals: Any = None,
                texture: Any = None) -> dict[str, Any]:
    """The fields of the :class:`~rasterlab.mesh.Mesh` (keyword arguments) of
    ``positions`` (n, 3) float and triangles ``faces`` (m, 3) int
    (0-based, counter-clockwise seen from the front); optional per-vertex ``uvs`` (n, 2)
    (v up) and ``normals`` (n, 3) (any nonzero length; normalised when drawn), indexed by
    ``faces`` like the positions; optional ``texture``, an image in memory
    (:func:`texture_array`) drawn with the uvs as an OBJ's map_Kd is."""
    pos = real_rows(positions, "positions", 3)
    n = len(pos)
    face = index_rows(faces, "faces", n, "positions")
    none = np.full(face.shape, -1, np.int32)
    uv = np.zeros((0, 2))
    if uvs is not None:
        uv = real_rows(uvs, "uvs", 2, rows=n)
    nrm = np.zeros((0, 3))
    if normals is not None:
        nrm = real_rows(normals, "normals", 3, rows=n)
        zero = np.flatnonzero(~np.any(nrm != 0.0, axis=1))
        if zero.size:
            raise RasterlabError(f"normals[{zero[0]}] is the zero vector: a normal needs a "
                                 "direction")
    image = None
    if texture is not None:
        if uvs is None:
            raise RasterlabError("texture: a texture needs uvs (texture coordinates)")
        image = texture_array(texture, "texture")
    return dict(positions=pos, uvs=uv, normals=nrm, face_pos=face,
                face_uv=face if uvs is not None else none,
                face_nrm=face if normals is not None else none,
                face_mat=np.full(len(face), -1, np.int32), texture_image=image)


def _trimesh_texture(visual: Any) -> tuple[Any, Any]:
    """(uv or None, image or None) of a trimesh visual: a TextureVisuals' ``uv`` and its
    material's image (SimpleMaterial ``image``, PBRMaterial ``baseColorTexture``)."""
    if getattr(visual, "kind", None) != "texture":
        return None, None
    uv = getattr(visual, "uv", None)
    material = getattr(visual, "material", None)
    image = getattr(material, "image", None)
    if image is None:
        image = getattr(material, "baseColorTexture", None)
    return uv, (image if uv is not None else None)


def trimesh_fields(tm: Any, smooth: bool = True) -> dict[str, Any]:
    """The Mesh fields (:func:`mesh_fields`) of a ``trimesh.Trimesh``, as pyrender's
    ``Mesh.from_trimesh(tm, smooth=...)`` reads one: its vertices and faces; when its
    visual is a texture (``visual.kind == "texture"``), its per-vertex uv and the
    material's image; ``smooth=True``: trimesh's ``vertex_normals`` (the file's normals
    where it gave them, a ``vn`` of an OBJ; else trimesh's own average), interpolated
    across each face; ``smooth=False``: each face's corners take the face's normal
    (``face_normals``), so a box shows its flat sides whatever the shading. A
    trimesh.Scene is refused (pass ``scene.to_mesh()`` or one of its geometries)."""
    kind = type(tm).__name__
    if kind == "Scene" and hasattr(tm, "geometry"):
        raise RasterlabError("tm is a trimesh.Scene: pass one Trimesh (tm.to_mesh() joins "
                             "its geometries, or take one of tm.geometry.values())")
    if not (hasattr(tm, "vertices") and hasattr(tm, "faces")):
        raise RasterlabError(f"tm must be a trimesh.Trimesh (with vertices and faces), got "
                             f"{kind}")
    uv, image = _trimesh_texture(getattr(tm, "visual", None))
    if smooth:
        return mesh_fields(tm.vertices, tm.faces, uvs=uv, normals=_unit_rows(
            getattr(tm, "vertex_normals", None), len(tm.vertices)), texture=image)
    fields = mesh_fields(tm.vertices, tm.faces, uvs=uv, texture=image)
    m = len(fields["face_pos"])
    fields["normals"] = _unit_rows(getattr(tm, "face_normals", None), m)
    fields["face_nrm"] = np.repeat(np.arange(m, dtype=np.int32)[:, None], 3, axis=1)
    return fields


def _unit_rows(normals: Any, n: int) -> np.ndarray:
    """``normals`` (n, 3) as float64 with the zero rows (trimesh's for a degenerate face
    or a lone vertex) made +z, so that every normal has a direction; an empty (n, 3)
    of +z when trimesh gave none."""
    if normals is None:
        out = np.zeros((n, 3))
    else:
        out = np.array(real_rows(normals, "tm normals", 3, rows=n), dtype=np.float64)
    zero = ~np.any(out != 0.0, axis=1)
    out[zero] = (0.0, 0.0, 1.0)
    return out
