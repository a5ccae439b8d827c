"""The layering of the packages (CONTRIBUTING.md "Layout"), held by parsing every module's imports.

Four layers, each importing only its own and those below it:

1. the core: ``rasterlab`` but the tools and the top (scene, io, course, mesh, prepare,
   views, ...). It imports neither backend, nor numba, nor moderngl; the numba modules
   of the core are the compiled OBJ reader (``rasterlab/io/obj_fast.py`` and
   ``obj_bytes.py``, imported only inside ``rasterlab.io.obj``) and the kernel cache;
2. the backends: ``cpu_raster`` (no moderngl, no gpu_ref) and ``gpu_ref`` (no numba, no
   cpu_raster), on the core;
3. the tools: ``rasterlab.diff``, ``rasterlab.conformance``, ``rasterlab.grading``,
   ``rasterlab.bench`` and ``rasterlab.backends``, which import the backends only inside
   functions, so that importing them loads neither numba nor moderngl;
4. the top: ``rasterlab.cli``, ``rasterlab.commands``, ``rasterlab.distributed`` and the
   package's face ``rasterlab/__init__.py`` (``rasterlab.explain`` on first use).

No import circles at all: the strongly connected components of the graph of every import
(module level and inside functions) are single modules. No private name (``_x``) is
imported from a module of another package.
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
    for package in ("rasterlab", "rasterlab/io", "rasterlab/scene", "rasterlab/course",
                    "rasterlab/diff", "rasterlab/conformance", "rasterlab/grading",
                    "rasterlab/bench", "rasterlab/commands", "cpu_raster", "gpu_ref"):
        assert _modules(package), package


# the core's numba modules: the compiled OBJ fast path, and the cache of the kernels
# compiled at install time, which every kernel module imports (CONTRIBUTING.md "Layout")
NUMBA_MODULES = ("rasterlab/io/obj_fast.py", "rasterlab/io/obj_bytes.py",
                 "rasterlab/kernel_cache.py")


TOOLS = ("rasterlab/diff/", "rasterlab/conformance/", "rasterlab/grading/", "rasterlab/bench/",
         "rasterlab/backends.py")
# rasterlab/__init__.py is the public face of every layer: it imports the core's types
# and, on first use, rasterlab.explain and rasterlab.grade (rasterlab.grading.api)
TOP = ("rasterlab/cli.py", "rasterlab/commands/", "rasterlab/distributed.py",
       "rasterlab/__main__.py", "rasterlab/__init__.py")


def layer(rel: str) -> int:
    """The layer of a module path (1 core, 2 backends, 3 tools, 4 top), see above."""
    if rel.startswith(BACKENDS):
        return 2
    if rel.startswith(TOOLS):
        return 3
    if rel.startswith(TOP):
        return 4
    return 1


def _module_paths() -> dict[str, Path]:
    """Every module of the three packages by dotted name."""
    out = {}
    for package in ("rasterlab", *BACKENDS):
        for p in _modules(package):
            parts = list(p.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = p
    return out


def _import_graph() -> dict[str, set[str]]:
    """module -> the modules of the tree it imports anywhere (module level or inside a
    function; ``from pkg import mod`` counts as an import of ``pkg.mod``)."""
    paths = _module_paths()

    def resolve(name: str) -> str | None:
        while name and name not in paths:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in paths}
    for mod, path in paths.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    parts = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    parts = parts[: len(parts) - node.level + 1]
                    base = ".".join(parts + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" for a in node.names]
            for t in targets:
                r = resolve(t)
                if r is not None and r != mod:
                    graph[mod].add(r)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    assert strongly_connected(_import_graph()) == []


def test_the_circle_finder_finds_a_circle():
    """The finder itself: a -> b -> c -> a is one component, d alone is none."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set()}
    assert strongly_connected(graph) == [["a", "b", "c"]]


def test_each_layer_imports_only_its_own_and_below():
    paths = _module_paths()
    wrong = []
    for mod, targets in _import_graph().items():
        rel = paths[mod].relative_to(REPO).as_posix()
        for t in targets:
            trel = paths[t].relative_to(REPO).as_posix()
            if layer(trel) > layer(rel):
                wrong.append(f"{rel} imports {trel}")
    assert wrong == []


@pytest.mark.parametrize("path", _modules("rasterlab"), ids=lambda p: str(p.relative_to(REPO)))
def test_core_and_tools_import_rules(path: Path):
    rel = path.relative_to(REPO).as_posix()
    for name, at_top in _imports(path):
        if rel in NUMBA_MODULES and name in ("numba", "llvmlite"):
            continue
        if name in BACKENDS or name in HEAVY:
            assert layer(rel) >= 3, f"{rel}: the core imports {name}"
            assert not at_top, f"{rel}: imports {name} at module level (must be lazy)"


def test_no_private_name_crosses_a_package():
    """``from a.b import _x`` only where ``a`` is the importer's own package."""
    found = []
    for package in ("rasterlab", *BACKENDS, "assets", "tools"):
        for path in (REPO / package).rglob("*.py"):
            own = ".".join(path.relative_to(REPO).parent.parts)
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            for node in ast.walk(tree):
                if not (isinstance(node, ast.ImportFrom) and node.module and not node.level):
                    continue
                is_pkg = (REPO / Path(*node.module.split("."))).is_dir()
                source = node.module if is_pkg else node.module.rpartition(".")[0]
                for a in node.names:
                    if a.name.startswith("_") and not a.name.startswith("__") and source != own:
                        found.append(f"{path.relative_to(REPO)}: {node.module}.{a.name}")
    assert found == []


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
    """rasterlab.io.obj_fast (numba) is imported only inside functions, and only by obj.py."""
    rel = path.relative_to(REPO).as_posix()
    found = _imports_of_module(path, "rasterlab.io.obj_fast")
    assert not any(found), f"{rel}: imports rasterlab.io.obj_fast at module level"
    if found:
        assert rel == "rasterlab/io/obj.py", f"{rel}: only rasterlab/io/obj.py imports obj_fast"
    bytes_found = _imports_of_module(path, "rasterlab.io.obj_bytes")
    if bytes_found:
        assert rel == "rasterlab/io/obj_fast.py", f"{rel}: only obj_fast imports obj_bytes"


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
    "import rasterlab, rasterlab.diff, rasterlab.cli, rasterlab.prepare, rasterlab.io.obj,"
    " rasterlab.grading.explain, rasterlab.conformance.cases, rasterlab.bench.renders",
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
    loaded = _loaded_after(f"from rasterlab.io.obj import load_obj\nload_obj({str(path)!r})")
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
    ("rasterlab/mesh.py", "rasterlab.io.obj"),          # Material lives in rasterlab.io.mtl
    ("rasterlab/io/mtl.py", "rasterlab.io.obj"),
    ("rasterlab/limits.py", "rasterlab"),            # the limits depend on nothing
])
def test_rooms_do_not_lean_on_each_other(module, forbidden):
    imported = _full_imports(REPO / module)
    assert not any(n == forbidden or n.startswith(forbidden + ".") for n in imported), imported


def test_no_module_is_over_700_lines():
    long = {}
    for package in ("rasterlab", "cpu_raster", "gpu_ref", "assets", "tools"):
        for path in (REPO / package).rglob("*.py"):
            rel = path.relative_to(REPO).as_posix()
            n = len(path.read_text(encoding="utf-8").splitlines())
            if n > 700:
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


def test_the_wheel_ships_every_package():
    """pyproject's [tool.setuptools] packages are exactly the folders with an __init__.py
    (a package left out is missing from the install; one that is not there fails it)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(REPO).parts)
             for package in ("rasterlab", *BACKENDS) for p in (REPO / package).rglob("__init__.py")}
    assert found == {p for p in listed if not p.startswith(("rasterlab_shaders",
                                                            "rasterlab_assets"))}
