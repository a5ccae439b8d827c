"""The layering of the packages (CONTRIBUTING.md "Layout"), held by parsing every module's imports.

- ``rasterlab`` (the core) imports neither backend, nor numba, nor moderngl; the one
  exception is ``rasterlab/obj_fast.py``, the compiled OBJ fast path, which imports numba
  and which the core imports only inside ``rasterlab.obj.parse_obj_bytes`` (lazily);
- ``cpu_raster`` does not import ``gpu_ref`` (nor moderngl); ``gpu_ref`` does not import
  ``cpu_raster`` (nor numba);
- only ``rasterlab.check`` and ``rasterlab.cli`` import both backends, and only inside
  functions (lazily), so that importing them, ``rasterlab --help`` and ``rasterlab diff``
  load no numba and no moderngl.
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BACKENDS = ("cpu_raster", "gpu_ref")
HEAVY = ("numba", "moderngl", "glcontext", "llvmlite")


def _modules(package: str) -> list[Path]:
    return sorted((REPO / package).rglob("*.py"))


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(top-level module name, at module level?) for every import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    in_function = {id(sub) for node in ast.walk(tree)
                   if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                   for sub in ast.walk(node)}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the file's package
                pkg = path.relative_to(REPO).parts[:-1]
                base = list(pkg[: len(pkg) - node.level + 1])
                names = [".".join(base + ([node.module] if node.module else []))]
            else:
                names = [node.module or ""]
        else:
            continue
        for name in names:
            found.append((name.split(".")[0], id(node) not in in_function))
    return found


def test_every_package_has_modules():
    for package in ("rasterlab", "rasterlab/check", "cpu_raster", "gpu_ref"):
        assert _modules(package), package


# the core's numba modules: the compiled OBJ fast path, and the cache of the kernels
# compiled at install time, which every kernel module imports (CONTRIBUTING.md "Layout")
NUMBA_MODULES = ("rasterlab/obj_fast.py", "rasterlab/kernel_cache.py")


@pytest.mark.parametrize("path", _modules("rasterlab"), ids=lambda p: str(p.relative_to(REPO)))
def test_core_and_tools_import_rules(path: Path):
    rel = path.relative_to(REPO).as_posix()
    is_tool = rel.startswith("rasterlab/check/") or rel == "rasterlab/cli.py"
    for name, at_top in _imports(path):
        if rel in NUMBA_MODULES and name in ("numba", "llvmlite"):
            continue
        if name in BACKENDS or name in HEAVY:
            assert is_tool, f"{rel}: the core imports {name}"
            assert not at_top, f"{rel}: imports {name} at module level (must be lazy)"


def _imports_of_module(path: Path, module: str) -> list[bool]:
    """For each import of ``module`` (``import module`` or ``from pkg import leaf``) in
    the file: whether it is at module level."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    in_function = {id(sub) for node in ast.walk(tree)
                   if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                   for sub in ast.walk(node)}
    pkg, _, leaf = module.rpartition(".")
    found = []
    for node in ast.walk(tree):
        hit = (isinstance(node, ast.Import) and any(a.name == module for a in node.names)) or (
            isinstance(node, ast.ImportFrom) and (node.module == module or (
                node.module == pkg and any(a.name == leaf for a in node.names))))
        if hit:
            found.append(id(node) not in in_function)
    return found


@pytest.mark.parametrize("path", _modules("rasterlab"), ids=lambda p: str(p.relative_to(REPO)))
def test_the_numba_module_is_imported_only_lazily(path: Path):
    """rasterlab.obj_fast (numba) is imported only inside functions, and only by obj.py."""
    rel = path.relative_to(REPO).as_posix()
    found = _imports_of_module(path, "rasterlab.obj_fast")
    assert not any(found), f"{rel}: imports rasterlab.obj_fast at module level"
    if found:
        assert rel == "rasterlab/obj.py", f"{rel}: only rasterlab/obj.py imports obj_fast"


@pytest.mark.parametrize("path", _modules("rasterlab"), ids=lambda p: str(p.relative_to(REPO)))
def test_the_kernel_cache_is_imported_by_numba_modules_only(path: Path):
    """rasterlab.kernel_cache (numba) is imported at module level only by a module that
    imports numba itself; elsewhere in the core only inside functions."""
    rel = path.relative_to(REPO).as_posix()
    found = _imports_of_module(path, "rasterlab.kernel_cache")
    if any(found):
        assert rel in NUMBA_MODULES, f"{rel}: imports rasterlab.kernel_cache at module level"


@pytest.mark.parametrize(("package", "forbidden"), [
    ("cpu_raster", ("gpu_ref", "moderngl", "glcontext")),
    ("gpu_ref", ("cpu_raster", "numba", "llvmlite")),
])
def test_backends_do_not_import_each_other(package: str, forbidden: tuple[str, ...]):
    for path in _modules(package):
        for name, _ in _imports(path):
            assert name not in forbidden, f"{path.relative_to(REPO)} imports {name}"


def _loaded_after(code: str) -> set[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(REPO), os.environ.get("PYTHONPATH", "")) if p))
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout
    return {m.split(".")[0] for m in json.loads(out.splitlines()[-1])}


@pytest.mark.parametrize("code", [
    "import rasterlab, rasterlab.check, rasterlab.cli, rasterlab.prepare, rasterlab.obj",
    "from rasterlab import cli\ntry:\n    cli.main(['--help'])\nexcept SystemExit:\n    pass",
    "from rasterlab import cli\ntry:\n    cli.main(['render', '--help'])\nexcept SystemExit:\n"
    "    pass",
])
def test_help_and_core_load_neither_numba_nor_moderngl(code: str):
    loaded = _loaded_after(code)
    assert not loaded & set(HEAVY + BACKENDS), sorted(loaded & set(HEAVY + BACKENDS))


def test_diff_loads_neither_numba_nor_moderngl(tmp_path):
    import numpy as np
    from PIL import Image

    a = tmp_path / "a.png"
    Image.fromarray(np.zeros((4, 4, 3), np.uint8)).save(a)
    loaded = _loaded_after(
        "from rasterlab import cli\n"
        f"rc = cli.main(['diff', {json.dumps(str(a))}, {json.dumps(str(a))}])\n"
        "assert rc == 0, rc")
    assert not loaded & set(HEAVY + BACKENDS), sorted(loaded & set(HEAVY + BACKENDS))


def test_small_obj_loads_no_numba():
    """A small OBJ read with the default parser ("auto") in a process without numba: the
    general parser, no numba import (it pays only from obj.FAST_MIN_BYTES on)."""
    path = REPO / "tests" / "data" / "obj" / "crlf.obj"
    loaded = _loaded_after(f"from rasterlab.obj import load_obj\nload_obj({str(path)!r})")
    assert "numba" not in loaded


def test_gpu_backend_loads_no_numba():
    loaded = _loaded_after("import gpu_ref")
    assert "numba" not in loaded and "cpu_raster" not in loaded


def test_cpu_backend_loads_no_moderngl():
    loaded = _loaded_after("import cpu_raster")
    assert "moderngl" not in loaded and "gpu_ref" not in loaded


def _full_imports(path: Path) -> set[str]:
    """Every absolute module name ``path`` imports (at any level)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module)
    return names


@pytest.mark.parametrize(("module", "forbidden"), [
    ("rasterlab/transform.py", "rasterlab.scene"),   # matrices know no scene types
    ("rasterlab/mesh.py", "rasterlab.obj"),          # Material lives in rasterlab.mtl
    ("rasterlab/mtl.py", "rasterlab.obj"),
    ("rasterlab/limits.py", "rasterlab"),            # the limits depend on nothing
])
def test_rooms_do_not_lean_on_each_other(module, forbidden):
    imported = _full_imports(REPO / module)
    assert not any(n == forbidden or n.startswith(forbidden + ".") for n in imported), imported


def test_no_module_but_the_numba_kernels_is_over_700_lines():
    kernels = {"rasterlab/obj_fast.py"}
    long = {}
    for package in ("rasterlab", "cpu_raster", "gpu_ref", "assets", "tools"):
        for path in (REPO / package).rglob("*.py"):
            rel = path.relative_to(REPO).as_posix()
            n = len(path.read_text(encoding="utf-8").splitlines())
            if n > 700 and rel not in kernels:
                long[rel] = n
    assert not long, long


def test_each_limit_is_defined_once():
    """rasterlab/limits.py is each limit's home: no other module of the packages assigns
    one of its names at module level (they import it)."""
    import re

    from rasterlab import limits

    names = [n for n in vars(limits) if n.isupper()]
    assert "MAX_LIGHTS" in names and "MAX_COORDINATE" in names
    pattern = re.compile(rf"^({'|'.join(names)})\s*(:[^=]*)?=", re.M)
    copies = {}
    for package in ("rasterlab", "cpu_raster", "gpu_ref"):
        for path in (REPO / package).rglob("*.py"):
            rel = path.relative_to(REPO).as_posix()
            if rel != "rasterlab/limits.py":
                found = pattern.findall(path.read_text(encoding="utf-8"))
                if found:
                    copies[rel] = [f[0] for f in found]
    assert copies == {}
