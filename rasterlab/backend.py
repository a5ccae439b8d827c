"""What a renderer is to its callers: one object per backend that warms up, draws a
prepared scene under either conventions, and is closed when done.

``cpu_raster.CpuBackend`` and ``gpu_ref.GpuBackend`` are the two; the CLI, the conformance
suite and the bench take one by name (:func:`rasterlab.backends.open_backend`) and
never choose a draw function by hand. :func:`prepare_for_drawing` reads and prepares a
scene once, whichever its conventions.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

from rasterlab.course.conventions import CoursePrepared, load_course_inputs, prepare_course
from rasterlab.errors import RasterlabError
from rasterlab.frame import Frame
from rasterlab.prepare import Prepared, prepare_scene
from rasterlab.scene import Camera, Scene

#: Either kind of prepared scene: :class:`Prepared` (OpenGL conventions) or
#: :class:`CoursePrepared` (the labs', docs/contract.md §7).
AnyPrepared = Prepared | CoursePrepared


def prepare_for_drawing(scene: Scene) -> tuple[AnyPrepared, tuple[str, ...]]:
    """``scene``'s arrays, its files read once, and the warnings of reading its meshes
    (each once, in load order)."""
    if scene.render.conventions == "course":
        inputs = load_course_inputs(scene)
        warnings = tuple(dict.fromkeys(w for m in inputs.meshes for w in m.warnings))
        return prepare_course(inputs), warnings
    prep = prepare_scene(scene)
    return prep, prep.warnings


class Backend:
    """A renderer: subclasses define :meth:`draw` and :meth:`draw_course` (and, where
    there is something to do first, :meth:`warm_up` and :meth:`close`). Use as a context
    manager."""

    name = "backend"

    def warm_up(self, course: bool = False, note: Callable[[], None] | None = None) -> None:
        """Get ready for a first draw of a scene (under the course conventions when
        ``course``); ``note()`` is called first when that will take a while. Call it before
        preparing: preparing may use what it readies."""

    def draw(self, prep: Prepared, maps: bool = True) -> Frame:
        """Draw a scene under the OpenGL conventions (docs/contract.md §3-4); ``maps``:
        also the Frame's ``object_id`` and ``normal`` (§11), else they are None."""
        raise NotImplementedError

    def draw_course(self, prep: CoursePrepared) -> Frame:
        """Draw a scene under the course conventions (docs/contract.md §7)."""
        raise NotImplementedError

    def draw_prepared(self, prep: AnyPrepared, maps: bool = True) -> Frame:
        """:meth:`draw` or :meth:`draw_course`, as ``prep`` is (a course frame has no
        maps: the labs draw color only)."""
        if isinstance(prep, CoursePrepared):
            return self.draw_course(prep)
        return self.draw(prep, maps)

    def render(self, scene: Scene, maps: bool = True) -> Frame:
        """Prepare ``scene`` (:func:`prepare_for_drawing`) and draw it."""
        return self.draw_prepared(prepare_for_drawing(scene)[0], maps)

    def render_views(self, scene: Scene, cameras: Sequence[Camera], maps: bool = True,
                     progress: Callable[[int, int], None] | None = None) -> list[Frame]:
        """One Frame per camera of ``cameras``
        (:func:`rasterlab.scene.camera_checks.check_cameras`), in order: ``scene`` is
        prepared once and each view drawn over it (:func:`rasterlab.views.view_prepared`),
        so a view costs a draw. ``progress(done,
        total)`` is called after each view. Under the course conventions (one picture by
        the labs' formulas) this is a RasterlabError."""
        frames: list[Frame] = []
        for frame in self.iter_views(scene, cameras, maps):  # all checked before a draw
            frames.append(frame)
            if progress is not None:
                progress(len(frames), len(cameras))
        return frames

    def iter_views(self, scene: Scene, cameras: Sequence[Camera], maps: bool = True,
                   prep: Prepared | None = None) -> Iterator[Frame]:
        """:meth:`render_views` one Frame at a time: the cameras and the scene are
        checked and the scene prepared before the first is drawn, each Frame drawn when
        it is asked for (so a caller that keeps only part of each holds no more).
        ``prep``: ``scene`` already prepared (:func:`prepare_for_drawing`), not again."""
        from rasterlab.scene.camera_checks import check_cameras
        from rasterlab.views import view_prepared

        views = check_cameras(cameras)
        if scene.render.conventions == "course":
            raise RasterlabError("render_views draws scenes under the OpenGL conventions; "
                                 "a course scene has one camera (docs/course.md)",
                                 file=scene.source)
        if prep is None:
            prep = prepare_for_drawing(scene)[0]
        return (self.draw(view_prepared(prep, scene, cam), maps) for cam in views)

    def close(self) -> None:
        """Let go of what the backend holds (a GL context, threads)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
