"""The project's limits, each defined once: the scene reader, the OBJ / MTL readers, both
backends and the shaders (as ``#define``s) read them from here."""

from __future__ import annotations

#: Lights per scene (``[[light]]`` tables; ``MAX_LIGHTS`` in the shaders).
MAX_LIGHTS = 8
#: Shadowing directional lights per scene, one shadow map each (rasterlab.shadow).
MAX_SHADOWS = 4
#: Texels per side of a shadow map: ``[render] shadow_map_size`` is MIN..MAX.
MIN_SHADOW_MAP = 16
MAX_SHADOW_MAP = 8192
#: Image size: at most MAX_SIDE pixels per side and MAX_PIXELS in all.
MAX_SIDE = 16384
MAX_PIXELS = 64 * 1024 * 1024
#: Largest coordinate magnitude accepted in OBJ ``v`` / ``vt`` / ``vn`` lines and MTL
#: colors.
MAX_COORDINATE = 1e30
#: The shininess Ns of ``[[object]] shininess``, ``--specular`` and the MTL's ``Ns``.
MAX_SHININESS = 10000.0
