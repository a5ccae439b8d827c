"""rasterlab.io.obj: OBJ / MTL reading, on small files written here and on the real models."""

from __future__ import annotations

import codecs
import os
from pathlib import Path

import numpy as np
import pytest

from rasterlab.errors import RasterlabError
from rasterlab.io.obj import Material, load_obj, parse_obj_text
from rasterlab.mesh import Mesh
from rasterlab.paths import models_dir

TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def write(folder: Path, name: str, content: str | bytes) -> Path:
    path = folder / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def load_text(folder: Path, text: str | bytes, name: str = "m.obj") -> Mesh:
    return load_obj(write(folder, name, text))


# -- faces ------------------------------------------------------------------------------------


def test_index_form_v(tmp_path):
    mesh = load_text(tmp_path, TRI + "f 1 2 3\n")
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2]])
    np.testing.assert_array_equal(mesh.face_uv, [[-1, -1, -1]])
    np.testing.assert_array_equal(mesh.face_nrm, [[-1, -1, -1]])
    assert not mesh.has_uvs and not mesh.has_normals


def test_index_form_v_vt(tmp_path):
    mesh = load_text(tmp_path, TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/3 2/2 3/1\n")
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2]])
    np.testing.assert_array_equal(mesh.face_uv, [[2, 1, 0]])
    np.testing.assert_array_equal(mesh.face_nrm, [[-1, -1, -1]])
    assert mesh.has_uvs and not mesh.has_normals


def test_index_form_v_vn(tmp_path):
    mesh = load_text(tmp_path, TRI + "vn 0 0 1\nvn 0 1 0\nf 1//2 2//1 3//2\n")
    np.testing.assert_array_equal(mesh.face_uv, [[-1, -1, -1]])
    np.testing.assert_array_equal(mesh.face_nrm, [[1, 0, 1]])
    assert mesh.has_normals and not mesh.has_uvs


def test_separate_index_streams(tmp_path):
    text = TRI + "vt 0 0\nvt 1 0\nvt 0 1\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\nf 1/3/2 2/1/3 3/2/1\n"
    mesh = load_text(tmp_path, text)
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2]])
    np.testing.assert_array_equal(mesh.face_uv, [[2, 0, 1]])
    np.testing.assert_array_equal(mesh.face_nrm, [[1, 2, 0]])
    np.testing.assert_array_equal(mesh.uvs[mesh.face_uv[0]], [[0, 1], [0, 0], [1, 0]])
    np.testing.assert_array_equal(mesh.normals[mesh.face_nrm[0]], [[0, 1, 0], [0, 0, 1], [1, 0, 0]])


def test_negative_indices_count_back_from_lines_read_so_far(tmp_path):
    text = TRI + "vt 0 0\nvt 1 1\nf -3/-1 -2/-2 -1/-1\nv 5 5 5\nvt 0.5 0.5\nf -1/-1 -4/-3 -3/-2\n"
    mesh = load_text(tmp_path, text)
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2], [3, 0, 1]])
    np.testing.assert_array_equal(mesh.face_uv, [[1, 0, 1], [2, 0, 1]])


def test_ngon_triangulated_as_fan(tmp_path):
    verts = "".join(f"v {np.cos(a):.6f} {np.sin(a):.6f} 0\n" for a in np.linspace(0, 5, 5))
    mesh = load_text(tmp_path, verts + "vt 0 0\nvt 1 0\nf 2/1 3/2 4/1 5/2 1/1\nf 1/1 2/2 3/1 4/2\n")
    np.testing.assert_array_equal(
        mesh.face_pos, [[1, 2, 3], [1, 3, 4], [1, 4, 0], [0, 1, 2], [0, 2, 3]]
    )
    np.testing.assert_array_equal(mesh.face_uv[:3], [[0, 1, 0], [0, 0, 1], [0, 1, 0]])


def test_faces_without_vt_in_a_file_with_vt(tmp_path):
    mesh = load_text(tmp_path, TRI + "vt 0 0\nf 1/1 2/1 3/1\nf 3 2 1\n")
    np.testing.assert_array_equal(mesh.face_uv, [[0, 0, 0], [-1, -1, -1]])
    assert not mesh.has_uvs


def test_short_faces_skipped_with_one_warning(tmp_path):
    mesh = load_text(tmp_path, TRI + "f 1 2\nf 1\nf 1 2 3\n")
    assert len(mesh.face_pos) == 1
    assert len(mesh.warnings) == 1 and "2 faces with fewer than 3 vertices" in mesh.warnings[0]


# -- vertex data ------------------------------------------------------------------------------


def test_vt_with_one_two_three_values(tmp_path):
    mesh = load_text(tmp_path, TRI + "vt 0.25\nvt 0.5 0.75\nvt 0.1 0.2 0.3\nf 1/1 2/2 3/3\n")
    np.testing.assert_array_equal(mesh.uvs, [[0.25, 0.0], [0.5, 0.75], [0.1, 0.2]])


def test_w_and_vertex_colors_dropped(tmp_path):
    mesh = load_text(tmp_path, "v 1 2 3 4\nv 4 5 6 0.1 0.2 0.3\nv 7 8 9\nf 1 2 3\n")
    np.testing.assert_array_equal(mesh.positions, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])


def test_normals_kept_as_written(tmp_path):
    mesh = load_text(tmp_path, TRI + "vn 0 0 2\nf 1//1 2//1 3//1\n")
    np.testing.assert_array_equal(mesh.normals, [[0, 0, 2]])


def test_dtypes_and_empty_shapes(tmp_path):
    mesh = load_text(tmp_path, TRI + "f 1 2 3\n")
    assert mesh.positions.dtype == np.float64 and mesh.positions.shape == (3, 3)
    assert mesh.uvs.dtype == np.float64 and mesh.uvs.shape == (0, 2)
    assert mesh.normals.dtype == np.float64 and mesh.normals.shape == (0, 3)
    for arr in (mesh.face_pos, mesh.face_uv, mesh.face_nrm):
        assert arr.dtype == np.int32 and arr.shape == (1, 3)
    assert mesh.face_mat.dtype == np.int32 and mesh.face_mat.shape == (1,)
    np.testing.assert_array_equal(mesh.face_mat, [-1])
    assert mesh.materials == () and mesh.warnings == ()
    assert mesh.source == tmp_path / "m.obj"


# -- text format ------------------------------------------------------------------------------


def test_crlf_bom_utf16_tabs_comments(tmp_path):
    plain = TRI + "f 1 2 3\n"
    ref = load_text(tmp_path, plain)
    variants = {
        "crlf": plain.replace("\n", "\r\n").encode(),
        "bom": codecs.BOM_UTF8 + plain.encode(),
        "utf16": plain.encode("utf-16"),
        "utf16be": codecs.BOM_UTF16_BE + plain.encode("utf-16-be"),
        "tabs": b"v\t0 0\t\t0\n  v 1   0 0\nv 0 1 0   \n\tf 1\t2 3",
        "comments": b"# hi\nv 0 0 0 # a\nv 1 0 0#b\n\n#\nv 0 1 0\nf 1 2 3 # c\n",
    }
    for name, data in variants.items():
        mesh = load_text(tmp_path, data, f"{name}.obj")
        np.testing.assert_array_equal(mesh.positions, ref.positions, err_msg=name)
        np.testing.assert_array_equal(mesh.face_pos, ref.face_pos, err_msg=name)
        assert mesh.warnings == (), name


def test_number_forms(tmp_path):
    mesh = load_text(tmp_path, "v 1e-3 .5 -0\nv +2. 1E+2 -.25\nv 3 0 0\nf 1 2 3\n")
    np.testing.assert_array_equal(mesh.positions[:2], [[1e-3, 0.5, -0.0], [2.0, 100.0, -0.25]])


def test_parse_obj_text_matches_load_obj(tmp_path):
    text = TRI + "vt 0 0\nf 1/1 2/1 3/1\n"
    a = parse_obj_text(text, tmp_path / "x.obj")
    b = load_text(tmp_path, text, "x.obj")
    np.testing.assert_array_equal(a.face_uv, b.face_uv)
    assert a.source == b.source


def test_ignored_elements_warn_once_per_kind(tmp_path):
    text = "o a\ng b\ns 1\n" + TRI + "l 1 2\nl 2 3\np 1\nfoo 1\nfoo 2\nbar\nf 1 2 3\n"
    mesh = load_text(tmp_path, text)
    assert len(mesh.warnings) == 4
    assert any("2 line elements (l) ignored" in w for w in mesh.warnings)
    assert any("1 point elements (p) ignored" in w for w in mesh.warnings)
    assert any("'foo'" in w and "2 lines" in w for w in mesh.warnings)


# -- errors ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "reason", "line"),
    [
        (TRI + "f 0 1 2\n", "index 0", 4),
        (TRI + "f 1 2 3\n\nf 1 2 7\n", "position index out of range", 6),
        (TRI + "f -1 -2 -4\n", "out of range", 4),
        (TRI + "vt 0 0\nf 1/1 2/2 3/1\n", "texture index out of range", 5),
        (TRI + "vt 0 0\nf 1/1 2 3/1\n", "without texture coordinates", 5),
        (TRI + "f 1 a 3\n", "malformed position index", 4),
        ("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "non-finite", 2),
        ("v 0 0 0\nv 0 inf 0\nv 0 1 0\nf 1 2 3\n", "non-finite", 2),
        ("v 0 0 0\nv 0 0 1e40\nv 0 1 0\nf 1 2 3\n", "too large", 2),
        ("v 0 0 0\nv 0 0 1..0\nv 0 1 0\nf 1 2 3\n", "malformed number", 2),
        ("v 0 0 0\nv 0 0\nv 0 1 0\nf 1 2 3\n", "'v' needs", 2),
        (TRI + "vn 0 0\nf 1//1 2//1 3//1\n", "'vn' needs 3", 4),
        (TRI, "no faces", None),
        ("", "no faces", None),
    ],
)
def test_errors_name_file_and_line(tmp_path, text, reason, line):
    path = write(tmp_path, "bad.obj", text)
    with pytest.raises(RasterlabError) as info:
        load_obj(path)
    assert reason in info.value.reason
    assert info.value.line == line
    assert info.value.file == str(path)
    assert str(path) in str(info.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(RasterlabError, match="not found"):
        load_obj(tmp_path / "nope.obj")
    with pytest.raises(RasterlabError, match="directory"):
        load_obj(tmp_path)


def test_undecodable_bytes_name_the_line(tmp_path):
    path = write(
        tmp_path, "latin.obj", b"v 0 0 0\r\nv 1 0 0\r\n# caf\xe9\r\nv 0 1 0\r\nf 1 2 3\r\n"
    )
    with pytest.raises(RasterlabError) as info:
        load_obj(path)
    assert info.value.line == 3 and "UTF-8" in info.value.reason


# -- materials ---------------------------------------------------------------------------------


def test_mtllib_usemtl_kd_map_kd(tmp_path):
    write(tmp_path, "tex.png", b"\x89PNG")
    write(tmp_path, "m.mtl", "newmtl red\nKd 1 0 0\nnewmtl tex\nKd 0.5 0.25 1\nmap_Kd tex.png\n")
    text = "mtllib m.mtl\n" + TRI + "f 1 2 3\nusemtl tex\nf 1 2 3\nusemtl red\nf 1 2 3\nf 1 2 3\n"
    mesh = load_text(tmp_path, text)
    assert mesh.materials == (
        Material("tex", (0.5, 0.25, 1.0), tmp_path / "tex.png"),
        Material("red", (1.0, 0.0, 0.0), None),
    )
    np.testing.assert_array_equal(mesh.face_mat, [-1, 0, 1, 1])
    assert mesh.texture_path == tmp_path / "tex.png"
    assert mesh.warnings == ()


def test_map_kd_options_and_relative_folder(tmp_path):
    (tmp_path / "mats").mkdir()
    (tmp_path / "mats" / "img").mkdir()
    write(tmp_path / "mats" / "img", "wood.png", b"x")
    write(
        tmp_path / "mats", "a.mtl", "newmtl wood\nmap_Kd -s 1 1 1 -o 0 0 0 -clamp on img/wood.png\n"
    )
    mesh = load_text(tmp_path, "mtllib mats/a.mtl\nusemtl wood\n" + TRI + "f 1 2 3\n")
    assert mesh.texture_path == tmp_path / "mats" / "img" / "wood.png"
    assert mesh.texture_path.is_absolute()
    assert mesh.materials[0].kd == (1.0, 1.0, 1.0)


def test_names_with_spaces(tmp_path):
    write(tmp_path, "my wood.png", b"x")
    write(tmp_path, "my lib.mtl", "newmtl dark wood\nKd 0.2\nmap_Kd -bm 1 my wood.png\n")
    mesh = load_text(tmp_path, "mtllib my lib.mtl\nusemtl dark wood\n" + TRI + "f 1 2 3\n")
    assert mesh.materials[0].name == "dark wood"
    assert mesh.materials[0].kd == (0.2, 0.2, 0.2)
    assert mesh.texture_path == tmp_path / "my wood.png"


def test_several_mtllib_and_midfile(tmp_path):
    write(tmp_path, "a.mtl", "newmtl a\nKd 1 0 0\n")
    write(tmp_path, "b.mtl", "newmtl b\nKd 0 1 0\nnewmtl a\nKd 0 0 1\n")
    write(tmp_path, "c.mtl", "newmtl c\nKd 0 0 1\n")
    text = "mtllib a.mtl b.mtl\n" + TRI + "usemtl c\nf 1 2 3\nusemtl a\nf 1 2 3\nmtllib c.mtl\n"
    mesh = load_text(tmp_path, text)
    assert [m.name for m in mesh.materials] == ["c", "a"]
    assert mesh.materials[1].kd == (1.0, 0.0, 0.0)  # the first definition wins
    assert len(mesh.warnings) == 1 and "'a'" in mesh.warnings[0]


def test_missing_mtl_is_a_warning(tmp_path):
    mesh = load_text(tmp_path, "mtllib gone.mtl\nusemtl m\n" + TRI + "f 1 2 3\n")
    assert len(mesh.warnings) == 2
    assert "gone.mtl" in mesh.warnings[0] and "not found" in mesh.warnings[0]
    assert "'m'" in mesh.warnings[1]
    assert mesh.materials == (Material("m"),)
    np.testing.assert_array_equal(mesh.face_mat, [0])


def test_missing_texture_is_kept_with_a_warning(tmp_path):
    write(tmp_path, "m.mtl", "newmtl m\nmap_Kd -s 2 2 gone.png\n")
    mesh = load_text(tmp_path, "mtllib m.mtl\nusemtl m\n" + TRI + "f 1 2 3\n")
    assert mesh.texture_path == tmp_path / "gone.png"
    assert len(mesh.warnings) == 1 and "gone.png" in mesh.warnings[0]


def test_bad_kd_names_the_mtl_line(tmp_path):
    mtl = write(tmp_path, "m.mtl", "newmtl m\n\nKd 1 zero 0\n")
    with pytest.raises(RasterlabError) as info:
        load_text(tmp_path, "mtllib m.mtl\nusemtl m\n" + TRI + "f 1 2 3\n")
    assert info.value.file == str(mtl) and info.value.line == 3


# -- the real models ----------------------------------------------------------------------------

MODEL_FILES = [
    "african_head/african_head.obj",
    "african_head/african_head_eye_inner.obj",
    "african_head/african_head_eye_outer.obj",
    "blub/blub_control_mesh.obj",
    "blub/blub_quadrangulated.obj",
    "blub/blub_triangulated.obj",
    "bob/bob_tri.obj",
    "spot/spot.obj",
    "spot/spot_control_mesh.obj",
    "spot/spot_quadrangulated.obj",
    "spot/spot_triangulated.obj",
]


def models_root() -> Path:
    """The real models' folder (``rasterlab.paths.models_dir``: RASTERLAB_MODELS, else
    ../shared/models beside the checkout); skips, or fails under RASTERLAB_REQUIRE_MODELS=1,
    when there is none."""
    root = models_dir()
    if root is None:
        if os.environ.get("RASTERLAB_REQUIRE_MODELS") == "1":
            pytest.fail("the real models are missing and RASTERLAB_REQUIRE_MODELS=1")
        pytest.skip("no real models (../shared/models or RASTERLAB_MODELS)")
    return root


def model(rel: str) -> Path:
    path = models_root() / rel
    if not path.is_file():
        if os.environ.get("RASTERLAB_REQUIRE_MODELS") == "1":
            pytest.fail(f"{path} is missing and RASTERLAB_REQUIRE_MODELS=1")
        pytest.skip(f"{path} not present")
    return path


def test_model_list_is_complete():
    root = models_root()
    on_disk = sorted(str(p.relative_to(root)) for p in root.glob("*/*.obj"))
    assert on_disk == MODEL_FILES


def test_models_come_from_rasterlab_models(tmp_path, monkeypatch):
    """RASTERLAB_MODELS names the folder the real-model tests read."""
    (tmp_path / "spot").mkdir()
    (tmp_path / "spot" / "spot.obj").write_text(TRI + "f 1 2 3\n")
    monkeypatch.setenv("RASTERLAB_MODELS", str(tmp_path))
    assert model("spot/spot.obj") == tmp_path.resolve() / "spot" / "spot.obj"


def count_lines(path: Path) -> dict[str, int]:
    """Independent count: element lines and fan triangles (sum of n - 2 over faces)."""
    counts = {"v": 0, "vt": 0, "vn": 0, "tris": 0}
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] in ("v", "vt", "vn"):
            counts[parts[0]] += 1
        elif parts[0] == "f":
            counts["tris"] += len(parts) - 3
    return counts


@pytest.mark.parametrize("rel", MODEL_FILES)
def test_real_model_counts(rel: str):
    path = model(rel)
    mesh = load_obj(path)
    counts = count_lines(path)
    assert mesh.positions.shape == (counts["v"], 3)
    assert mesh.uvs.shape == (counts["vt"], 2)
    assert mesh.normals.shape == (counts["vn"], 3)
    assert mesh.face_pos.shape == (counts["tris"], 3)
    assert mesh.has_uvs
    assert mesh.has_normals == (counts["vn"] > 0)
    assert mesh.warnings == ()
    assert np.isfinite(mesh.positions).all()


def test_spot_texture_from_mtl():
    mesh = load_obj(model("spot/spot.obj"))
    assert mesh.texture_path is not None
    assert mesh.texture_path.name == "spot_texture.png"
    assert mesh.texture_path.samefile(models_root() / "spot" / "spot_texture.png")
    assert [m.name for m in mesh.materials] == ["initialShadingGroup"]
    assert (mesh.face_mat == 0).all()


def test_bob_midfile_mtllib_resolves_texture():
    mesh = load_obj(model("bob/bob_tri.obj"))
    assert mesh.texture_path is not None
    assert mesh.texture_path.samefile(models_root() / "bob" / "bob_diffuse.png")
    assert (mesh.face_mat == 0).all()
    assert len(mesh.face_pos) == 10688


def test_african_head_vt_with_three_values():
    path = model("african_head/african_head.obj")
    mesh = load_obj(path)
    first_vt = next(line for line in path.read_text().splitlines() if line.startswith("vt "))
    u, v, w = (float(x) for x in first_vt.split()[1:])
    np.testing.assert_array_equal(mesh.uvs[0], [u, v])
    assert mesh.texture_path is None
    assert len(mesh.face_pos) == 2492


# -- the fast path while the install compiles it ----------------------------------------------


def test_auto_reads_with_the_general_parser_while_the_install_compiles_the_fast_path(
        tmp_path, monkeypatch):
    """While ``pip install`` compiles the kernels (its whole lock held) and has not yet
    written the fast path's, "auto" reads with the general parser instead of compiling the
    fast path beside it: the same mesh. "fast" still takes the fast path, and so do "auto"
    once the fast path's kernels are there, with no compile running, and the build itself."""
    from rasterlab import build_lock, kernel_cache
    from rasterlab.io import obj_fast

    path = write(tmp_path, "m.obj", TRI + "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1\n")
    scans = []
    scan = obj_fast.scan_bytes
    monkeypatch.setattr(obj_fast, "scan_bytes", lambda data, *a: scans.append(1) or scan(data, *a))
    compiling_now = {"held": False, "holds": False}
    monkeypatch.setattr(build_lock, "held", lambda p: compiling_now["held"]
                        and p.name == build_lock.WHOLE_NAME
                        and p.parent == Path(kernel_cache.__file__).resolve().parent)
    waits = []
    monkeypatch.setattr(kernel_cache, "holds", lambda d, wait=True: waits.append(wait) or (
        compiling_now["holds"] and d is obj_fast._parse_chunk))
    monkeypatch.delenv(kernel_cache.BUILD_ENV, raising=False)

    def read(parser="auto"):
        scans.clear()
        mesh = load_obj(path, parser=parser)
        return mesh, len(scans)

    fast, n = read()  # no compile running: the fast path (numba is loaded here)
    assert n == 1 and not kernel_cache.install_compiling(obj_fast._parse_chunk)
    compiling_now["held"] = True
    assert kernel_cache.install_compiling(obj_fast._parse_chunk)
    general, n = read()
    assert n == 0
    for name in ("positions", "uvs", "normals", "face_pos", "face_uv", "face_nrm"):
        np.testing.assert_array_equal(getattr(general, name), getattr(fast, name))
    assert read("fast")[1] == 1
    monkeypatch.setenv(kernel_cache.BUILD_ENV, "1")  # the build compiles it, never declines
    assert not kernel_cache.install_compiling(obj_fast._parse_chunk) and read()[1] == 1
    monkeypatch.delenv(kernel_cache.BUILD_ENV)
    compiling_now["holds"] = True  # the build has written the fast path's kernels
    assert not kernel_cache.install_compiling(obj_fast._parse_chunk) and read()[1] == 1
    # it looks at what the index holds now: a render reads its files while the build
    # compiles the kernels it waits for afterwards
    assert waits and not any(waits)
