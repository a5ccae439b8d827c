"""The scene's choices, each declared once: a string in the scene file, an int in the kernels.

Every choice of the scene file that a backend switches on is an :class:`enum.IntEnum`
here. The scene file and the CLI spell a member by its lower-case name
(:func:`choices`); :mod:`rasterlab.prepare` turns the strings into members; the CPU
kernels compare with the members (numba treats IntEnum members as compile-time
constants); GLSL gets the same values as ``#define``s (:func:`glsl_defines`, added by
``gpu_ref.shaders.assemble``), e.g. ``SHADING_PHONG`` is ``2`` in mesh.frag.
"""

from __future__ import annotations

from enum import IntEnum


class Shading(IntEnum):
    """How the diffuse and specular terms are made (docs/contract.md §4, §8)."""

    FLAT = 0  # per face, from the triangle's normal
    GOURAUD = 1  # per corner, interpolated
    PHONG = 2  # normals interpolated, lit per pixel


class Interpolation(IntEnum):
    """How attributes are interpolated across a triangle."""

    PERSPECTIVE = 0  # GLSL smooth
    AFFINE = 1  # GLSL noperspective: the lectures' screen-space barycentrics


class Filter(IntEnum):
    """Texture filter (no mipmaps)."""

    NEAREST = 0  # GL_NEAREST
    BILINEAR = 1  # GL_LINEAR


class Wrap(IntEnum):
    """Texture wrap mode, for u and v alike."""

    REPEAT = 0  # GL_REPEAT
    CLAMP = 1  # GL_CLAMP_TO_EDGE


class Cull(IntEnum):
    """Face culling by window-space winding (counter-clockwise front)."""

    BACK = 0
    NONE = 1


class Specular(IntEnum):
    """The highlight model of docs/contract.md §8."""

    BLINN = 0  # max(0, n·h)^Ns, h = normalize(e - l)
    PHONG = 1  # max(0, r·e)^Ns, r = reflect(l, n)


class LightType(IntEnum):
    """A light of ``[[light]]``."""

    DIRECTIONAL = 0  # direction of travel, no attenuation
    POINT = 1  # position, attenuation 1 / (c + l d + q d^2)


class Mode(IntEnum):
    """What is drawn of each triangle (``[render] mode``; the last two: course only)."""

    FILL = 0
    WIREFRAME = 1  # lab 1: the edges, Bresenham lines
    POINTS = 2  # the pixel of every vertex


class Conventions(IntEnum):
    """Whose conventions a scene follows (``[render] conventions``)."""

    OPENGL = 0  # docs/contract.md §3-4
    COURSE = 1  # the labs' own (§7)


class Projection(IntEnum):
    """The course camera's projection (``[camera] projection``)."""

    PERSPECTIVE = 0  # u = fx x / z + cx
    SCALE = 1  # lab 1: u = fx x + cx, no division


ENUMS: tuple[type[IntEnum], ...] = (Shading, Interpolation, Filter, Wrap, Cull, Specular,
                                    LightType, Mode, Conventions, Projection)


def choices(enum: type[IntEnum]) -> tuple[str, ...]:
    """The scene file's spellings of ``enum``'s members, in value order: ("flat", ...)."""
    return tuple(m.name.lower() for m in sorted(enum))


def member(enum: type[IntEnum], name: str) -> IntEnum:
    """The member a scene-file string names: member(Shading, "phong") is Shading.PHONG."""
    return enum[name.upper()]


def _prefix(enum: type[IntEnum]) -> str:
    """SHADING for Shading, LIGHT_TYPE for LightType."""
    out = ""
    for ch in enum.__name__:
        if ch.isupper() and out:
            out += "_"
        out += ch.upper()
    return out


def glsl_defines() -> dict[str, str]:
    """``{"SHADING_FLAT": "0", ..., "LIGHT_TYPE_POINT": "1"}``: every member as a GLSL
    ``#define``, so the shaders compare with the same values as the CPU kernels."""
    return {f"{_prefix(e)}_{m.name}": str(int(m)) for e in ENUMS for m in e}
