"""The OBJ corpus in tests/data/obj (odd files that load, broken files that must fail with a
RasterlabError naming the line), and property tests: no input text or bytes makes the loader
raise anything but RasterlabError, and the compiled fast path (rasterlab/io/obj_fast.py) gives
exactly the general parser's mesh or error on every corpus file, on generated files with
every index form and number form, and on random text.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rasterlab.errors import RasterlabError
from rasterlab.io import obj_fast
from rasterlab.io.obj import load_obj, parse_obj_bytes, parse_obj_text
from rasterlab.mesh import Mesh

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

CORPUS = Path(__file__).resolve().parents[1] / "data" / "obj"
EXPECTED = tomllib.loads((CORPUS / "EXPECTED.toml").read_text(encoding="utf-8"))
SUPPORT = set(EXPECTED.pop("support"))
CASES = sorted(EXPECTED)


def test_every_file_is_listed():
    on_disk = {p.name for p in CORPUS.iterdir()} - {"EXPECTED.toml"}
    assert on_disk == set(CASES) | SUPPORT
    assert all(name.endswith(".obj") for name in CASES)
    assert len(CASES) >= 30


def test_corpus_has_both_kinds():
    loads = [n for n in CASES if "faces" in EXPECTED[n]]
    fails = [n for n in CASES if "error" in EXPECTED[n]]
    assert len(loads) >= 15 and len(fails) >= 15
    assert len(loads) + len(fails) == len(CASES)


def _check_mesh(mesh: Mesh) -> None:
    assert mesh.positions.dtype == np.float64 and mesh.positions.shape[1:] == (3,)
    assert mesh.uvs.dtype == np.float64 and mesh.uvs.shape[1:] == (2,)
    assert mesh.normals.dtype == np.float64 and mesh.normals.shape[1:] == (3,)
    f = len(mesh.face_pos)
    for arr in (mesh.face_pos, mesh.face_uv, mesh.face_nrm):
        assert arr.dtype == np.int32 and arr.shape == (f, 3)
    assert mesh.face_mat.dtype == np.int32 and mesh.face_mat.shape == (f,)
    assert mesh.face_pos.min() >= 0 and mesh.face_pos.max() < len(mesh.positions)
    assert mesh.face_uv.max() < len(mesh.uvs) and mesh.face_uv.min() >= -1
    assert mesh.face_nrm.max() < len(mesh.normals) and mesh.face_nrm.min() >= -1
    assert mesh.face_mat.min() >= -1 and mesh.face_mat.max() < len(mesh.materials)
    assert np.isfinite(mesh.positions).all()
    assert isinstance(mesh.warnings, tuple) and all(isinstance(w, str) for w in mesh.warnings)


@pytest.mark.parametrize("parser", ["general", "fast"])
@pytest.mark.parametrize("name", CASES)
def test_corpus_file(name: str, parser: str):
    exp = EXPECTED[name]
    path = CORPUS / name
    if "faces" in exp:
        mesh = load_obj(path, parser=parser)
        _check_mesh(mesh)
        assert len(mesh.face_pos) == exp["faces"]
        assert len(mesh.warnings) == exp["warnings"], mesh.warnings
    else:
        with pytest.raises(RasterlabError) as info:
            load_obj(path, parser=parser)
        err = info.value
        assert exp["error"] in err.reason
        assert err.line == exp.get("line")
        assert Path(err.file).name == exp.get("file", name)


@pytest.mark.parametrize("name", CASES)
def test_corpus_parsers_agree(name: str):
    """The fast path and the general parser give the same mesh (arrays byte for byte,
    materials, warnings) or the same error (reason, line, file)."""
    path = CORPUS / name
    assert _outcome(lambda: load_obj(path, parser="fast")) == _outcome(
        lambda: load_obj(path, parser="general"))


# The loadable corpus files the fast path hands to the general parser, and why.
DECLINED = {
    "continuation.obj": "a backslash (continuation lines)",
    "cr_only.obj": "CR line ends",
    "empty_fields.obj": "empty trailing index fields (1/ 1// 1/2/)",
    "utf16_be_bom.obj": "not UTF-8",
    "utf16_le_bom.obj": "not UTF-8",
    "utf16_le_nobom.obj": "not UTF-8",
}


@pytest.mark.parametrize("name", [n for n in CASES if "faces" in EXPECTED[n]])
def test_fast_path_reads_what_it_should(name: str):
    """The fast path itself reads every loadable corpus file but the listed ones (so the
    agreement above is not the general parser agreeing with itself)."""
    took = obj_fast.scan_bytes((CORPUS / name).read_bytes()) is not None
    assert took == (name not in DECLINED), DECLINED.get(name, "should be read by the fast path")


@pytest.mark.parametrize("name", [n for n in CASES if "error" in EXPECTED[n]
                                  and EXPECTED[n].get("file", n) == n])
def test_fast_path_declines_every_broken_file(name: str):
    """(Files whose error is in their MTL are read by the fast path: the MTL's reader,
    shared by both, gives the error.)"""
    assert obj_fast.scan_bytes((CORPUS / name).read_bytes()) is None


# -- a few corpus files checked in detail -------------------------------------------------------


def test_w_component_dropped_not_divided():
    mesh = load_obj(CORPUS / "w_component.obj")
    np.testing.assert_array_equal(mesh.positions, [[0, 0, 0], [2, 0, 0], [0, 2, 0]])


def test_number_forms_values():
    mesh = load_obj(CORPUS / "number_forms.obj")
    np.testing.assert_array_equal(mesh.positions[0], [1e-3, 0.5, 0.0])
    np.testing.assert_array_equal(mesh.positions[1], [1.0, 100.0, -0.25])
    assert np.signbit(mesh.positions[0, 2])  # -0 stays -0


def test_encodings_give_the_same_mesh():
    ref = load_obj(CORPUS / "crlf.obj")
    for name in (
        "bom_utf8.obj",
        "utf16_le_bom.obj",
        "utf16_be_bom.obj",
        "utf16_le_nobom.obj",
        "cr_only.obj",
        "no_trailing_newline.obj",
        "utf8_names.obj",
    ):
        mesh = load_obj(CORPUS / name)
        np.testing.assert_array_equal(mesh.positions, ref.positions, err_msg=name)
        np.testing.assert_array_equal(mesh.face_pos, ref.face_pos, err_msg=name)


def test_degenerate_triangles_kept():
    mesh = load_obj(CORPUS / "degenerate.obj")
    np.testing.assert_array_equal(mesh.face_pos, [[0, 0, 1], [0, 1, 3], [2, 2, 2]])


def test_negative_indices_relative_to_lines_above():
    mesh = load_obj(CORPUS / "negative_indices.obj")
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2], [1, 3, 2]])


def test_continuation_lines():
    mesh = load_obj(CORPUS / "continuation.obj")
    np.testing.assert_array_equal(mesh.positions[1], [1, 0, 0])
    np.testing.assert_array_equal(mesh.face_pos, [[0, 1, 2]])


def test_empty_fields_are_absent():
    mesh = load_obj(CORPUS / "empty_fields.obj")
    np.testing.assert_array_equal(mesh.face_uv, [[-1, -1, -1], [-1, -1, -1], [0, 0, 0]])
    assert (mesh.face_nrm == -1).all()


def test_midfile_mtllib_and_names_with_spaces():
    mesh = load_obj(CORPUS / "mtllib_midfile.obj")
    assert [m.name for m in mesh.materials] == ["blue", "red paint"]
    np.testing.assert_array_equal(mesh.face_mat, [0, 1])
    assert mesh.materials[1].kd == (0.8, 0.1, 0.1)
    assert mesh.materials[1].map_kd == CORPUS / "tex 1.png"
    assert mesh.texture_path == CORPUS / "tex 1.png"


def test_mtllib_with_options_and_spaces():
    mesh = load_obj(CORPUS / "mtllib_spaces.obj")
    (mat,) = mesh.materials
    assert mat.name == "red paint" and mat.kd == (1.0, 0.0, 0.0)
    assert mat.map_kd == CORPUS / "tex 1.png"
    assert mat.map_kd.is_absolute()


def test_several_libraries_on_one_line():
    mesh = load_obj(CORPUS / "mtllib_several.obj")
    assert [m.name for m in mesh.materials] == ["blue", "green"]
    assert mesh.materials[1].map_kd == CORPUS / "tex.png"
    assert mesh.texture_path == CORPUS / "tex.png"


def test_missing_texture_kept_with_warning():
    mesh = load_obj(CORPUS / "missing_texture.obj")
    (mat,) = mesh.materials
    assert mat.kd == (0.5, 0.5, 0.5)
    assert mat.map_kd == CORPUS / "not_there.png"
    assert "not_there.png" in mesh.warnings[0] and "not found" in mesh.warnings[0]


def test_usemtl_without_faces_not_listed():
    mesh = load_obj(CORPUS / "usemtl_no_faces.obj")
    assert mesh.materials == ()
    np.testing.assert_array_equal(mesh.face_mat, [-1])


def test_warning_texts():
    (w,) = [w for w in load_obj(CORPUS / "short_faces.obj").warnings]
    assert "3 faces with fewer than 3 vertices skipped" in w and ":4:" in w
    ws = load_obj(CORPUS / "lines_points.obj").warnings
    assert any("3 line elements (l) ignored" in w for w in ws)
    assert any("2 point elements (p) ignored" in w for w in ws)
    ws = load_obj(CORPUS / "unknown_keywords.obj").warnings
    assert any("'vp'" in w and "2 lines" in w for w in ws)
    ws = load_obj(CORPUS / "missing_mtl.obj").warnings
    assert any("nowhere.mtl" in w for w in ws) and any("'ghost'" in w for w in ws)


# -- property tests -----------------------------------------------------------------------------

KEYWORDS = [
    "v",
    "vt",
    "vn",
    "f",
    "fo",
    "l",
    "p",
    "o",
    "g",
    "s",
    "usemtl",
    "mtllib",
    "vp",
    "#",
    "",
    "V",
    "f#",
    "newmtl",
    "Kd",
    "map_Kd",
]
TOKENS = [
    "0",
    "1",
    "2",
    "3",
    "-1",
    "-2",
    "-4",
    "4",
    "1/1",
    "2/2",
    "3/3",
    "1/1/1",
    "2//2",
    "3/3/3",
    "1//",
    "1/",
    "/1",
    "1/2/3/4",
    "0.5",
    ".5",
    "-0",
    "1e-3",
    "1e40",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "1,5",
    "1_0",
    "x",
    "#",
    "\\",
    "\t",
    "  ",
    "\u00e9",
    "\u0661",
    "\x00",
    "\r",
    "\r\n",
    "\ufeff",
    "99999999999999999999",
    "+1",
    "1.",
    "e5",
    "-",
    "lib.mtl",
    "m",
    "my materials.mtl",
    "9/9/9",
]

lines_strategy = st.lists(
    st.tuples(st.sampled_from(KEYWORDS), st.lists(st.sampled_from(TOKENS), max_size=6)),
    max_size=14,
)
random_lines = lines_strategy.map(lambda ls: [" ".join([kw, *toks]) for kw, toks in ls])

NUMBERS = st.sampled_from(["0", "1", "-1", "0.5", ".25", "-0", "1e-3", "2.5E+1", "3"])
INDICES = st.sampled_from([1, 2, 3, -1, -2, 4])
FORMS = ["{p}", "{p}/{t}", "{p}//{n}", "{p}/{t}/{n}"]


@st.composite
def face_line(draw) -> str:
    form = draw(st.sampled_from(FORMS))
    corners = draw(st.lists(st.tuples(INDICES, INDICES, INDICES), min_size=2, max_size=6))
    return "f " + " ".join(form.format(p=p, t=t, n=n) for p, t, n in corners)


good_line = st.one_of(
    st.lists(NUMBERS, min_size=3, max_size=4).map(lambda ns: "v " + " ".join(ns)),
    st.lists(NUMBERS, min_size=1, max_size=3).map(lambda ns: "vt " + "\t".join(ns)),
    st.lists(NUMBERS, min_size=3, max_size=3).map(lambda ns: "vn  " + " ".join(ns)),
    face_line(),
    st.sampled_from(
        [
            "usemtl m",
            "usemtl red paint",
            "mtllib lib.mtl",
            "o x",
            "g",
            "s 1",
            "# c",
            "l 1 2",
            "  v 1 2 3 # c",
            "\tf 1 2 3",
            "usemtl",
            "mtllib",
        ]
    ),
)
PREFIX = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 0 1 0\nvn 1 0 0\n"
texts = st.tuples(
    st.booleans(),
    st.lists(
        st.one_of(face_line(), good_line, good_line, random_lines.map("\n".join)),
        min_size=1,
        max_size=12,
    ),
    st.sampled_from(["\n", "\r\n", "\r"]),
).map(lambda t: (PREFIX if t[0] else "") + t[2].join(t[1]))


def _outcome(fn):
    """A comparable summary of a load: the mesh arrays and messages, or the error."""
    try:
        mesh = fn()
    except RasterlabError as e:
        return ("error", e.reason, e.line, e.file)
    return (
        "mesh",
        mesh.positions.tobytes(),
        mesh.uvs.tobytes(),
        mesh.normals.tobytes(),
        mesh.face_pos.tobytes(),
        mesh.face_uv.tobytes(),
        mesh.face_nrm.tobytes(),
        mesh.face_mat.tobytes(),
        mesh.materials,
        mesh.warnings,
    )


@settings(max_examples=200, derandomize=True, deadline=None)
@given(texts)
def test_random_text_only_raises_rasterlab_error(text: str):
    try:
        mesh = parse_obj_text(text, CORPUS / "random.obj")
    except RasterlabError as e:
        assert e.file is not None
        assert e.line is None or e.line >= 1
    else:
        _check_mesh(mesh)


@settings(
    max_examples=200, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
@given(texts)
def test_random_text_parsers_agree(text: str):
    fast = _outcome(lambda: parse_obj_text(text, CORPUS / "random.obj", parser="fast"))
    slow = _outcome(lambda: parse_obj_text(text, CORPUS / "random.obj", parser="general"))
    assert fast == slow


@settings(max_examples=200, derandomize=True, deadline=None)
@given(
    st.one_of(
        st.binary(max_size=300),
        texts.map(lambda t: t.encode("utf-8")),
        texts.map(lambda t: t.encode("utf-16")),
        st.tuples(texts, st.binary(max_size=20)).map(lambda p: p[0].encode() + p[1]),
    ),
    st.binary(max_size=120) | texts.map(lambda t: t.replace("v", "Kd").encode()),
)
def test_random_bytes_only_raise_rasterlab_error(obj_bytes: bytes, mtl_bytes: bytes):
    """Random bytes as the OBJ, and as an MTL it may name (lib.mtl, my materials.mtl)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "x.obj").write_bytes(obj_bytes)
        (folder / "lib.mtl").write_bytes(mtl_bytes)
        (folder / "my materials.mtl").write_bytes(b"newmtl m\n" + mtl_bytes)
        try:
            mesh = load_obj(folder / "x.obj")
        except RasterlabError as e:
            assert e.file is not None
            assert e.line is None or e.line >= 1
        else:
            _check_mesh(mesh)


FIELD = st.one_of(
    st.integers(-50, 50).map(str),
    st.integers(-(10**21), 10**21).map(str),
    st.sampled_from(["+3", "-0", "", "x", "1.5", "--1", "+", "1-2", "00", "\u0661", "1_0"]),
)


@st.composite
def vertex_tokens(draw) -> list[str]:
    form = draw(st.sampled_from(FORMS))
    n = draw(st.integers(1, 8))
    toks = [form.format(p=draw(FIELD), t=draw(FIELD), n=draw(FIELD)) for _ in range(n)]
    return [t for t in toks if t and not any(c.isspace() for c in t)] or ["1"]


@settings(max_examples=300, derandomize=True, deadline=None)
@given(st.lists(vertex_tokens(), min_size=1, max_size=4), st.integers(1, 3))
def test_face_lines_parsers_agree(faces: list[list[str]], threads: int):
    """Faces of every index form and odd fields, after three of each stream: the fast
    path and the general parser agree (mesh or error), on any number of threads."""
    text = PREFIX + "".join("f " + " ".join(toks) + "\n" for toks in faces)
    data = text.encode("utf-8")
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "faces.obj", parser="general"))
    fast = _outcome(lambda: parse_obj_text(text, CORPUS / "faces.obj", parser="fast"))
    assert fast == general
    scanned = obj_fast.scan_bytes(data, threads=threads) if data.isascii() else None
    if scanned is not None:
        assert general[0] == "mesh"
        for got, want in zip(scanned[:6], general[1:7], strict=True):
            assert got.tobytes() == want


NUMBER = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda x: f"{x:.6f}"),
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda x: f"{x:.9g}"),
    st.floats(-1e30, 1e30, allow_nan=False).map(lambda x: f"{x:.17e}"),
    st.integers(-(10**25), 10**25).map(str),
    st.tuples(st.integers(0, 10**20), st.integers(-40, 40)).map(lambda t: f"{t[0]}e{t[1]}"),
    st.sampled_from(["0", "-0", "+0.", ".5", "-.5e-3", "1.", "1e400", "1e-400", "00012.5000",
                     "1E5", "nan", "inf", "1,5", "1_0", "0x10", "1e", "1e+", "--1", "+-1",
                     "9007199254740993", "0.30000000000000004", "1e30", "1.0000001e30"]),
)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["v", "vt", "vn"]),
                          st.lists(NUMBER, min_size=1, max_size=4)), min_size=1, max_size=6))
def test_number_lines_parsers_agree(lines: list[tuple[str, list[str]]]):
    """Numbers in every form (shortest repr, fixed, many digits, huge and tiny exponents,
    malformed): the fast path converts them exactly as Python's float does, or declines."""
    text = PREFIX + "".join(f"{kw} {' '.join(nums)}\n" for kw, nums in lines) + "f 1 2 3\n"
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "numbers.obj", parser="general"))
    fast = _outcome(lambda: parse_obj_text(text, CORPUS / "numbers.obj", parser="fast"))
    assert fast == general


@pytest.mark.parametrize("form", ["{p}", "{p}/{p}", "{p}//{p}", "{p}/{p}/{p}"])
@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_generated_file_every_index_form(tmp_path, form: str, sign: int, newline: str):
    """A generated mesh of quads and n-gons in each index form, with positive or negative
    indices and LF or CRLF: the fast path reads it (it does not decline) and gives the
    general parser's arrays, on 1 and 3 threads."""
    rng = np.random.default_rng(7)
    lines = []
    nv = 0
    for _ in range(40):
        k = int(rng.integers(3, 7))
        for _ in range(k):
            x, y, z = rng.normal(size=3)
            lines += [f"v {x:.6f} {y:.6f} {z:.6f}", f"vt {x:.5f} {y:.5f}",
                      f"vn {x:.4f} {y:.4f} {z:.4f}"]
        nv += k
        idx = [nv - k + i + 1 for i in range(k)] if sign > 0 else [-(k - i) for i in range(k)]
        lines.append("f " + " ".join(form.format(p=i) for i in idx))
        lines.append(f"usemtl m{int(rng.integers(0, 3))}" if rng.random() < 0.2 else "g x")
    path = tmp_path / "gen.obj"
    path.write_bytes((newline.join(lines) + newline).encode("ascii"))
    general = load_obj(path, parser="general")
    assert general.face_pos.shape[0] > 40
    for threads in (1, 3):
        scanned = obj_fast.scan_bytes(path.read_bytes(), threads=threads)
        assert scanned is not None
        assert scanned.positions.tobytes() == general.positions.tobytes()
        assert scanned.face_pos.tobytes() == general.face_pos.tobytes()
        assert scanned.face_uv.tobytes() == general.face_uv.tobytes()
        assert scanned.face_nrm.tobytes() == general.face_nrm.tobytes()
    assert _outcome(lambda: load_obj(path, parser="fast")) == _outcome(lambda: general)


@pytest.mark.parametrize("line", [
    "\u00a0v 0 0 1",            # a Unicode space before a keyword: a vertex to str.split
    "\u3000f 1 2 3",
    "\ufeffv 0 0 1",            # a BOM character mid-file: dropped by the general parser
    "usemtl Mat\u00e9riau",     # non-ASCII names: the fast path reads them
    "v 0 0 1 # \u00e9t\u00e9",
    "v 0 0\u00a01",             # a Unicode space between numbers
    "o \u00e9 \u2028 x",
])
def test_non_ascii_lines_parsers_agree(line: str):
    text = PREFIX + line + "\nf 1 2 3\n"
    fast = _outcome(lambda: parse_obj_text(text, CORPUS / "u.obj", parser="fast"))
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "u.obj", parser="general"))
    assert fast == general


def _mixed_file(seed: int, n_groups: int = 60, trailing_newline: bool = True) -> str:
    """Every kind of line the fast path reads or hands on, shuffled through the file, so
    that chunk boundaries fall between and after all of them: numbers that need Python's
    float (long mantissas, exponents beyond ±22, 19+ digits), comments after numbers and
    indices, blank and silent lines, usemtl / unknown lines, short faces, negative indices
    and n-gons."""
    rng = np.random.default_rng(seed)
    hard = ["3.84731607e-19", "-1.15419482e-18", "0.30000000000000004", "9007199254740993",
            "123456789012345678901", "1e-300", "4.9e-324", "1.7976931348623157e-300",
            "12345678901234567.5", "0.000000000000000000000000012", "1e22", "1e23", "-0"]
    lines: list[str] = []
    nv = nt = nn = 0
    for g in range(n_groups):
        k = int(rng.integers(3, 7))
        for _ in range(k):
            x, y, z = (hard[int(rng.integers(len(hard)))] if rng.random() < 0.15
                       else f"{v:.{int(rng.integers(1, 18))}g}" for v in rng.normal(size=3))
            lines.append(f"v {x} {y} {z}" + (" # after" if rng.random() < 0.1 else ""))
            lines.append(f"vt {x} {y}" if rng.random() < 0.8 else f"vt {y}")
            lines.append(f"vn {z}\t{y} {x}#c")
        nv, nt, nn = nv + k, nt + k, nn + k
        if rng.random() < 0.5:
            idx = [f"{nv - k + i + 1}/{nt - k + i + 1}/{nn - k + i + 1}" for i in range(k)]
        else:
            idx = [f"{i - k}/{i - k}/{i - k}" for i in range(k)]
        lines.append("f " + " ".join(idx) + (" # quad or more" if k > 3 else ""))
        r = rng.random()
        if r < 0.1:
            lines.append(f"f {nv} {nv - 1}")  # short: skipped with a warning
        elif r < 0.25:
            lines.append(f"usemtl m{g % 3}")
        elif r < 0.35:
            lines += ["", "   ", "# a comment", "s off", "g part"]
        elif r < 0.4:
            lines.append("l 1 2")  # an element the general line handler warns about
    return "\n".join(lines) + ("\n" if trailing_newline else "")


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("trailing_newline", [True, False])
def test_chunked_scan_any_thread_count_gives_the_general_arrays(seed, trailing_newline):
    """The fast path reads a file in chunks of whole lines (two passes: counts, then the
    numbers in place): any number of chunks and threads gives the general parser's arrays
    and messages, byte for byte, and the fast path does read the file."""
    text = _mixed_file(seed, trailing_newline=trailing_newline)
    data = text.encode("ascii")
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "mixed.obj", parser="general"))
    assert general[0] == "mesh"
    assert _outcome(lambda: parse_obj_text(text, CORPUS / "mixed.obj", parser="fast")) == general
    first = None
    for threads in (1, 2, 3, 7, 40):
        scanned = obj_fast.scan_bytes(data, threads=threads)
        assert scanned is not None
        got = [a.tobytes() for a in scanned[:9]]
        for a, want in zip(got[:6], general[1:7], strict=True):
            assert a == want
        if first is None:
            first = got
        assert got == first  # tri_owner, other lines, short faces too


@pytest.mark.parametrize("number", [
    "3.84731607e-19", "1.15419482e-18", "0.30000000000000004", "9007199254740993",
    "9007199254740992", "123456789012345678", "1234567890123456789", "1e22", "1e-22", "1e23",
    "1e-23", "4.9e-324", "2.2250738585072014e-308", "0.1e1", "100000000000000000000e-20",
    "0.000001e+5", "00000000000000000000000000001.5", "1.00000000000000011102230246251565",
])
def test_long_and_hard_numbers_in_every_stream(number: str):
    """Numbers the exact fast conversion leaves to Python's float (or just takes): the same
    doubles as the general parser in v, vt and vn lines, as the first and the last column."""
    text = (f"v {number} 0 -{number}\nv 1 {number} 0\nv 0 1 0\nvt {number} -{number} 7\n"
            f"vn -{number} {number} {number}\nf 1 2 3\n")
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "n.obj", parser="general"))
    assert general[0] == "mesh"
    scanned = obj_fast.scan_bytes(text.encode())
    assert scanned is not None
    assert scanned.positions.tobytes() == general[1]
    assert scanned.uvs.tobytes() == general[2]
    assert scanned.normals.tobytes() == general[3]
    assert float(number) in scanned.positions


_HEAD = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 0 1 0\nvn 1 0 0\n"
_COMMON_LIKE = [
    "v 1 2 3", "v 1 2 3 4", "v 1 2", "v 1", "v", "v ", "v 1 2 3 ", "v 1 2 3 # c", "v 1 2 3#c",
    "v  1   2  3", "v\t1 2 3", "v 1\t2 3", "v 1 2 3\t", "v 1e40 2 3", "v 1 2 1e31", "v 1 2 nan",
    "v 1 2 3.0000000000000000001", "v 1 2 3e-30", "v 1 2 3x", "v -1 +2 .5", "v 1. 2 3",
    "v 1 2 -", "v 1 2 3 4 5 6 7 8", "vt 0.5", "vt 0.5 0.5", "vt 0.5 0.5 0.5", "vt 0.5 0.5 #",
    "vt 1e-40 2", "vt ", "vn 0 0 1", "vn 0 0", "vn 0 0 1 1", "vn 0 0 1e30", "vx 1 2 3",
    "v1 2 3", "vtt 1 2", "f 1/1/1 2/2/2 3/3/3", "f 1/1/1 2/2/2", "f 1/1/1", "f", "f ",
    "f 1/1/1 2/2/2 3/3/3 1/2/3 2/3/1", "f -3/-3/-3 -2/-2/-2 -1/-1/-1",
    "f 1/1/1 2/2/2 -1/-1/-1", "f 0/1/1 2/2/2 3/3/3", "f 1/0/1 2/2/2 3/3/3",
    "f 1/1/0 2/2/2 3/3/3", "f 1/1/1 2/2/2 4/3/3", "f 1/1/1 2/2/2 3/4/3", "f 1/1/1 2/2/2 3/3/4",
    "f 1/1/1 2/2/2 3/3/3 ", "f 1/1/1 2/2/2 3/3/3 # c", "f 1/1/1 2/2/2 3/3/3#c",
    "f 1/1/1  2/2/2\t3/3/3", "f 1/1/1 2/2/2 3/3/3/", "f 1/1/1 2/2/2 3/3/", "f 1/1/1 2/2/2 3/3",
    "f 1/1/1 2/2/2 3//3", "f 1//1 2//2 3//3", "f 1/1 2/2 3/3", "f 1 2 3",
    "f +1/+1/+1 2/2/2 3/3/3", "f 1/1/1 2/2/2 3/3/3x", "f 1/1/1 2/2/2 0000000000000000003/3/3",
    "f 1/1/1 2/2/2 1234567890123456789/3/3", "f 01/1/1 2/2/2 3/3/3", "fo 1/1/1 2/2/2 3/3/3",
    "f  1/1/1 2/2/2 3/3/3", "f 1/1/1 2/2/2 3/3/3 1/", "f 1/1/1 2/2/2 3/3/3 /1/1",
]


@pytest.mark.parametrize("last", [False, True])
@pytest.mark.parametrize("line", _COMMON_LIKE)
def test_lines_like_the_common_forms_read_as_the_general_parser_does(line: str, last: bool):
    """The fast path reads "v x y z", "vt u v", "vn x y z" and "f p/t/n ..." lines by loops
    of their own and gives every other line to its general code from the line's start:
    lines that leave the common forms at any point (counts, spaces, comments, signs, index
    0, negative or out-of-range indices, other face forms, hard numbers, errors), in the
    middle of a file and as its last line without an LF, give the general parser's mesh or
    error."""
    tail = "" if last else "\nf 1/1/1 2/2/2 3/3/3\nv 5 6 7\n"
    text = _HEAD + "f 3/3/3 2/2/2 1/1/1\n" + line + tail
    general = _outcome(lambda: parse_obj_text(text, CORPUS / "like.obj", parser="general"))
    assert _outcome(lambda: parse_obj_text(text, CORPUS / "like.obj", parser="fast")) == general
    for threads in (1, 3):
        scanned = obj_fast.scan_bytes(text.encode(), threads=threads)
        if scanned is not None:
            assert general[0] == "mesh"
            got = [a.tobytes() for a in scanned[:6]]
            assert got == list(general[1:7])


_SPACE_BYTES = b" \t\x0b\x0c\x1c\x1d\x1e\x1f"


def _python_counts(data: bytes) -> list[int]:
    """Pass 1's counts the plain way: lines, v / vt / vn lines, triangles, polygons."""
    lines = nv = nt = nn = ntri = npoly = 0
    for line in data.split(b"\n")[: data.count(b"\n") + (0 if data.endswith(b"\n") else 1)]:
        lines += 1
        rest = line.lstrip(_SPACE_BYTES)
        k = 0
        while k < len(rest) and rest[k] not in _SPACE_BYTES and rest[k] != 35:
            k += 1
        key, rest = rest[:k], rest[k:].split(b"#")[0]
        if key in (b"f", b"fo"):
            tokens = sum(1 for t in rest.translate(bytes.maketrans(
                _SPACE_BYTES, b" " * len(_SPACE_BYTES))).split(b" ") if t)
            if tokens >= 3:
                ntri += tokens - 2
                npoly += 1
        nv += key == b"v"
        nt += key == b"vt"
        nn += key == b"vn"
    return [lines, nv, nt, nn, ntri, npoly]


@pytest.mark.parametrize("seed", range(6))
def test_pass_one_counts_as_the_plain_count(seed: int):
    """Pass 1 counts face tokens 8 bytes at a time where they hold no '#' and no byte below
    0x20: face lines of every length and spacing (runs of spaces, tabs and the other white
    space, comments, non-ASCII and control bytes in tokens, no final LF) give the plain
    counts, for any cut into chunks."""
    rng = np.random.default_rng(seed)
    pieces = [b"1/2/3", b"17", b"-4//5", b"123456789", b"x", b"\xc3\xa9", b"\x01\x7f", b"#c", b"",
              b"2\\", b"\x00", b"\r", b"12345678\\9"]
    seps = [b" ", b"  ", b"\t", b" \t ", b"\x1c", b"\x0b", b"        ", b"         "]
    lines = []
    for _ in range(300):
        r = rng.random()
        if r < 0.6:
            n = int(rng.integers(0, 12))
            toks = [pieces[int(rng.integers(len(pieces)))] for _ in range(n)]
            body = b"".join(seps[int(rng.integers(len(seps)))] + t for t in toks)
            lead = b"" if rng.random() < 0.8 else b" \t"
            lines.append(lead + (b"f" if rng.random() < 0.9 else b"fo") + body
                         + (b"" if rng.random() < 0.7 else seps[int(rng.integers(len(seps)))]))
        else:
            lines.append([b"v 1 2 3", b"vt 0.5 0.5", b"vn 0 0 1", b"g x", b"", b"# f 1 2 3",
                          b"vertex 1 2 3 4 5 6 7 8", b"  v\t1 2 3", b"v 1 2 3 # long \\",
                          b"usemtl a-long-name\\", b"v 1.25 2.5 3.75\r", b"o caf\xc3\xa9 name",
                          b"usemtl a\\b-and-a-long-tail", b"v 1 2 3 # a \\ amid a long comment",
                          b"vn 0 0 1 # \x00 amid a long comment",
                          ][int(rng.integers(15))])
    data = b"\n".join(lines) + (b"\n" if seed % 2 else b"")
    b = np.frombuffer(data, np.uint8)
    want = _python_counts(data)
    for parts in (1, 3, 16):
        chunks = obj_fast._byte_chunks(data, parts)
        counts = np.zeros((len(chunks), obj_fast._NCOUNTS), np.int64)
        for c, (lo, hi) in enumerate(chunks):
            special = obj_fast._count_chunk(b, lo, hi, counts[c])
            chunk = data[lo:hi]
            assert special == any(x >= 128 or x in (0, 13, 92) for x in chunk)
        assert counts.sum(axis=0).tolist() == want
    lo = 0  # and line by line: each special byte found where it is, not by another one
    one = np.zeros(obj_fast._NCOUNTS, np.int64)
    for line in (x + b"\n" for x in data.split(b"\n")):
        line = line[: len(data) - lo]  # the last line may have no LF
        special = obj_fast._count_chunk(b, lo, lo + len(line), one)
        assert special == any(x >= 128 or x in (0, 13, 92) for x in line), line
        lo += len(line)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("byte", [b"\\", b"\x00", b"\r", b"\r\n", "\u00e9".encode(), b"\xff",
                                  b"\xef\xbb\xbf"])
def test_one_special_byte_anywhere(seed: int, byte: bytes):
    """Pass 1 looks at every byte (8 at a time in long runs) for the ones that need the
    careful checks: one backslash, NUL, CR, CRLF, non-ASCII or invalid UTF-8 byte or BOM
    anywhere in a file (in keywords, numbers, face tokens, comments, at a line's end)
    gives the general parser's mesh or error."""
    data = bytearray(_mixed_file(seed + 10, trailing_newline=True).encode("ascii"))
    rng = np.random.default_rng(seed)
    line_ends = [k for k, c in enumerate(data) if c == 10]  # a backslash there continues
    places = rng.integers(0, len(data), size=6).tolist() + rng.choice(line_ends, 4).tolist()
    for at in places:
        one = bytes(data[:at]) + byte + bytes(data[at:])
        general = _outcome(lambda d=one: parse_obj_bytes(d, CORPUS / "sp.obj", parser="general"))
        fast = _outcome(lambda d=one: parse_obj_bytes(d, CORPUS / "sp.obj", parser="fast"))
        assert fast == general, at
