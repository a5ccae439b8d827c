"""The CPU backend against the independent reference of SPEC §8 (tests/light_reference.py)
on random scenes: 1 to 8 lights of both types in any order, colored, shadowing ones
anywhere in the list, Blinn or Phong highlights, a specular map whose channels differ,
flat, Gouraud and Phong shading."""

from __future__ import annotations

from hypothesis import HealthCheck, example, given, settings

from cpu_raster.render import render
from tests.light_reference import (
    EIGHT_LIGHTS,
    EXAMPLES,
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

SETTINGS = settings(max_examples=20, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(light_scenes())
@example(SHADOWS_NOT_FIRST)
@example(FIVE_LIGHTS)
@example(GOURAUD_SHADOWS)
@example(SIX_LIGHTS)
@example(GOURAUD_FLOOR)
@example(KS_WITHOUT_RED)
@example(EIGHT_LIGHTS)
@example(MATTE_POINT_SECOND)
def test_cpu_matches_the_light_reference(ls):
    f = render(ls.scene())
    check_against_reference(f.color, f.coverage, reference(ls), "cpu-light-reference")


def test_the_directed_examples_exercise_what_they_aim_at():
    """The directed examples have what they are there for: shadowing lights that are not
    first, five lights and more, highlights, and a shadow in the picture; six lights whose
    fifth and sixth cast shadows apart; a shiny Gouraud floor in a shadow; ks without red;
    eight lights; a matte Phong scene whose point light comes second."""
    assert len(EXAMPLES) == 8
    assert [k.point for k in MATTE_POINT_SECOND.lights] == [False, True]
    assert MATTE_POINT_SECOND.sphere_ks == MATTE_POINT_SECOND.floor_ks == (0.0, 0.0, 0.0)
    assert [k.shadows for k in SHADOWS_NOT_FIRST.lights] == [False, False, True, True]
    assert len(FIVE_LIGHTS.lights) == 5
    ref = reference(SHADOWS_NOT_FIRST)
    lit_floor = (ref.obj == 1)
    assert (ref.shadow[..., 2][lit_floor] == 0).sum() > 100  # the sphere's shadow, light 3
    assert (ref.shadow[..., 3][lit_floor] == 0).sum() > 100
    assert GOURAUD_SHADOWS.sphere_shading == "gouraud"
    assert [k.shadows for k in SIX_LIGHTS.lights] == [False, True, False, False, True, True]
    ref = reference(SIX_LIGHTS)
    lit_floor = (ref.obj == 1)
    s4, s5 = ref.shadow[..., 4] == 0, ref.shadow[..., 5] == 0
    assert (lit_floor & s4 & ~s5).sum() > 100 and (lit_floor & s5 & ~s4).sum() > 100
    ref = reference(GOURAUD_FLOOR)
    assert GOURAUD_FLOOR.floor_shading == "gouraud" and GOURAUD_FLOOR.lights[1].shadows
    assert ((ref.obj == 1) & (ref.shadow[..., 1] == 0)).sum() > 300
    assert KS_WITHOUT_RED.sphere_ks[0] == KS_WITHOUT_RED.floor_ks[0] == 0.0
    assert len(EIGHT_LIGHTS.lights) == 8
