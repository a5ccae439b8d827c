"""``Mesh.from_arrays`` holds coordinates to the limit the OBJ reader holds them to
(rasterlab/limits.py ``MAX_COORDINATE``, docs/bad-input.md "a magnitude above 1e30"): a
value beyond it, in the positions, the uvs or the normals, raises RasterlabError naming the
argument (docs/contract.md §11: bad arrays raise RasterlabError naming the argument, never
a TypeError or IndexError); the limit itself is accepted, as in an OBJ file.
"""

from __future__ import annotations

import numpy as np
import pytest

from rasterlab import Mesh
from rasterlab.errors import RasterlabError
from rasterlab.io.obj import parse_obj_bytes
from rasterlab.limits import MAX_COORDINATE

POSITIONS = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
FACES = np.array([[0, 1, 2]])
UVS = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0]])
NORMALS = np.array([[0.0, 0.0, 1.0]] * 3)

ABOVE = [float(np.nextafter(MAX_COORDINATE, np.inf)), 2.0 * MAX_COORDINATE, 1e300,
         -2.0 * MAX_COORDINATE]


def _arrays(name: str, row: int, col: int, value: float) -> dict[str, np.ndarray]:
    arrays = {"positions": POSITIONS.copy(), "uvs": UVS.copy(), "normals": NORMALS.copy()}
    arrays[name][row, col] = value
    return arrays


@pytest.mark.parametrize("value", ABOVE, ids=["next-float", "twice", "1e300", "minus-twice"])
@pytest.mark.parametrize(("name", "row", "col"),
                         [("positions", 1, 0), ("positions", 2, 2), ("uvs", 2, 1),
                          ("normals", 0, 2)])
def test_a_coordinate_beyond_the_limit_is_refused_naming_the_argument(name, row, col, value):
    arrays = _arrays(name, row, col, value)
    with pytest.raises(RasterlabError) as info:
        Mesh.from_arrays(arrays["positions"], FACES, uvs=arrays["uvs"],
                         normals=arrays["normals"])
    message = str(info.value)
    assert f"{name}[{row}, {col}]" in message, message


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_float32_beyond_the_limit_is_refused(dtype):
    positions = POSITIONS.astype(dtype)
    positions[0, 1] = dtype(1e31)
    with pytest.raises(RasterlabError, match="positions"):
        Mesh.from_arrays(positions, FACES)


@pytest.mark.parametrize("value", [MAX_COORDINATE, -MAX_COORDINATE, 1e29])
def test_the_limit_itself_is_accepted(value):
    positions = POSITIONS.copy()
    positions[2, 0] = value
    mesh = Mesh.from_arrays(positions, FACES, uvs=UVS, normals=NORMALS)
    assert mesh.positions[2, 0] == value


@pytest.mark.parametrize("value", [MAX_COORDINATE, 2.0 * MAX_COORDINATE])
def test_the_same_limit_as_an_obj_file(value):
    # an OBJ file and the arrays agree on what is accepted
    text = f"v {value!r} 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".encode()
    try:
        parse_obj_bytes(text, "limit.obj")
        obj_ok = True
    except RasterlabError:
        obj_ok = False
    positions = POSITIONS.copy()
    positions[0] = (value, 0.0, 0.0)
    try:
        Mesh.from_arrays(positions, FACES)
        arrays_ok = True
    except RasterlabError:
        arrays_ok = False
    assert obj_ok == arrays_ok == (abs(value) <= MAX_COORDINATE)


def test_a_trimesh_beyond_the_limit_is_refused():
    trimesh = pytest.importorskip("trimesh")
    tm = trimesh.Trimesh(vertices=POSITIONS * 1e31, faces=FACES, process=False)
    with pytest.raises(RasterlabError, match="positions"):
        Mesh.from_trimesh(tm)
