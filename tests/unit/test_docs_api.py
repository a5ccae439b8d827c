"""The documented API is the real one: every Python code block of README.md,
docs/library.md and docs/contract.md runs, and every dotted name (``rasterlab.x.y``,
``cpu_raster.x``, ``gpu_ref.x``) and source path (``rasterlab/x.py``) the project's
documents mention exists, so the docs cannot drift from the code.

A block's placeholders (the files ``scene.toml``, ``teapot.toml``, ``model.obj``,
``expected.png`` (the render of scene.toml), a folder ``submissions``, the arrays
``actual``, ``expected``, ``positions``, ``faces``, a ``tm`` with vertices and faces,
``my_project.my_renderer``) are given by :func:`_placeholders`; the blocks of one
document run in order in one namespace, as a reader reads them. A block that defines
``test_*`` functions has them called, with a stand-in ``image_snapshot`` that records
what it was given. The GPU is not needed: the blocks import gpu_ref but draw on the CPU.
"""

from __future__ import annotations

import importlib
import re
import shutil
import sys
import types
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
RUN = ("README.md", "docs/library.md", "docs/contract.md")
MENTIONS = ("README.md", "CONTRIBUTING.md", *(p.relative_to(REPO).as_posix()
                                             for p in sorted((REPO / "docs").glob("*.md"))))
BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def _blocks(doc: str) -> list[tuple[int, str]]:
    text = (REPO / doc).read_text(encoding="utf-8")
    return [(text[:m.start()].count("\n") + 1, m.group(1)) for m in BLOCK.finditer(text)]


def _placeholders(folder: Path) -> dict:
    """The names the documents' blocks take as given, made real in ``folder`` (the cwd)."""
    import cpu_raster
    from rasterlab import load_scene
    from rasterlab.io.images import save_png
    from rasterlab.paths import assets_dir
    from rasterlab.scene import apply_overrides
    from rasterlab.views import turntable

    demo = assets_dir() / "demo"
    for item in demo.iterdir():
        if item.is_file():
            shutil.copy(item, folder / item.name)
    for name in ("scene.toml", "teapot.toml"):
        shutil.copy(demo / "demo.toml", folder / name)
    obj = next(p for p in sorted(demo.glob("*.obj")))
    shutil.copy(obj, folder / "model.obj")
    scene = apply_overrides(load_scene(folder / "scene.toml"), size=(64, 48))
    image = cpu_raster.render(load_scene(folder / "scene.toml")).color  # its own size
    save_png(folder / "expected.png", image)
    (folder / "submissions").mkdir()
    shutil.copy(folder / "expected.png", folder / "submissions" / "alice.png")
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    mine = types.ModuleType("my_project")
    mine.my_renderer = lambda path: cpu_raster.render(load_scene(path)).color
    sys.modules["my_project"] = mine
    return {
        "cpu_raster": cpu_raster, "scene": scene, "cameras": turntable(scene.camera, 2),
        "actual": image.copy(), "expected": image, "positions": positions, "faces": faces,
        "tm": types.SimpleNamespace(vertices=positions, faces=faces),
        "K": np.array([[60.0, 0.0, 31.5], [0.0, 60.0, 23.5], [0.0, 0.0, 1.0]]),
        "world_to_camera": np.diag([1.0, -1.0, -1.0, 1.0]) + np.eye(4, k=3) * 0.0,
        "width": 64, "height": 48,
        "render_views": cpu_raster.render_views,
    }


@pytest.mark.parametrize("doc", RUN)
def test_the_code_blocks_run(doc, tmp_path, monkeypatch):
    blocks = _blocks(doc)
    assert blocks, f"{doc} has no python block"
    monkeypatch.chdir(tmp_path)
    namespace = _placeholders(tmp_path)
    namespace["world_to_camera"][2, 3] = 4.0  # the camera 4 units in front of the mesh
    namespace["__file__"] = str(tmp_path / "test_doc.py")
    shown = []
    try:
        for line, code in blocks:
            before = set(namespace)
            try:
                exec(compile(code, f"{doc}:{line}", "exec"), namespace)
                for name in sorted(set(namespace) - before):
                    if name.startswith("test_") and callable(namespace[name]):
                        fn = namespace[name]
                        args = fn.__code__.co_varnames[:fn.__code__.co_argcount]
                        fn(*[shown.append if a == "image_snapshot" else None for a in args])
            except Exception as e:
                raise AssertionError(f"{doc}:{line}: the block fails: {e!r}") from e
    finally:
        sys.modules.pop("my_project", None)
    for image in shown:  # what a block handed image_snapshot: a picture
        assert isinstance(image, np.ndarray) and image.ndim == 3 and image.dtype == np.uint8


DOTTED = re.compile(r"(?<![\w./-])((?:rasterlab|cpu_raster|gpu_ref)(?:\.[A-Za-z_]\w*)+)")
PATH = re.compile(r"(?<![\w./-])((?:rasterlab|cpu_raster|gpu_ref|tools|shaders|tests|assets)"
                  r"/[\w./-]*\w)")


def _resolves(dotted: str) -> bool:
    """``dotted`` is a module, or a module's attribute (a class's, a dataclass field's)."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        for attr in parts[k:]:
            fields = getattr(obj, "__dataclass_fields__", {})
            if attr in fields:
                obj = fields[attr]
                continue
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("doc", MENTIONS)
def test_every_name_and_path_the_docs_mention_exists(doc):
    text = (REPO / doc).read_text(encoding="utf-8")
    prose = re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)  # blocks show your project
    missing = sorted({n.rstrip(".") for n in DOTTED.findall(text)
                      if not n.endswith((".py", ".md", ".toml", ".png", ".npz", ".obj"))
                      and not _resolves(n.rstrip("."))})
    paths = sorted({p.rstrip(".") for p in PATH.findall(prose)  # built folders aside:
                    if "*" not in p and "shipped-kernels" not in p and "__pycache__" not in p
                    and not (REPO / p.rstrip(".")).exists()})
    assert (missing, paths) == ([], []), f"{doc} names what is not there"


def test_the_name_finder_finds_a_stale_name():
    """The checks themselves: a moved module and a missing path are caught."""
    assert _resolves("rasterlab.diff.compare.compare_images")
    assert _resolves("rasterlab.scene.Camera.from_opencv")
    assert not _resolves("rasterlab.nowhere.compare")  # a module that is not there
    assert not _resolves("rasterlab.diff.compare.no_such_function")
    assert DOTTED.findall("see `rasterlab.nowhere.explain` and") == ["rasterlab.nowhere.explain"]
    assert PATH.findall("(rasterlab/nowhere/judge.py)") == ["rasterlab/nowhere/judge.py"]
