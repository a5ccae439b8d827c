"""gpu_ref.render and ``rasterlab render --backend gpu`` on course scenes (docs/contract.md
§7): the same picture as the CPU within the course conformance tolerance (the cases of
rasterlab.conformance.cases hold each mode to its own)."""

from __future__ import annotations

import numpy as np

from rasterlab import load_scene
from rasterlab.cli import main
from rasterlab.conformance.cases import COURSE_FILL, COURSE_POINTS
from rasterlab.course.standins import write_standin
from rasterlab.diff.compare import compare_images
from rasterlab.io.images import load_rgb

SCENE = """
[image]
width = 200
height = 180
[camera]
fx = 420.0
fy = 420.0
cx = 100.0
cy = 30.0
[render]
conventions = "course"
mode = "{mode}"
[[object]]
mesh = "model_1.obj"
texture = "bunny-atlas.jpg"
shading = "gouraud"
translate = [-0.002, -0.01, 0.3]
rotate = [10.0, 30.0, 0.0]
"""


def _scene(tmp_path, mode="fill"):
    write_standin(tmp_path)
    path = tmp_path / f"{mode}.toml"
    path.write_text(SCENE.format(mode=mode), encoding="utf-8")
    return path


def test_gpu_render_dispatches_on_conventions(tmp_path, gpu_available):
    import cpu_raster
    import gpu_ref

    for mode, tol in (("fill", COURSE_FILL), ("points", COURSE_POINTS)):
        scene = load_scene(_scene(tmp_path, mode))
        cpu, gpu = cpu_raster.render(scene), gpu_ref.render(scene)
        m = compare_images(gpu.color, cpu.color, max_diff=tol.max_diff,
                           coverage_a=gpu.coverage, coverage_b=cpu.coverage)
        assert m.within(max_bad_fraction=tol.max_bad_fraction,
                        max_coverage_fraction=tol.max_coverage_fraction), m.format()
        assert cpu.coverage.sum() > (1000 if mode == "fill" else 100)
        if mode == "fill":  # the camera z, from float32 depth: the GPU interpolates it
            # in float32 (on the stand-in's 30,338 small triangles a few pixels are 2e-5
            # off relatively, about 170 float32 steps), the CPU in float64
            both = cpu.coverage & gpu.coverage
            assert np.allclose(gpu.depth[both], cpu.depth[both], rtol=1e-4)


def test_cli_backend_gpu(tmp_path, capsys, gpu_available):
    path = _scene(tmp_path)
    assert main(["render", str(path), "--backend", "gpu", "-o", str(tmp_path / "g.png")]) == 0
    assert main(["render", str(path), "-o", str(tmp_path / "c.png")]) == 0
    m = compare_images(load_rgb(tmp_path / "g.png"), load_rgb(tmp_path / "c.png"))
    assert m.bad_fraction <= COURSE_FILL.max_bad_fraction
