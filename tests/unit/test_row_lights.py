"""The light sums made a table of pixels at a time (cpu_raster.row_lights) against the
one-pixel twin of mesh.frag's light_sum (cpu_raster.lights.light_sum), bit for bit, and
the highlight's power (cpu_raster.shading.specular_power) against libm's pow."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cpu_raster import row_lights as rl
from cpu_raster.lights import (
    L_ATT_C,
    L_ATT_L,
    L_ATT_Q,
    L_B,
    L_DIR_X,
    L_G,
    L_POS_X,
    L_R,
    L_TYPE,
    light_sum,
)
from cpu_raster.render import render
from cpu_raster.shading import SQUARED_POWERS, blinn, specular_power
from rasterlab.enums import LightType, Specular
from rasterlab.limits import MAX_LIGHTS
from rasterlab.prepare import LIGHT_FIELDS
from tests import light_reference
from tests.light_reference import LightScene, check_against_reference, reference

ULPS = 8 * 2.0 ** -52  # a few units in the last place (see the test)


def light_rows(rng: np.random.Generator, n_lights: int) -> np.ndarray:
    """(MAX_LIGHTS, LIGHT_FIELDS) rows: directional and point lights of random colors."""
    rows = np.zeros((MAX_LIGHTS, LIGHT_FIELDS))
    for k in range(n_lights):
        point = k % 2 == 1
        rows[k, L_TYPE] = LightType.POINT if point else LightType.DIRECTIONAL
        d = rng.normal(size=3)
        rows[k, L_DIR_X:L_DIR_X + 3] = d / np.linalg.norm(d)
        rows[k, L_POS_X:L_POS_X + 3] = rng.normal(size=3) * 3.0
        rows[k, L_R], rows[k, L_G], rows[k, L_B] = rng.uniform(0.2, 1.0, 3)
        rows[k, L_ATT_C], rows[k, L_ATT_L], rows[k, L_ATT_Q] = 1.0, 0.1, 0.05
    return rows


def table(rng: np.random.Generator, nd: int, n_lights: int, shadows: bool):
    """A table of nd random entries (half of them normal-mapped, i.e. unit normals; a
    third without highlights; flat runs sharing a source) and the same as arguments of
    light_sum."""
    lane = np.full((rl.ROW_CHUNK, rl.ENTRY_FIELDS), np.nan)
    lane_i = np.zeros((rl.ROW_CHUNK, rl.ENTRY_INTS), np.int64)
    for d in range(nd):
        n = rng.normal(size=3)
        unit = d % 2 == 0
        if unit:
            n /= np.linalg.norm(n)
        lane[d, rl.E_BASE:rl.E_BASE + 3] = rng.uniform(0, 1, 3)
        lane[d, rl.E_KS:rl.E_KS + 3] = rng.uniform(0, 1, 3)
        lane[d, rl.E_N:rl.E_N + 3] = n
        lane[d, rl.E_P:rl.E_P + 3] = rng.normal(size=3)
        lane[d, rl.E_UNIT] = 1.0 if unit else 0.0
        lane[d, rl.E_NS] = [32.0, 7.5, 1.0, 200.0][d % 4]
        lane[d, rl.E_HIGHLIGHTS] = 0.0 if d % 3 == 2 else 1.0
        lane[d, rl.E_VIS:rl.E_VIS + MAX_LIGHTS] = (rng.uniform(0, 1, MAX_LIGHTS) > 0.4
                                                   if shadows else 1.0)
        lane_i[d] = (d * 2 + 1, d % 3, d if d % 5 != 4 else d - 1)  # some share a source
    return lane, lane_i


@pytest.mark.parametrize("n_lights", [1, 2, 3, MAX_LIGHTS])
@pytest.mark.parametrize("model", [Specular.BLINN, Specular.PHONG])
@pytest.mark.parametrize("shadows", [False, True])
def test_a_table_of_pixels_is_lit_as_light_sum_lights_one(n_lights, model, shadows):
    rng = np.random.default_rng(n_lights * 10 + int(model) * 3 + shadows)
    rows = light_rows(rng, n_lights)
    eye = (0.3, -0.2, 4.0)
    nd = rl.ROW_CHUNK - 3
    lane, lane_i = table(rng, nd, n_lights, shadows)
    rl.row_light_sums(lane, lane_i, nd, rows, n_lights, int(model), eye, 1 if shadows else 0)
    for d in range(nd):
        if lane_i[d, rl.I_SOURCE] != d:
            continue
        vis = np.ascontiguousarray(lane[d, rl.E_VIS:rl.E_VIS + MAX_LIGHTS])
        diffuse, specular = light_sum(rows, n_lights, int(model),
                                      tuple(lane[d, rl.E_N:rl.E_N + 3]), lane[d, rl.E_UNIT] > 0,
                                      tuple(lane[d, rl.E_P:rl.E_P + 3]), eye,
                                      lane[d, rl.E_NS], lane[d, rl.E_HIGHLIGHTS] > 0, vis)
        # the same terms in the same order; the kernels' fused multiply-adds fall
        # differently from light_sum's own (and not at all in the shipped kernels, made
        # for any CPU). A term's rounding is a few units in the last place of 1 (n·l of
        # unit vectors: near 0 its relative error is large, its absolute one is not),
        # and c^Ns multiplies c's by Ns: the diffuse sums within 64 units of 2^-52, the
        # highlights within 4 Ns + 8
        np.testing.assert_allclose(lane[d, rl.E_DIFFUSE:rl.E_DIFFUSE + 3], diffuse,
                                   rtol=ULPS, atol=64 * 2.0 ** -52, err_msg=str(d))
        spec_ulps = (4.0 * lane[d, rl.E_NS] + 8.0) * 2.0 ** -52
        np.testing.assert_allclose(lane[d, rl.E_SPECULAR:rl.E_SPECULAR + 3], specular,
                                   rtol=spec_ulps, atol=spec_ulps, err_msg=str(d))
    # the colors: each entry's own base color and ks with its source's sums
    ambient = np.array([[0.1, 0.0, 0.05], [0.0, 0.2, 0.0], [0.05, 0.05, 0.3]])
    color = np.zeros((2, 2 * rl.ROW_CHUNK + 2, 3), np.uint8)
    rl.row_colors(1, lane, lane_i, nd, ambient, color)
    written = np.zeros(color.shape[1], bool)
    for d in range(nd):
        s, k, i = lane_i[d, rl.I_SOURCE], lane_i[d, rl.I_OBJECT], lane_i[d, rl.I_PIXEL]
        c = rl.lit_color(tuple(lane[d, rl.E_BASE:rl.E_BASE + 3]),
                         tuple(lane[d, rl.E_KS:rl.E_KS + 3]),
                         (tuple(lane[s, rl.E_DIFFUSE:rl.E_DIFFUSE + 3]),
                          tuple(lane[s, rl.E_SPECULAR:rl.E_SPECULAR + 3])),
                         tuple(ambient[k]))
        assert tuple(color[1, i]) == tuple(int(x * 255.0 + 0.5) for x in c), d
        written[i] = True
    assert not color[0].any()  # only row j is written
    assert not color[1, ~written].any()  # and only the entries' pixels


def test_the_tables_see_both_kinds_of_light_and_shadow():
    """The random tables above light some entries and not others, with highlights that
    are not zero, so the equalities there are not of zeros."""
    rng = np.random.default_rng(5)
    rows = light_rows(rng, 2)
    lane, lane_i = table(rng, 40, 2, True)
    rl.row_light_sums(lane, lane_i, 40, rows, 2, int(Specular.BLINN), (0.0, 0.0, 4.0), 1)
    sources = lane_i[:40, rl.I_SOURCE] == np.arange(40)
    diffuse = lane[:40, rl.E_DIFFUSE][sources]
    specular = lane[:40, rl.E_SPECULAR][sources]
    assert (diffuse > 0).any() and (diffuse == 0).any()
    assert (specular > 1e-6).any()


@pytest.mark.parametrize("ns", [0.0, 1.0, 2.0, 3.0, 10.0, 32.0, 33.0, 127.0, 1000.0, 1024.0])
def test_specular_power_of_a_whole_number_is_pow_within_rounding(ns):
    """Within ns/2 units in the last place (each squaring doubles the error so far):
    rtol ns * 2^-52 leaves a margin of two."""
    c = np.linspace(0.01, 1.0, 500)
    got = np.array([specular_power(x, ns) for x in c])
    want = c ** ns
    normal = want > 1e-290  # far from the subnormals, where relative errors mean nothing
    np.testing.assert_allclose(got[normal], want[normal], rtol=max(ns, 1.0) * 2.0 ** -52)
    np.testing.assert_allclose(got[~normal], want[~normal], rtol=0, atol=1e-290)
    assert specular_power(1.0, ns) == 1.0
    assert specular_power(0.5, ns) == 0.5 ** ns  # powers of two: exact either way


@pytest.mark.parametrize("ns", [0.5, 7.25, 96.078431, SQUARED_POWERS + 1.0, 4096.0, 1e6, -2.0])
def test_specular_power_of_other_exponents_is_libms_pow(ns):
    for x in (0.01, 0.3, 0.77, 0.999, 1.0):
        assert specular_power(x, ns) == math.pow(x, ns)


def test_blinn_takes_its_power_from_specular_power():
    n = (0.0, 0.0, 1.0)
    light = (0.0, -0.6, -0.8)  # travelling down and away: lit from above the surface
    e = (0.0, 0.0, 1.0)
    h = np.array([e[0] - light[0], e[1] - light[1], e[2] - light[2]])
    c = float(h[2] / np.linalg.norm(h))
    for ns in (1.0, 32.0, 7.5):
        assert blinn(n, light, e, ns) == pytest.approx(c ** ns, rel=1e-13)


@dataclasses.dataclass(frozen=True)
class WideLightScene(LightScene):
    """tests/light_reference.py's scene at WIDE x WIDE pixels: rows of more than ROW_CHUNK
    entries, so that tables end in the middle of a row and of a flat face."""

    def scene(self):
        s = super().scene()
        return dataclasses.replace(s, image=dataclasses.replace(s.image, width=WIDE,
                                                                height=WIDE))


WIDE = 3 * rl.ROW_CHUNK + 13


# directional lights only, no highlights (the run loop's diffuse_sum, not the table), the
# second light shadowing: its factor is not the first light's
DIFFUSE_SHADOWS = dataclasses.replace(
    light_reference.GOURAUD_FLOOR, sphere_shading="phong", floor_shading="flat",
    sphere_ks=(0.0, 0.0, 0.0), floor_ks=(0.0, 0.0, 0.0))


# five directional lights of five colors (the first with green and blue apart), no
# highlights: the run loop's loop over lights
_FIVE = light_reference.FIVE_LIGHTS.lights
DIFFUSE_FIVE = dataclasses.replace(
    light_reference.FIVE_LIGHTS, sphere_shading="phong", floor_shading="flat",
    lights=(dataclasses.replace(_FIVE[0], color=(255, 90, 30)),) + _FIVE[1:4]
    + (dataclasses.replace(_FIVE[0], vector=(0.0, -0.8, -0.6), color=(40, 200, 255),
                           intensity=0.4),), sphere_ks=(0.0, 0.0, 0.0), floor_ks=(0.0, 0.0, 0.0))
EXTRA = {"DIFFUSE_SHADOWS": DIFFUSE_SHADOWS, "DIFFUSE_FIVE": DIFFUSE_FIVE}


@pytest.mark.parametrize("name", ["FIVE_LIGHTS", "EIGHT_LIGHTS", "SHADOWS_NOT_FIRST",
                                  "GOURAUD_SHADOWS", "DIFFUSE_SHADOWS", "DIFFUSE_FIVE"])
def test_rows_longer_than_a_table_match_the_light_reference(name):
    """tests/light_reference.py's directed examples (flat and Phong objects with highlights,
    point lights, shadows) and the diffuse ones above at a size where every row's entries fill
    several tables: the CPU picture against the independent reference (within its 1 LSB)."""
    example = EXTRA[name] if name in EXTRA else getattr(light_reference, name)
    ls = WideLightScene(**{f.name: getattr(example, f.name)
                           for f in dataclasses.fields(LightScene)})
    f = render(ls.scene())
    assert f.color.shape[:2] == (WIDE, WIDE)
    assert (f.coverage.sum(axis=1) > 2 * rl.ROW_CHUNK).sum() > WIDE // 4  # long rows
    check_against_reference(f.color, f.coverage, reference(ls), f"cpu-wide-{name}")
