"""assets/make_demo.py: it regenerates the committed demo byte for byte, and its checks
(run on its own output before it exits) pass there and catch a broken mesh."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

ASSETS = Path(__file__).resolve().parents[2] / "assets"


def _make_demo():
    spec = importlib.util.spec_from_file_location("make_demo", ASSETS / "make_demo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_make_demo_writes_the_committed_demo_and_its_checks_pass(tmp_path, capsys):
    assert _make_demo().main(["--out", str(tmp_path)]) == 0
    assert "all checks passed" in capsys.readouterr().out
    made = sorted(p.name for p in tmp_path.iterdir())
    assert made == sorted(p.name for p in (ASSETS / "demo").iterdir())
    for name in made:
        assert (tmp_path / name).read_bytes() == (ASSETS / "demo" / name).read_bytes(), name


def test_the_mesh_checks_catch_a_flipped_triangle_and_a_bad_uv():
    demo = _make_demo()
    cube = demo.make_cube()
    demo.check_mesh("cube", cube, (0.0, 1.0))
    flipped = cube.face_pos.copy()
    flipped[0] = flipped[0, [0, 2, 1]]
    with pytest.raises(AssertionError, match="not CCW"):
        demo.check_mesh("cube", dataclasses.replace(cube, face_pos=flipped), (0.0, 1.0))
    with pytest.raises(AssertionError, match="uv range"):
        demo.check_mesh("cube", dataclasses.replace(cube, uvs=cube.uvs * 2.0), (0.0, 1.0))
    sphere = demo.make_sphere(demo.SPHERE_STACKS, demo.SPHERE_SLICES)
    demo.check_sphere_tangent_space(sphere)
    mirrored = dataclasses.replace(sphere, uvs=np.c_[1.0 - sphere.uvs[:, 0], sphere.uvs[:, 1]])
    with pytest.raises(AssertionError):
        demo.check_sphere_tangent_space(mirrored)
