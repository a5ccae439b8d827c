"""The GPU backend against the independent reference of SPEC §8 (tests/light_reference.py)
on the same random scenes as tests/unit/test_light_reference.py."""

from __future__ import annotations

from hypothesis import HealthCheck, example, given, settings

from rasterlab.prepare import prepare_scene
from tests.light_reference import (
    EIGHT_LIGHTS,
    FIVE_LIGHTS,
    GOURAUD_FLOOR,
    GOURAUD_SHADOWS,
    KS_WITHOUT_RED,
    MATTE_POINT_SECOND,
    SHADOWS_NOT_FIRST,
    SIX_LIGHTS,
    check_against_reference,
    light_scenes,
    reference,
)

SETTINGS = settings(max_examples=12, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


@SETTINGS
@given(ls=light_scenes())
@example(ls=SHADOWS_NOT_FIRST)
@example(ls=FIVE_LIGHTS)
@example(ls=GOURAUD_SHADOWS)
@example(ls=SIX_LIGHTS)
@example(ls=GOURAUD_FLOOR)
@example(ls=KS_WITHOUT_RED)
@example(ls=EIGHT_LIGHTS)
@example(ls=MATTE_POINT_SECOND)
def test_gpu_matches_the_light_reference(renderer, ls):
    f = renderer.draw(prepare_scene(ls.scene()))
    check_against_reference(f.color, f.coverage, reference(ls), "gpu-light-reference")
