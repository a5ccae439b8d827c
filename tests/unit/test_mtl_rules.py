"""Two rules of the MTL reader (docs/bad-input.md, rasterlab/io/mtl.py, docs/conventions.md
"MTL"):

- a material defined twice is a warning and the FIRST definition wins: in one file, and
  across the libraries of one OBJ;
- a ``map_Ks`` naming a file that does not exist is a warning naming the image, and the
  object is drawn as without it (as a missing ``map_Kd`` is drawn without a texture): no
  error, and no ks = 1 of "a map_Ks without any Ks" either.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rasterlab.cli import main
from rasterlab.io.mtl import parse_mtl
from rasterlab.io.obj import load_obj

QUAD = """v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl m
f 1/1/1 2/2/1 3/3/1
f 1/1/1 3/3/1 4/4/1
"""


def _obj(folder: Path, mtl: str, name: str = "quad", libs: tuple[str, ...] = ()) -> Path:
    libs = libs or (f"{name}.mtl",)
    (folder / f"{name}.mtl").write_text(mtl, encoding="utf-8")
    path = folder / f"{name}.obj"
    path.write_text(f"mtllib {' '.join(libs)}\n" + QUAD, encoding="utf-8")
    return path


# ------------------------------------------------------------------ a material defined twice


def test_the_first_of_two_definitions_in_one_file_wins(tmp_path):
    warn: list[str] = []
    text = "newmtl m\nKd 1 0 0\nNs 10\n\nnewmtl other\nKd 0 0 1\n\nnewmtl m\nKd 0 1 0\nNs 99\n"
    found = parse_mtl(text, tmp_path / "a.mtl", warn)
    assert set(found) == {"m", "other"}
    assert found["m"].kd == (1.0, 0.0, 0.0) and found["m"].ns == 10.0
    assert found["other"].kd == (0.0, 0.0, 1.0)
    assert any("'m'" in w and "twice" in w for w in warn), warn


def test_the_first_definition_wins_even_when_the_second_is_the_last_block(tmp_path):
    warn: list[str] = []
    found = parse_mtl("newmtl m\nKd 0.2 0.3 0.4\nnewmtl m\nKd 0.9 0.9 0.9\nKs 1 1 1\n",
                      tmp_path / "a.mtl", warn)
    assert found["m"].kd == (0.2, 0.3, 0.4) and found["m"].ks is None
    assert len(warn) == 1


def test_an_obj_draws_the_first_definition(tmp_path):
    path = _obj(tmp_path, "newmtl m\nKd 1 0 0\nnewmtl m\nKd 0 1 0\n")
    mesh = load_obj(path)
    used = [m for m in mesh.materials if m.name == "m"]
    assert used and used[0].kd == (1.0, 0.0, 0.0)
    assert any("twice" in w for w in mesh.warnings), mesh.warnings


def test_across_libraries_the_first_library_wins(tmp_path):
    (tmp_path / "second.mtl").write_text("newmtl m\nKd 0 1 0\n", encoding="utf-8")
    path = _obj(tmp_path, "newmtl m\nKd 1 0 0\n", libs=("quad.mtl", "second.mtl"))
    mesh = load_obj(path)
    assert [m.kd for m in mesh.materials if m.name == "m"] == [(1.0, 0.0, 0.0)]
    assert any("'m'" in w for w in mesh.warnings), mesh.warnings


def test_render_uses_the_first_definition(tmp_path, capsys):
    # an untextured object is drawn in its MTL's Kd: red, not the second block's green
    path = _obj(tmp_path, "newmtl m\nKd 1 0 0\nnewmtl m\nKd 0 1 0\n")
    out = tmp_path / "r.png"
    assert main(["render", str(path), "-o", str(out), "--size", "24x20"]) == 0
    assert "twice" in capsys.readouterr().err
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    drawn = img.max(axis=2) > 0
    assert drawn.mean() > 0.2
    assert (img[drawn][:, 0] > 0).all() and (img[drawn][:, 1] == 0).all()


# ------------------------------------------------------------------ a missing map_Ks


def test_a_missing_map_ks_is_a_warning_naming_it_and_is_dropped(tmp_path):
    warn: list[str] = []
    found = parse_mtl("newmtl m\nKs 0.5 0.5 0.5\nmap_Ks -s 1 1 1 gone-spec.png\n",
                      tmp_path / "a.mtl", warn)
    assert found["m"].map_ks is None  # drawn without it
    assert found["m"].ks == (0.5, 0.5, 0.5)  # the rest of the block is kept
    assert len(warn) == 1 and "gone-spec.png" in warn[0], warn


def test_an_existing_map_ks_is_kept(tmp_path):
    # the other side of the rule: the map is read when it is there
    Image.fromarray(np.full((4, 4, 3), 128, np.uint8)).save(tmp_path / "spec.png")
    warn: list[str] = []
    found = parse_mtl("newmtl m\nmap_Ks spec.png\n", tmp_path / "a.mtl", warn)
    assert found["m"].map_ks is not None and Path(found["m"].map_ks).name == "spec.png"
    assert Path(found["m"].map_ks).is_absolute() and warn == []


@pytest.mark.parametrize("ks", ["", "Ks 0.4 0.4 0.4\n"], ids=["no-Ks", "Ks"])
def test_an_object_with_a_missing_map_ks_draws_as_without_it(tmp_path, capsys, ks):
    # a missing map_Kd: drawn without the texture; a missing map_Ks: drawn without the
    # specular map (and without Ks, no highlight: not the ks = 1 of a map_Ks alone)
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    missing = _obj(a, f"newmtl m\nKd 0.8 0.8 0.8\n{ks}Ns 8\nmap_Ks nowhere/spec.png\n")
    plain = _obj(b, f"newmtl m\nKd 0.8 0.8 0.8\n{ks}Ns 8\n")
    images = []
    for path, folder in ((missing, a), (plain, b)):
        out = folder / "r.png"
        code = main(["render", str(path), "-o", str(out), "--size", "32x24",
                     "--light", "0.3,-0.2,-1"])
        err = capsys.readouterr().err
        assert code == 0, err
        assert ("spec.png" in err) == (path is missing), err  # the warning names it
        images.append(np.asarray(Image.open(out).convert("RGB")))
    assert images[0].max() > 0
    assert np.array_equal(images[0], images[1])


def test_prepare_gives_a_missing_map_ks_no_specular_map(tmp_path):
    from rasterlab import load_scene
    from rasterlab.prepare import prepare_scene

    _obj(tmp_path, "newmtl m\nKd 0.8 0.8 0.8\nmap_Ks nowhere.png\n")
    (tmp_path / "s.toml").write_text('[[object]]\nmesh = "quad.obj"\n', encoding="utf-8")
    prepared = prepare_scene(load_scene(tmp_path / "s.toml"))
    info = prepared.objects[0]
    assert info.specular_map is None
    assert np.array_equal(info.specular, np.zeros(3, np.float32))
