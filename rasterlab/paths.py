"""Where the shipped data lives: ``shaders/`` and ``assets/``.

In a source checkout (or an editable install) they are the repository's top-level folders;
in a wheel they are installed as the data packages ``rasterlab_shaders`` and
``rasterlab_assets`` (see pyproject.toml).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path


def _data_dir(package: str, folder: str) -> Path:
    checkout = Path(__file__).resolve().parent.parent / folder
    if checkout.is_dir():
        return checkout
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    raise FileNotFoundError(f"rasterlab data folder {folder!r} is not installed")


def shaders_dir() -> Path:
    """The folder with the GLSL sources (*.vert, *.frag, *.glsl)."""
    return _data_dir("rasterlab_shaders", "shaders")


def assets_dir() -> Path:
    """The folder with the demo scene (``demo/``) and example scenes (``scenes/``)."""
    return _data_dir("rasterlab_assets", "assets")


def demo_scene_path() -> Path:
    """The built-in demo scene file."""
    return assets_dir() / "demo" / "demo.toml"


def models_dir() -> Path | None:
    """The shared real models (``../shared/models`` beside the checkout), or None.

    ``RASTERLAB_MODELS`` names another folder. The current directory's ``../shared/models``
    and ``shared/models`` are tried too, so an installed copy finds them when run from the
    checkout.
    """
    import os

    env = os.environ.get("RASTERLAB_MODELS")
    candidates = [Path(env)] if env else []
    candidates += [
        Path(__file__).resolve().parent.parent.parent / "shared" / "models",
        Path.cwd().parent / "shared" / "models",
        Path.cwd() / "shared" / "models",
    ]
    for c in candidates:
        if c.is_dir():
            return c.resolve()
    return None
