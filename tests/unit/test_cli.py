"""The ``rasterlab`` command line (docs/contract.md §2): commands, flags, exit codes, messages.

main() runs in-process with argv lists; one test runs ``python3 -m cpu_raster`` for real.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from cpu_raster.render import render
from rasterlab import cli
from rasterlab.commands import diff as diff_command
from rasterlab.commands import render as render_command
from rasterlab.scene import apply_overrides, load_scene
from tests.helpers import one_error_line

REPO = Path(__file__).resolve().parents[2]
RENDER_MODULE = sys.modules["cpu_raster.render"]  # the package exports render() as well
SMALL = ["--size", "64x48"]

TRIANGLE_OBJ = """\
v -1 -1 0
v 1 -1 0
v 0 1 0
f 1 2 3
"""


def run(capsys, *argv: str | os.PathLike[str]) -> tuple[int, str, str]:
    rc = cli.main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def read_png(path: Path) -> tuple[str, np.ndarray]:
    with Image.open(path) as im:
        im.load()
        return im.mode, np.asarray(im)


@pytest.fixture()
def triangle(tmp_path: Path) -> Path:
    return write(tmp_path / "tri.obj", TRIANGLE_OBJ)


# --------------------------------------------------------------------------- render


def test_default_demo_render_writes_800x600_rgb_png(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "render")
    assert rc == 0, err
    assert "Traceback" not in err
    mode, pixels = read_png(tmp_path / "render.png")
    assert mode == "RGB"
    assert pixels.shape == (600, 800, 3)
    assert out.splitlines() == [out.strip()]
    assert out.startswith("wrote render.png (800x600, cpu, ")


def test_output_path_and_size(tmp_path, capsys):
    out_png = tmp_path / "small.png"
    rc, out, err = run(capsys, "render", "-o", out_png, *SMALL)
    assert rc == 0, err
    mode, pixels = read_png(out_png)
    assert (mode, pixels.shape) == ("RGB", (48, 64, 3))
    assert "64x48" in out
    # the same bytes as the Python API
    frame = render(apply_overrides(load_scene(None), size=(64, 48)))
    np.testing.assert_array_equal(pixels, frame.color)


def test_square_size_and_flags(tmp_path, capsys, triangle):
    out_png = tmp_path / "t.png"
    rc, _, err = run(capsys, "render", triangle, "-o", out_png, "--size", "20",
                     "--shading", "flat", "--light", "0,0,-1", "--cull", "none",
                     "--wrap", "clamp", "--filter", "bilinear", "--interpolation", "affine",
                     "--texture", "none", "--normal-map", "none")
    assert rc == 0, err
    assert read_png(out_png)[1].shape == (20, 20, 3)


def test_cull_none_shows_back_faces(tmp_path, capsys):
    # the triangle wound clockwise as seen from the default camera on +z
    obj = write(tmp_path / "back.obj", "v -1 -1 0\nv 0 1 0\nv 1 -1 0\nf 1 2 3\n")
    culled, shown = tmp_path / "culled.npy", tmp_path / "shown.npy"
    args = ("render", obj, "-o", tmp_path / "c.png", "--size", "16")
    assert run(capsys, *args, "--depth", culled)[0] == 0
    assert run(capsys, *args, "--depth", shown, "--cull", "none")[0] == 0
    assert not np.load(culled).any()
    assert np.load(shown).any()


def test_depth_npy_round_trips(tmp_path, capsys):
    depth = tmp_path / "d.npy"
    rc, out, err = run(capsys, "render", "-o", tmp_path / "c.png", "--depth", depth, *SMALL)
    assert rc == 0, err
    assert "d.npy" in out
    saved = np.load(depth)
    assert saved.dtype == np.float32 and saved.shape == (48, 64)
    frame = render(apply_overrides(load_scene(None), size=(64, 48)))
    np.testing.assert_array_equal(saved, frame.depth)
    np.testing.assert_array_equal(saved == 0, ~frame.coverage)
    assert (saved == 0).any() and (saved > 0).any()
    assert not list(tmp_path.glob(".*.tmp"))


def test_depth_png_is_16_bit_near_bright(tmp_path, capsys):
    depth = tmp_path / "d.png"
    rc, _, err = run(capsys, "render", "-o", tmp_path / "c.png", "--depth", depth, *SMALL)
    assert rc == 0, err
    mode, pixels = read_png(depth)
    assert mode == "I;16" and pixels.shape == (48, 64)
    frame = render(apply_overrides(load_scene(None), size=(64, 48)))
    np.testing.assert_array_equal(pixels == 0, ~frame.coverage)
    drawn = frame.coverage
    assert pixels[drawn].max() == 65535 and pixels[drawn].min() == 1
    near = np.unravel_index(np.argmin(np.where(drawn, frame.depth, np.inf)), drawn.shape)
    assert pixels[near] == 65535


def test_depth_to_png16_constant_depth():
    depth = np.array([[0.0, 2.0], [2.0, 2.0]], np.float32)
    assert render_command.depth_to_png16(depth).tolist() == [[0, 65535], [65535, 65535]]
    assert not render_command.depth_to_png16(np.zeros((2, 3), np.float32)).any()


def test_obj_warnings_printed_once(tmp_path, capsys):
    obj = write(tmp_path / "warn.obj", TRIANGLE_OBJ + "l 1 2\nl 2 3\n")
    rc, _, err = run(capsys, "render", obj, "-o", tmp_path / "w.png", "--size", "8")
    assert rc == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("rasterlab: warning: ")]
    assert len(warnings) == 1, err
    assert "warn.obj" in warnings[0]


def test_compiling_note_only_when_kernels_are_not_cached(tmp_path, capsys, monkeypatch):
    args = ("render", "-o", tmp_path / "k.png", "--size", "8")
    from cpu_raster import warmup

    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: False)
    compiled = []
    monkeypatch.setattr(warmup, "compile_kernels", lambda: compiled.append(True))
    rc, _, err = run(capsys, *args)
    assert rc == 0 and err.splitlines() == [render_command.COMPILING_NOTE]
    assert compiled == [True]
    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: True)
    rc, _, err = run(capsys, *args)
    assert rc == 0 and err == ""


# --------------------------------------------------------------------------- errors


def test_missing_input_file(tmp_path, capsys):
    missing = tmp_path / "nope.toml"
    rc, _, err = run(capsys, "render", missing, "-o", tmp_path / "x.png")
    assert rc == 2
    one_error_line(err, "nope.toml", "no such file")
    assert not (tmp_path / "x.png").exists()


def test_bad_toml_names_file_and_line(tmp_path, capsys):
    scene = write(tmp_path / "bad.toml", "[image]\nwidth = 64\nheight = = 3\n")
    rc, _, err = run(capsys, "render", scene, "-o", tmp_path / "x.png")
    assert rc == 2
    one_error_line(err, "bad.toml:3:")


def test_bad_scene_key_names_the_key(tmp_path, capsys, triangle):
    scene = write(tmp_path / "s.toml", f'[[object]]\nmesh = "{triangle.name}"\nshading = 1\n')
    rc, _, err = run(capsys, "render", scene, "-o", tmp_path / "x.png")
    assert rc == 2
    one_error_line(err, "s.toml", "shading")


def test_unknown_scene_key_names_file_and_line(tmp_path, capsys, triangle):
    scene = write(tmp_path / "s.toml", f'[[object]]\nmesh = "{triangle.name}"\nshadingg = 1\n')
    rc, _, err = run(capsys, "render", scene, "-o", tmp_path / "x.png")
    assert rc == 2
    one_error_line(err, "s.toml:3:", "shadingg")


def test_version_prints_the_package_version(capsys):
    import rasterlab

    rc, out, _ = run(capsys, "--version")
    assert rc == 0
    assert out.strip() == f"rasterlab {rasterlab.__version__}"
    assert rasterlab.__version__.count(".") == 2


def test_directory_as_input(tmp_path, capsys):
    rc, _, err = run(capsys, "render", tmp_path, "-o", tmp_path / "x.png")
    assert rc == 2
    one_error_line(err, str(tmp_path), "directory")


@pytest.mark.parametrize(
    ("flags", "needle"),
    [
        (["--size", "0x5"], "--size"),
        (["--size", "big"], "--size"),
        (["--light", "1,2"], "--light"),
        (["--light", "0,0,0"], "--light"),
        (["--shading", "shiny"], "--shading"),
        (["--backend", "tpu"], "--backend"),
        (["--cull", "front"], "--cull"),
        (["--bogus"], "--bogus"),
        (["--depth", "d.txt"], "--depth"),
        (["-o", "out.jpg"], "out.jpg"),
        (["--texture", "no_such.png"], "--texture"),
        (["a.toml", "b.toml"], "b.toml"),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path, capsys, monkeypatch, flags, needle):
    monkeypatch.chdir(tmp_path)
    rc, out, err = run(capsys, "render", *flags)
    assert rc == 2
    one_error_line(err, needle)
    assert out == ""
    assert not (tmp_path / "render.png").exists()


@pytest.mark.parametrize("argv", [[], ["paint"], ["--bogus", "render"], ["diff", "a.png"]])
def test_usage_errors(capsys, argv):
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    one_error_line(err)


def test_help_exits_0(capsys):
    rc, out, _ = run(capsys, "render", "--help")
    assert rc == 0
    assert "--depth" in out and "65535" in out
    rc, out, _ = run(capsys, "--help")
    assert rc == 0 and "render" in out and "diff" in out


def test_unwritable_output(tmp_path, capsys):
    rc, _, err = run(capsys, "render", "-o", tmp_path / "no" / "dir" / "x.png", "--size", "8")
    assert rc == 2
    one_error_line(err, "x.png", "no such directory")
    (tmp_path / "adir.png").mkdir()
    rc, _, err = run(capsys, "render", "-o", tmp_path / "adir.png", "--size", "8")
    assert rc == 2
    one_error_line(err, "adir.png", "directory")
    rc, _, err = run(capsys, "render", "-o", tmp_path / "c.png", "--size", "8",
                     "--depth", tmp_path / "missing" / "d.npy")
    assert rc == 2
    one_error_line(err, "d.npy")


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_prints_traceback_and_keeps_exit_code(tmp_path, capsys, where):
    missing = tmp_path / "nope.obj"
    argv = ["render", missing] if where == "after" else ["--debug", "render", missing]
    if where == "after":
        argv.append("--debug")
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    assert "Traceback" in err and "RasterlabError" in err
    assert err.splitlines()[-1].startswith("rasterlab: error: ")


def test_bugs_propagate(tmp_path, capsys, monkeypatch):
    def boom(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(RENDER_MODULE, "draw", boom)
    with pytest.raises(ZeroDivisionError):
        cli.main(["render", "-o", os.fspath(tmp_path / "x.png"), "--size", "8"])


def test_keyboard_interrupt_exits_130_quietly(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(RENDER_MODULE, "draw", interrupted)
    rc, out, err = run(capsys, "render", "-o", tmp_path / "x.png", "--size", "8")
    assert rc == 130
    assert "Traceback" not in err and "rasterlab: error" not in err


# --------------------------------------------------------------------------- gpu


def gpu_unavailable_reason() -> str | None:
    """None when gpu_ref can make its GL context here, else why not: probed directly, not
    through the CLI, so the test below knows which exit code is right."""
    try:
        from gpu_ref.context import create_context
    except ImportError as e:
        return f"gpu_ref cannot be imported ({e})"
    from rasterlab.errors import GpuUnavailableError

    try:
        ctx = create_context()
    except GpuUnavailableError as e:
        return str(e)
    ctx.release()
    return None


def test_gpu_backend_exit_0_with_a_gpu_else_3(tmp_path, capsys):
    """--backend gpu exits 0 and writes the picture where a GL context can be made, else 3
    with one line saying why; with RASTERLAB_REQUIRE_GPU=1 (CI) the GPU must be there."""
    reason = gpu_unavailable_reason()
    if os.environ.get("RASTERLAB_REQUIRE_GPU") == "1":
        assert reason is None, f"RASTERLAB_REQUIRE_GPU=1 but no GPU backend: {reason}"
    out_png = tmp_path / "g.png"
    rc, out, err = run(capsys, "render", "--backend", "gpu", "-o", out_png, *SMALL)
    assert "Traceback" not in err
    if reason is None:
        assert rc == 0, err
        mode, pixels = read_png(out_png)
        assert (mode, pixels.shape) == ("RGB", (48, 64, 3))
        assert ", gpu, " in out
        assert "compiling" not in err
    else:
        assert rc == 3, err
        line = one_error_line(err, "GPU backend unavailable: ")
        assert len(line) > len("rasterlab: error: GPU backend unavailable: ")
        assert not out_png.exists()


# A flat-lit quad under an exact camera: its pixels are known without running any code of
# the project. Intrinsics fx = fy = 1, cx = 0, cy = 8 at eye (0, 0, 1): world (x, y, 0) is
# pixel column x, row 8 - y. The quad covers x 2..6, y 3..7: pixel centers of columns 2-5,
# rows 1-4. n = +z, light (0.6, 0, -0.8): I = 0.8; ambient 0.1; color (200, 100, 50) ->
# round(c · 0.9) = (180, 90, 45); background (10, 20, 30).
QUAD_OBJ = "v 2 3 0\nv 6 3 0\nv 6 7 0\nv 2 7 0\nf 1 2 3 4\n"
QUAD_SCENE = """\
[image]
width = 8
height = 8
background = [10, 20, 30]

[camera]
eye = [0.0, 0.0, 1.0]
target = [0.0, 0.0, 0.0]
fx = 1.0
fy = 1.0
cx = 0.0
cy = 8.0

[light]
direction = [0.6, 0.0, -0.8]
ambient = 0.1

[[object]]
mesh = "quad.obj"
shading = "flat"
color = [200, 100, 50]
"""


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_cli_png_of_a_flat_quad_is_the_hand_computed_image(tmp_path, capsys, backend):
    """What the CLI-vs-render() tests cannot show: the PNG the command writes is the right
    picture, pixel for pixel, computed by hand (for both backends)."""
    if backend == "gpu" and gpu_unavailable_reason() is not None:
        if os.environ.get("RASTERLAB_REQUIRE_GPU") == "1":
            pytest.fail("RASTERLAB_REQUIRE_GPU=1 but the GPU backend is unavailable")
        pytest.skip("no GPU backend here")
    write(tmp_path / "quad.obj", QUAD_OBJ)
    scene = write(tmp_path / "quad.toml", QUAD_SCENE)
    out_png = tmp_path / "q.png"
    rc, _, err = run(capsys, "render", scene, "-o", out_png, "--backend", backend)
    assert rc == 0, err
    expected = np.zeros((8, 8, 3), np.uint8)
    expected[:, :] = (10, 20, 30)
    expected[1:5, 2:6] = (180, 90, 45)
    mode, pixels = read_png(out_png)
    assert mode == "RGB"
    np.testing.assert_array_equal(pixels, expected)


def test_gpu_backend_unavailable_is_exit_3(tmp_path, capsys, monkeypatch):
    from rasterlab.errors import GpuUnavailableError

    class NoGpu:
        def __init__(self):
            raise GpuUnavailableError("no EGL display")

    fake = type(sys)("gpu_ref")
    fake.GpuBackend = NoGpu
    monkeypatch.setitem(sys.modules, "gpu_ref", fake)
    rc, _, err = run(capsys, "render", "--backend", "gpu", "-o", tmp_path / "g.png", "--size", "8")
    assert rc == 3
    assert one_error_line(err) == (
        "rasterlab: error: GPU backend unavailable: no EGL display"
    )
    monkeypatch.setitem(sys.modules, "gpu_ref", None)  # import gpu_ref -> ImportError
    rc, _, err = run(capsys, "render", "--backend", "gpu", "-o", tmp_path / "g.png", "--size", "8")
    assert rc == 3
    one_error_line(err, "GPU backend unavailable: the GPU backend is not installed")


# --------------------------------------------------------------------------- diff


@pytest.fixture()
def images(tmp_path: Path) -> dict[str, Path]:
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (20, 30, 3), dtype=np.uint8)
    b = a.copy()
    b[:2, :5] = 255 - b[:2, :5]  # 10 of 600 pixels differ a lot
    c = a.copy()
    c[0, 0] = np.clip(c[0, 0].astype(int) + 1, 0, 255)  # within --max-diff
    paths = {}
    for name, im in {"a": a, "b": b, "c": c, "small": a[:10, :10]}.items():
        paths[name] = tmp_path / f"{name}.png"
        Image.fromarray(np.ascontiguousarray(im)).save(paths[name])
    return paths


def test_diff_identical_exit_0(images, capsys):
    rc, out, err = run(capsys, "diff", images["a"], images["a"])
    assert rc == 0, err
    assert "max abs diff" in out and "PASS" in out
    assert run(capsys, "diff", images["a"], images["c"])[0] == 0


def test_diff_different_exit_1(images, capsys):
    rc, out, err = run(capsys, "diff", images["a"], images["b"])
    assert rc == 1
    assert "FAIL" in out and err == ""
    assert run(capsys, "diff", images["a"], images["b"], "--max-bad-fraction", "0.02")[0] == 0
    assert run(capsys, "diff", images["a"], images["c"], "--max-diff", "0")[0] == 1


def test_diff_json(images, capsys):
    rc, out, _ = run(capsys, "diff", images["a"], images["b"], "--json")
    assert rc == 1
    record = json.loads(out)
    for key in ("max_abs", "mean_abs", "rms", "psnr", "bad_fraction", "bad_pixels", "max_diff",
                "coverage_mismatch", "flip_mean", "width", "height", "passed",
                "max_bad_fraction"):
        assert key in record
    assert record["passed"] is False and record["bad_pixels"] == 10
    assert record["max_bad_fraction"] == diff_command.DEFAULT_MAX_BAD_FRACTION
    rc, out, _ = run(capsys, "diff", images["a"], images["a"], "--json")
    assert rc == 0 and json.loads(out)["passed"] is True and json.loads(out)["psnr"] == "inf"


def test_diff_background_reports_coverage(images, capsys):
    rc, out, _ = run(capsys, "diff", images["a"], images["b"], "--json", "--background", "0,0,0")
    assert rc == 1 and json.loads(out)["coverage_mismatch"] is not None


def test_diff_heatmap(images, tmp_path, capsys):
    heat = tmp_path / "heat.png"
    rc, _, _ = run(capsys, "diff", images["a"], images["b"], "--heatmap", heat)
    assert rc == 1
    mode, pixels = read_png(heat)
    assert (mode, pixels.shape) == ("RGB", (20, 30, 3))
    assert pixels[:2, :5].any() and not pixels[5:].any()


def test_diff_size_mismatch_exit_2(images, capsys):
    rc, out, err = run(capsys, "diff", images["a"], images["small"])
    assert rc == 2 and out == ""
    one_error_line(err, "a.png is 30x20 but", "small.png is 10x10")


@pytest.mark.parametrize(
    ("make", "needle"),
    [
        (lambda p: p / "missing.png", "missing.png"),
        (lambda p: write(p / "junk.png", "not an image"), "junk.png"),
        (lambda p: p, "directory"),
    ],
)
def test_diff_bad_input_exit_2(images, tmp_path, capsys, make, needle):
    rc, _, err = run(capsys, "diff", images["a"], make(tmp_path))
    assert rc == 2
    one_error_line(err, needle)


@pytest.mark.parametrize(
    "flags", [["--max-diff", "-1"], ["--max-diff", "x"], ["--max-bad-fraction", "2"],
              ["--background", "1,2"], ["--heatmap", "h.jpg"]]
)
def test_diff_bad_flags_exit_2(images, capsys, flags):
    rc, _, err = run(capsys, "diff", images["a"], images["a"], *flags)
    assert rc == 2
    one_error_line(err, flags[0])


# --------------------------------------------------------------------------- delegation


@pytest.mark.parametrize(("command", "argv"), [
    ("conformance", ["--out", "DIR", "-k", "pat"]),
    ("bench", ["-k", "pat", "--json", "--no-cold"]),
])
def test_conformance_and_bench_are_subcommands_like_the_others(command, argv, monkeypatch):
    """One protocol for every subcommand: rasterlab.commands.<name>.run gets the parsed
    flags; a flag it does not know is a one-line usage error (exit 2) like anywhere."""
    seen = []
    monkeypatch.setattr(cli.command(command), "run", lambda args: seen.append(args) or 7)
    assert cli.main([command, *argv]) == 7
    assert seen[-1].pattern == "pat"
    assert cli.main(["--debug", command, "--no-such-flag"]) == 2
    assert len(seen) == 1


@pytest.mark.parametrize("command", ["conformance", "bench"])
def test_conformance_and_bench_help(command, capsys):
    assert cli.main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: ") and command in out.splitlines()[0]


# --------------------------------------------------------------------------- for real


def test_python_m_rasterlab_real_process(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p))
    cmd = [sys.executable, "-m", "rasterlab", "render"]
    ok = subprocess.run(cmd + ["--size", "16x12", "-o", "out.png"], cwd=tmp_path, env=env,
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.startswith("wrote out.png (16x12, cpu, ")
    assert "Traceback" not in ok.stderr
    assert read_png(tmp_path / "out.png")[1].shape == (12, 16, 3)

    bad = subprocess.run(cmd + ["--size", "0x5"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2
    assert bad.stdout == ""
    one_error_line(bad.stderr, "--size")


def _usage_lines(text: str, command: str) -> str:
    """The usage of ``rasterlab COMMAND`` in a document: its line and the indented lines
    that continue it."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith(f"rasterlab {command} "):
            rest = itertools.takewhile(lambda s: s.startswith(" ") and s.strip(), lines[i + 1:])
            return " ".join([line, *rest])
    raise AssertionError(f"no usage line of rasterlab {command}")


@pytest.mark.parametrize("doc", ["README.md", "docs/contract.md"])
@pytest.mark.parametrize("command", ["render", "diff", "explain"])
def test_documented_usage_lines_name_every_flag(doc, command):
    sub = next(a for a in cli.build_parser()._actions
               if isinstance(a, argparse._SubParsersAction))
    flags = [a.option_strings for a in sub.choices[command]._actions
             if a.option_strings and a.dest not in ("help", "debug")]
    usage = _usage_lines((REPO / doc).read_text(encoding="utf-8"), command)
    assert len(flags) >= 3, command

    def shown(flag: str) -> bool:
        return re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", usage) is not None

    assert [f[-1] for f in flags if not any(shown(x) for x in f)] == []
