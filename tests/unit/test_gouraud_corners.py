"""Gouraud's vertex stage (cpu_raster.gouraud.corner_terms): a vertex's terms made once and
copied to its other corners (``corners``) are the bytes of every corner making its own,
also where a vertex has several normals (a crease) and across parts."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cpu_raster.gouraud import corner_terms
from cpu_raster.render import lighting
from rasterlab import shapes
from rasterlab.prepare import LIGHT_SHADOW, prepare_scene
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject


def shared_cube() -> shapes.Mesh:
    """A cube of 8 shared vertices with one normal per face: every vertex has three."""
    pos = [(x, y, z) for x, y, z in itertools.product((-0.5, 0.5), repeat=3)]
    quads = [((1, 3, 7, 5), (1, 0, 0)), ((0, 4, 6, 2), (-1, 0, 0)),
             ((2, 6, 7, 3), (0, 1, 0)), ((0, 1, 5, 4), (0, -1, 0)),
             ((4, 5, 7, 6), (0, 0, 1)), ((0, 2, 3, 1), (0, 0, -1))]
    tri, nrm = [], []
    for k, (q, _) in enumerate(quads):
        tri += [(q[0], q[1], q[2]), (q[0], q[2], q[3])]
        nrm += [(k, k, k)] * 2
    uv = [(0.0, 0.0)] * 8
    return shapes.indexed_mesh(pos, uv, [n for _, n in quads], tri, tri, nrm)


def tent() -> shapes.Mesh:
    """Two slopes meeting at a ridge along x, one normal each: the ridge's vertices have
    normals (0, s, s) and (0, s, -s), which differ in z alone."""
    pos = [(-0.5, 0.5, 0.0), (0.5, 0.5, 0.0), (-0.5, 0.0, 0.5), (0.5, 0.0, 0.5),
           (-0.5, 0.0, -0.5), (0.5, 0.0, -0.5)]
    s = 0.5 ** 0.5
    tri = [(0, 2, 3), (0, 3, 1), (0, 1, 5), (0, 5, 4)]
    nrm = [(0, 0, 0), (0, 0, 0), (1, 1, 1), (1, 1, 1)]
    return shapes.indexed_mesh(pos, [(0.0, 0.0)] * 6, [(0.0, s, s), (0.0, s, -s)], tri, tri,
                               nrm)


def scene(shininess: float, specular: tuple) -> Scene:
    lights = (Light(direction=(-0.4, -0.5, -0.75), ambient=0.1),
              Light(type="point", position=(1.5, 1.5, 2.0), color=(255, 200, 150),
                    attenuation=(1.0, 0.1, 0.05)))
    objs = (SceneObject(mesh=shapes.uv_sphere(12, 24), shading="gouraud",
                        specular=specular, shininess=shininess, translate=(-0.6, 0.0, 0.0)),
            SceneObject(mesh=shared_cube(), shading="gouraud", specular=specular,
                        shininess=shininess, translate=(0.8, 0.0, 0.0),
                        rotate=(20.0, 30.0, 0.0)),
            SceneObject(mesh=shapes.uv_sphere(6, 8), shading="phong", translate=(0, 1, 0)),
            SceneObject(mesh=tent(), shading="gouraud", specular=specular,
                        shininess=shininess, translate=(0.0, -1.0, 0.0)))  # not turned
    return Scene(Image(32, 32, (0, 0, 0)), Camera(eye=(0.0, 0.0, 4.0)), lights,
                 RenderSettings(), objs)


@pytest.mark.parametrize(("shininess", "specular"), [(16.0, (0.5, 0.5, 0.5)),
                                                     (7.5, (0.0, 0.3, 0.0)),
                                                     (16.0, (0.0, 0.0, 0.0))])
@pytest.mark.parametrize("shadows", [0, 1])
def test_shared_corners_are_the_bytes_of_corners_on_their_own(shininess, specular, shadows):
    prep = prepare_scene(scene(shininess, specular))
    assert prep.corner_index is not None
    lig = lighting(prep)
    shading = np.array([int(o.shading) for o in prep.objects], np.int64)
    ns = np.array([o.shininess for o in prep.objects], np.float64)
    rows = prep.lights.copy()
    if shadows:
        rows[0, LIGHT_SHADOW] = 0.0  # light 0 owns map 0: its highlights get a column
    highlights = max(specular) > 0.0
    args = (prep.normals, prep.world, prep.tri_object, shading, ns, highlights, rows,
            (lig.model, lig.eye), shadows)
    alone = corner_terms(*args)
    shared = corner_terms(*args, corners=prep.corner_index)
    assert alone.shape == shared.shape
    assert alone.tobytes() == shared.tobytes()
    gouraud = shading[prep.tri_object] == 1
    assert np.abs(alone[gouraud]).max() > 0.1  # lit, not zeros
    if highlights:
        assert np.abs(alone[gouraud][..., 2:]).max() > 1e-3  # the highlights' columns
    assert not alone[~gouraud].any()  # other objects' corners are 0
    # the cube's corners at one vertex have three normals, and so three different terms
    cube = np.flatnonzero(prep.tri_object == 1)
    v0 = prep.corner_index[cube] == prep.corner_index[cube][0, 0]
    terms = {alone[cube][v0][k].tobytes() for k in range(int(v0.sum()))}
    assert len(terms) == 3
    ridge = np.flatnonzero(prep.tri_object == 3)  # the tent's: two normals at a ridge vertex
    r0 = prep.corner_index[ridge] == prep.corner_index[ridge][0, 0]
    assert len({alone[ridge][r0][k].tobytes() for k in range(int(r0.sum()))}) == 2


def test_only_the_drawn_triangles_get_their_terms():
    """The draw makes the corner terms of the triangles the setup has rows of only
    (drawn_triangles: the back faces culled here have none, a triangle cut by the near
    plane has one); those are the bytes of every triangle making its own, the others 0.
    Every triangle the visibility buffer names is among them."""
    from cpu_raster.raster import drawn_triangles, rasterize, setup_triangles
    from cpu_raster.render import read_only

    prep = prepare_scene(scene(16.0, (0.5, 0.5, 0.5)))
    setup = setup_triangles(read_only(prep.world), read_only(prep.view_proj), prep.width,
                            prep.height, True, positions=read_only(prep.positions),
                            corners=read_only(prep.corner_index))
    ids, _ = rasterize(setup, prep.width, prep.height)
    live = drawn_triangles(setup, len(prep.world))
    assert live.dtype == np.bool_ and live.shape == (len(prep.world),)
    assert 0 < live.sum() < len(live)  # the back faces culled
    assert live[setup.tri[ids[ids >= 0]]].all()
    lig = lighting(prep)
    shading = np.array([int(o.shading) for o in prep.objects], np.int64)
    ns = np.array([o.shininess for o in prep.objects], np.float64)
    args = (prep.normals, prep.world, prep.tri_object, shading, ns, True, prep.lights,
            (lig.model, lig.eye), 0)
    every = corner_terms(*args, corners=prep.corner_index)
    drawn = corner_terms(*args, corners=prep.corner_index, live=live)
    assert drawn[live].tobytes() == every[live].tobytes()
    assert not drawn[~live].any() and every[~live].any()
    # the draw's bundles make the drawn triangles' only
    from cpu_raster.render import bundles

    _, geo, _, _ = bundles(prep, setup, ids, np.ones(ids.shape, np.float32))
    assert geo.corner_light.tobytes() == drawn.tobytes()
    # a read-only mask and a writable one: one compiled version of the corner stage
    from cpu_raster import gouraud

    corner_terms(*args, live=live.copy())
    versions = len(gouraud._corner_terms_part.signatures)
    frozen = live.copy()
    frozen.flags.writeable = False
    corner_terms(*args, live=frozen)
    assert len(gouraud._corner_terms_part.signatures) == versions


def test_a_triangle_cut_by_the_near_plane_is_drawn():
    from cpu_raster.raster import drawn_triangles, setup_triangles
    from cpu_raster.render import read_only

    quad = SceneObject(mesh=shapes.grid_plane(1, 1), scale=(8.0, 8.0, 8.0),
                       rotate=(-80.0, 0.0, 0.0))
    prep = prepare_scene(Scene(Image(16, 16), Camera(eye=(0.0, 0.2, 0.0),
                                                      target=(0.0, 0.2, -1.0), near=0.5),
                               (Light(),), RenderSettings(cull="none"), (quad,)))
    setup = setup_triangles(read_only(prep.world), read_only(prep.view_proj), prep.width,
                            prep.height, False)
    assert (setup.status == 2).any()  # cut
    live = drawn_triangles(setup, len(prep.world))
    assert live[setup.status == 2].all()
