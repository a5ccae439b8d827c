"""Loading the GLSL sources in ``shaders/`` and compiling them with clear errors.

A stage is assembled as: ``#version 330 core``, the ``#define``s of every enum member
(:func:`rasterlab.enums.glsl_defines`: ``SHADING_PHONG``, ``WRAP_CLAMP``, ...), those of
its variant, ``lighting.glsl``, then the stage file; each part starts with a
``#line 1 N`` directive so the compiler's "N:LINE" in an error message names the file and
line it came from.
"""

from __future__ import annotations

import re
from pathlib import Path

from rasterlab.enums import Interpolation, Shading, glsl_defines
from rasterlab.errors import RasterlabError
from rasterlab.limits import MAX_LIGHTS, MAX_SHADOWS
from rasterlab.paths import shaders_dir
from rasterlab.shadow import glsl_defines as shadow_defines

LIBRARY = "lighting.glsl"


class ShaderError(RasterlabError):
    """A shader failed to compile or link; names the shader file and line."""


def read_shader(name: str, folder: Path | None = None) -> str:
    path = (folder or shaders_dir()) / name
    try:
        return path.read_text(encoding="utf-8")
    except OSError as e:
        raise ShaderError(f"cannot read shader: {e.strerror}", path) from None


def assemble(stage_file: str, defines: dict[str, str], folder: Path | None = None
             ) -> tuple[str, list[Path]]:
    """The full source of one stage, and the files by source-string number (1-based)."""
    folder = folder or shaders_dir()
    files = [folder / LIBRARY, folder / stage_file]
    parts = ["#version 330 core"]
    every = {**glsl_defines(), **shadow_defines(), "MAX_LIGHTS": str(MAX_LIGHTS), **defines}
    parts += [f"#define {k} {v}" for k, v in every.items()]
    for number, path in enumerate(files, start=1):
        parts.append(f"#line 1 {number}")
        parts.append(read_shader(path.name, folder))
    return "\n".join(parts) + "\n", files


_LOCATION = re.compile(r"(?m)^\s*(?:ERROR:\s*)?(\d+):(\d+)(?:\((\d+)\))?:?\s*(.*)$")


def explain(log: str, files: list[Path]) -> tuple[Path | None, int | None, str]:
    """(file, line, message) of the first located error in a compiler log."""
    for m in _LOCATION.finditer(log):
        number, line, message = int(m.group(1)), int(m.group(2)), m.group(4).strip()
        if 1 <= number <= len(files):
            return files[number - 1], line, message
    first = next((ln.strip() for ln in log.splitlines() if ln.strip()), log.strip())
    return None, None, first


def variant_defines(interpolation: Interpolation, shading: Shading, n_lights: int,
                    n_shadows: int, maps: bool = False) -> dict[str, str]:
    """The #defines of one variant of mesh.vert / mesh.frag (see mesh.vert): INTERP,
    SHADING, LIGHT_COUNT (1..MAX_LIGHTS), SHADOW_COUNT (0..MAX_SHADOWS) and MAPS (1: the
    object id and normal outputs too)."""
    if not 1 <= n_lights <= MAX_LIGHTS or not 0 <= n_shadows <= MAX_SHADOWS:
        raise ValueError(f"no shader variant for {n_lights} lights and {n_shadows} shadows")
    interp = "smooth" if interpolation == Interpolation.PERSPECTIVE else "noperspective"
    return {"INTERP": interp, "SHADING": str(int(shading)), "LIGHT_COUNT": str(n_lights),
            "SHADOW_COUNT": str(n_shadows), "MAPS": "1" if maps else "0"}


def compile_program(ctx, defines: dict[str, str], folder: Path | None = None,
                    stages: tuple[str, str] = ("mesh.vert", "mesh.frag")):
    """Compile a vertex and a fragment stage (default mesh.vert + mesh.frag; each with
    lighting.glsl) into a ModernGL program."""
    import moderngl

    vs, vs_files = assemble(stages[0], defines, folder)
    fs, fs_files = assemble(stages[1], defines, folder)
    try:
        return ctx.program(vertex_shader=vs, fragment_shader=fs)
    except moderngl.Error as e:
        log = str(e)
        # moderngl names the failing stage on a line of its own: "fragment_shader"
        stage = next((ln.strip() for ln in log.splitlines()
                      if ln.strip() in ("vertex_shader", "fragment_shader", "Program")), "")
        if stage == "Program":
            reason = next((ln.strip() for ln in log.splitlines()
                           if ln.strip().lower().startswith("error")), log.strip())
            raise ShaderError(f"shaders do not link: {reason}", vs_files[-1]) from None
        files = fs_files if stage == "fragment_shader" else vs_files
        path, line, message = explain(log, files)
        raise ShaderError(f"shader does not compile: {message}", path, line) from None
