"""The first-run compilation of the course kernels (not compiled by the install): the CLI
says so once."""

from __future__ import annotations

from rasterlab import cli
from rasterlab.commands import render as render_command
from rasterlab.course.standins import write_standin


def test_course_render_says_it_compiles_only_when_not_cached(tmp_path, capsys, monkeypatch):
    from cpu_raster import warmup

    write_standin(tmp_path)
    scene = tmp_path / "lab.toml"
    scene.write_text(
        '[image]\nwidth = 24\nheight = 24\n'
        '[camera]\nfx = 20.0\nfy = 20.0\ncx = 12.0\ncy = 12.0\n'
        '[render]\nconventions = "course"\n'
        '[[object]]\nmesh = "model_1.obj"\nshading = "flat"\ntexture = "none"\n'
        'translate = [0.0, 0.0, 3.0]\n')
    compiled = []
    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: not course)
    monkeypatch.setattr(warmup, "compile_course", lambda: compiled.append(True))
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "a.png")]) == 0
    assert capsys.readouterr().err.splitlines() == [render_command.COURSE_COMPILING_NOTE]
    assert compiled == [True]
    monkeypatch.setattr(warmup, "kernels_cached", lambda course=False: True)
    assert cli.main(["render", str(scene), "-o", str(tmp_path / "b.png")]) == 0
    assert capsys.readouterr().err == ""
