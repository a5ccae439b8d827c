"""``rasterlab render --backend gpu`` with ``--ids`` / ``--normals`` / ``--turntable``
(docs/contract.md §11): the files hold what gpu_ref draws, and the ids agree with the
CPU's wherever both drew. Skipped without EGL / OpenGL 3.3 (failed under
``RASTERLAB_REQUIRE_GPU=1``), as the rest of tests/gpu.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
from PIL import Image

from rasterlab import cli
from rasterlab.io.maps import id_colors
from rasterlab.scene import apply_overrides, load_scene
from rasterlab.views import turntable

SIZE = (64, 48)
SMALL = ["--size", f"{SIZE[0]}x{SIZE[1]}"]


def run(capsys, *argv: str | os.PathLike[str]) -> tuple[int, str, str]:
    rc = cli.main([os.fspath(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def read_png(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        assert im.mode == "RGB"
        return np.asarray(im.convert("RGB"))


def test_gpu_ids_and_normals_files(gpu_available, tmp_path, capsys):
    import cpu_raster

    ids, ids_png = tmp_path / "ids.npy", tmp_path / "ids.png"
    normals = tmp_path / "n.npy"
    rc, out, err = run(capsys, "render", "--backend", "gpu", "-o", tmp_path / "g.png",
                       "--ids", ids, "--normals", normals, *SMALL)
    assert rc == 0, err
    assert ", gpu, " in out and f", ids {ids}" in out
    gpu_ids, gpu_n = np.load(ids), np.load(normals)
    assert gpu_ids.dtype == np.int32 and gpu_ids.shape == SIZE[::-1]
    assert gpu_n.dtype == np.float32 and gpu_n.shape == (*SIZE[::-1], 3)
    drawn = gpu_ids >= 0
    assert drawn.any() and (~drawn).any() and not gpu_n[~drawn].any()
    np.testing.assert_allclose(np.linalg.norm(gpu_n[drawn], axis=-1), 1.0, atol=1e-5)

    # the same ids as the CPU's wherever both drew (docs/contract.md §11)
    cpu = cpu_raster.render(apply_overrides(load_scene(None), size=SIZE))
    both = drawn & cpu.coverage
    assert both.sum() > 0.99 * drawn.sum()
    np.testing.assert_array_equal(gpu_ids[both], cpu.object_id[both])

    rc, _, err = run(capsys, "render", "--backend", "gpu", "-o", tmp_path / "g.png",
                     "--ids", ids_png, *SMALL)
    assert rc == 0, err
    np.testing.assert_array_equal(read_png(ids_png), id_colors(gpu_ids))


def test_gpu_turntable_frames_equal_gpu_renders(gpu_available, tmp_path, capsys):
    import gpu_ref

    folder = tmp_path / "spin"
    rc, out, err = run(capsys, "render", "--backend", "gpu", "--turntable", "3",
                       "-o", f"{folder}/", *SMALL)
    assert rc == 0, err
    assert "turntable [" in err and "3/3" in err
    scene = apply_overrides(load_scene(None), size=SIZE)
    cameras = turntable(scene.camera, 3)
    for k in range(3):
        want = gpu_ref.render(dataclasses.replace(scene, camera=cameras[k]), maps=False)
        np.testing.assert_array_equal(read_png(folder / f"frame_00{k}.png"), want.color)
