"""The course conventions (docs/contract.md §7) on both backends: the labs' pictures of a
generated stand-in of the course's model, a tie grid, african_head."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from rasterlab.conformance.cases.base import (
    Case,
    Skipped,
    Tolerance,
    model_file,
)
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject

COURSE_FILL = Tolerance(
    "Course mode (docs/contract.md section 7), the same camera-space arrays on both: GL "
    "decides a pixel center exactly on an edge by the top-left rule, after snapping the "
    "corners to 1/256 px, where the labs draw every pixel with all l >= 0 at the exact "
    "positions (inclusive edges, no snapping); the GPU's intensities and z are float32 "
    "where the labs' are float64, so a truncated channel can land 1 lower.")

COURSE_TIES = Tolerance(
    COURSE_FILL.reason + " Here every shared edge passes through sampled pixels: the labs "
    "give each such pixel to the first triangle in file order (both draw it, the second "
    "fails z < zbuf), GL to one of the two by the top-left rule, and the silhouette's "
    "ties are drawn by the labs and only on two of four sides by GL.",
    max_bad_fraction=0.06, max_coverage_fraction=0.015)

COURSE_LINES = Tolerance(
    "Lab 1's integer Bresenham against GL lines between the same integer end points: GL's "
    "diamond-exit rule steps the minor axis at the half-way point too, but it does not "
    "draw the last end point and it breaks ties at exactly half a pixel the other way, "
    "so a few percent of the line pixels differ (all of them coverage).",
    max_bad_fraction=0.02, max_coverage_fraction=0.02)

COURSE_POINTS = Tolerance(
    "Lab 1's points: the very integer pixels (int(u), int(v)) made in numpy, drawn by GL "
    "as 1-pixel points at their centers: exact.", max_diff=0, max_bad_fraction=0.0,
    max_coverage_fraction=0.0)


def course_cases(workdir: Path, skipped: list[Skipped] | None = None) -> list[Case]:
    """The course conventions (docs/contract.md section 7) on both backends: the labs'
    pictures of a generated stand-in of the course's model, a tie grid, african_head."""
    from rasterlab.course.standins import write_standin

    folder = workdir / "course"
    folder.mkdir(parents=True, exist_ok=True)
    model, tex = (p.resolve() for p in write_standin(folder))
    grid = (folder / "ties.obj").resolve()
    lines = [f"v {i * 8} {j * 8} {1 + 0.05 * ((i * 7 + j * 3) % 5)}" for j in range(16)
             for i in range(21)]
    for j in range(15):
        for i in range(20):
            a = j * 21 + i + 1
            b, c, d = a + 1, a + 21, a + 22
            tris = ((a, b, d), (a, d, c)) if (i + j) % 2 else ((a, b, c), (b, d, c))
            # wound so that the labs' n = (v1 - v2) x (v1 - v0) faces the camera (n_z < 0)
            lines += [f"f {t[0]} {t[2]} {t[1]}" for t in tris]
    grid.write_text("\n".join(lines) + "\n", encoding="utf-8")

    lab_cam = Camera(fov=None, fx=560.0, fy=560.0, cx=160.0, cy=40.0, near=0.01)
    scale_cam = replace(lab_cam, fx=1800.0, fy=1800.0, cx=160.0, cy=41.0, projection="scale")
    pixel_cam = replace(lab_cam, fx=1.0, fy=1.0, cx=0.0, cy=0.0, projection="scale")
    placed = {"translate": (0.003, 0.0026, 0.324), "rotate": (15.0, 40.0, 5.0)}

    def scene(obj: SceneObject, camera: Camera = lab_cam, w: int = 320, h: int = 260,
              **render) -> Scene:
        return Scene(Image(w, h, (20, 24, 32)), camera, (Light(direction=(0.2, -0.3, 1.0)),),
                     RenderSettings(conventions="course", **render), (obj,))

    def standin(**obj) -> SceneObject:
        return SceneObject(mesh=model, **obj)

    cases = [
        Case("course-lab4-gouraud-texture", "course mode: the stand-in bunny, Gouraud, "
             "textured (lab 4)", scene(standin(shading="gouraud", texture=tex, **placed)),
             COURSE_FILL),
        Case("course-lab4-phong-texture", "course mode: the stand-in bunny, Phong, textured",
             scene(standin(shading="phong", texture=tex, **placed)), COURSE_FILL),
        Case("course-lab3-flat-rotated", "course mode: flat shading of the rotated, shifted "
             "stand-in, u = fx x/z + cx (lab 3)", scene(standin(shading="flat", **placed)),
             COURSE_FILL),
        Case("course-lab2-flat-scale", "course mode: lab 2's u = fx x + cx, flat, culling "
             "and z-buffer", scene(standin(shading="flat"), scale_cam), COURSE_FILL),
        Case("course-cull-none", "course mode: no culling, Gouraud, textured (the z-buffer "
             "alone hides the back)",
             scene(standin(shading="gouraud", texture=tex, **placed), cull="none"),
             COURSE_FILL),
        Case("course-ties", "course mode: a grid of 600 triangles with corners on integer "
             "pixels (u = x + 2, every shared edge through sampled pixels), flat, the "
             "faces tilted so that neighbours differ in color", scene(
                 SceneObject(mesh=grid, shading="flat", color=(255, 200, 120),
                             translate=(2.0, 3.0, 0.0)), pixel_cam, 176, 136), COURSE_TIES),
        Case("course-lab1-wireframe", "course mode: lab 1's Bresenham wireframe of the "
             "stand-in, u = fx x + cx", scene(standin(), scale_cam, mode="wireframe"),
             COURSE_LINES),
        Case("course-lab1-wireframe-perspective", "course mode: the wireframe of the "
             "rotated stand-in under u = fx x/z + cx",
             scene(standin(**placed), mode="wireframe"), COURSE_LINES),
        Case("course-lab1-points", "course mode: lab 1's vertices",
             scene(standin(), scale_cam, mode="points"), COURSE_POINTS),
    ]
    head = model_file("african_head/african_head.obj", "course-model-african-head", skipped)
    if head is not None:
        head = head.resolve()
        cases.append(Case(
            "course-model-african-head", "course mode: african_head, Gouraud, its diffuse "
            "TGA", scene(SceneObject(mesh=head, shading="gouraud",
                                     texture=head.parent / "african_head_diffuse.tga",
                                     translate=(0.0, 0.0, 2.6), rotate=(5.0, 200.0, 0.0)),
                         replace(lab_cam, fx=620.0, fy=620.0, cx=150.0, cy=170.0), 300, 340),
            COURSE_FILL))
    return cases
