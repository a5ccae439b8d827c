"""The GPU path under faults: no EGL, a context that cannot be made, an old OpenGL, shaders
that do not compile (named by file and line), and textures over GL_MAX_TEXTURE_SIZE."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from cpu_raster.render import draw as cpu_draw
from rasterlab.errors import GpuUnavailableError, RasterlabError
from rasterlab.paths import shaders_dir
from rasterlab.prepare import prepare_scene
from rasterlab.scene import Camera, Image, Light, RenderSettings, Scene, SceneObject
from rasterlab.shapes import grid_plane, uv_sphere

from .conftest import assert_no_gl_error

NO_EGL = "libEGL.so.1: cannot open shared object file: No such file or directory"


def small_scene(**object_kw) -> Scene:
    return Scene(
        Image(32, 24, (0, 0, 0)),
        Camera(),
        (Light(),),
        RenderSettings(),
        (SceneObject(mesh=uv_sphere(6, 12), **object_kw),),
    )


def raising(exc: BaseException):
    def create_standalone_context(*args, **kwargs):
        raise exc

    return create_standalone_context


# ------------------------------------------------------------------------------------------
# no context (these need no GL at all)
# ------------------------------------------------------------------------------------------


def test_no_egl_says_what_is_missing_and_how_to_get_it(monkeypatch):
    import moderngl

    from gpu_ref.context import create_context

    monkeypatch.setattr(moderngl, "create_standalone_context", raising(Exception(NO_EGL)))
    with pytest.raises(GpuUnavailableError) as info:
        create_context()
    msg = str(info.value)
    assert "EGL" in msg and "libEGL.so.1" in msg  # what is missing
    assert "libegl1" in msg and "apt-get install" in msg  # how to get it
    assert not isinstance(info.value, RasterlabError)  # its own exit code in the CLI


@pytest.mark.parametrize(
    "exc",
    [
        Exception("eglInitialize failed: EGL_NOT_INITIALIZED"),
        RuntimeError("requested OpenGL 3.3 core, the driver offers 2.1"),
        OSError("no device"),
        Exception(""),
    ],
)
def test_context_that_cannot_be_made(monkeypatch, exc):
    import moderngl

    import gpu_ref
    from gpu_ref import GpuRenderer
    from gpu_ref.context import create_context

    monkeypatch.setattr(moderngl, "create_standalone_context", raising(exc))
    with pytest.raises(GpuUnavailableError) as info:
        create_context()
    msg = str(info.value)
    assert (str(exc) or type(exc).__name__) in msg
    assert "libegl1" in msg
    assert info.value.__suppress_context__  # one clear error, no chained traceback
    # the public entry points say the same
    with pytest.raises(GpuUnavailableError, match="cannot create an EGL"):
        GpuRenderer()
    with pytest.raises(GpuUnavailableError, match="cannot create an EGL"):
        gpu_ref.render(small_scene())


def test_opengl_older_than_3_3(monkeypatch):
    import moderngl

    from gpu_ref.context import create_context

    released = []

    class OldContext:
        version_code = 310

        def release(self):
            released.append(True)

    monkeypatch.setattr(moderngl, "create_standalone_context", lambda *a, **k: OldContext())
    with pytest.raises(GpuUnavailableError, match=r"OpenGL 3\.1 < 3\.3"):
        create_context()
    assert released == [True]  # the unusable context is not leaked


def test_backend_asked_for_is_egl_with_3_3(monkeypatch):
    import moderngl

    from gpu_ref.context import create_context

    seen = {}

    def record(*args, **kwargs):
        seen.update(kwargs)
        raise Exception(NO_EGL)

    monkeypatch.setattr(moderngl, "create_standalone_context", record)
    with pytest.raises(GpuUnavailableError):
        create_context()
    assert seen.get("backend") == "egl" and seen.get("require") == 330


# ------------------------------------------------------------------------------------------
# shaders that do not compile
# ------------------------------------------------------------------------------------------


def copy_shaders(folder: Path) -> Path:
    for pattern in ("*.glsl", "*.vert", "*.frag"):
        for f in shaders_dir().glob(pattern):
            shutil.copy(f, folder / f.name)
    assert {"lighting.glsl", "mesh.vert", "mesh.frag"} <= {p.name for p in folder.iterdir()}
    return folder


def insert_line(path: Path, line: int, text: str) -> None:
    """Make ``text`` line number ``line`` (1-based) of the file."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    assert len(lines) >= line
    lines.insert(line - 1, text + "\n")
    path.write_text("".join(lines), encoding="utf-8")


def draw_with_shaders(folder: Path):
    from gpu_ref import GpuRenderer

    prep = prepare_scene(small_scene())
    with GpuRenderer(shader_dir=folder) as r, r.ctx:
        try:
            return r.draw(prep)
        finally:
            assert_no_gl_error(r.ctx)




@pytest.mark.parametrize(
    ("name", "line"),
    [
        ("mesh.frag", 30),  # inside main()
        ("mesh.frag", 1),
        ("lighting.glsl", 12),  # between two functions (at file scope)
        ("lighting.glsl", 8),  # inside lambert()
        ("mesh.vert", 22),  # inside main()
    ],
)
def test_shader_error_names_file_and_line(gpu_available, tmp_path, name, line):
    from gpu_ref import ShaderError

    folder = copy_shaders(tmp_path)
    insert_line(folder / name, line, "float x = ;")
    with pytest.raises(ShaderError) as info:
        draw_with_shaders(folder)
    e = info.value
    assert e.line == line
    assert Path(e.file) == folder / name
    assert isinstance(e, RasterlabError)
    assert str(e).startswith(f"{folder / name}:{line}: shader does not compile")


def test_unmodified_copy_of_the_shaders_draws(gpu_available, tmp_path):
    """The control for the tests above: the copied shaders are fine as they are."""
    frame = draw_with_shaders(copy_shaders(tmp_path))
    assert frame.coverage.sum() > 0


def break_link(folder: Path) -> None:
    """A function declared but defined nowhere: mesh.frag compiles, the program fails to link."""
    frag = folder / "mesh.frag"
    text = frag.read_text(encoding="utf-8")
    text = text.replace("out vec4 f_color;", "out vec4 f_color;\nvec3 nowhere(vec3 a);")
    frag.write_text(
        text.replace("vec3 base = u_color;", "vec3 base = nowhere(u_color);"), encoding="utf-8"
    )


def test_link_error_is_a_shader_error(gpu_available, tmp_path):
    """A link error is a ShaderError too (a user error, one line in the CLI); the linker
    names no file or line."""
    from gpu_ref import ShaderError

    folder = copy_shaders(tmp_path)
    break_link(folder)
    with pytest.raises(ShaderError) as info:
        draw_with_shaders(folder)
    assert info.value.line is None


# A link error keeps the linker's reason (the unresolved function's name).
def test_link_error_gives_the_linkers_reason(gpu_available, tmp_path):
    from gpu_ref import ShaderError

    folder = copy_shaders(tmp_path)
    break_link(folder)
    with pytest.raises(ShaderError, match="nowhere"):
        draw_with_shaders(folder)


def test_missing_shader_file(gpu_available, tmp_path):
    from gpu_ref import ShaderError

    folder = copy_shaders(tmp_path)
    (folder / "lighting.glsl").unlink()
    with pytest.raises(ShaderError, match="cannot read shader") as info:
        draw_with_shaders(folder)
    assert Path(info.value.file) == folder / "lighting.glsl"


# ------------------------------------------------------------------------------------------
# textures larger than GL_MAX_TEXTURE_SIZE
# ------------------------------------------------------------------------------------------


def test_texture_over_max_size_is_downscaled_with_a_warning(renderer, monkeypatch, tmp_path):
    from tests.helpers import texture_file

    # one flat color: whatever the downscale does, the texels stay this color, so the GPU
    # frame must still equal the CPU's (which samples the full-size texture)
    tex = np.empty((16, 32, 3), np.uint8)
    tex[...] = (200, 120, 40)
    scene = Scene(
        Image(40, 30, (0, 0, 0)),
        Camera(eye=(0.0, 0.0, 2.5)),
        (Light(direction=(1.0, 0.0, 0.0), ambient=1.0),),
        RenderSettings(),
        (SceneObject(mesh=grid_plane(2, 2), texture=texture_file(tmp_path, tex)),),
    )
    prep = prepare_scene(scene)
    monkeypatch.setattr(renderer, "max_texture_size", 8)
    with pytest.warns(UserWarning, match="GL_MAX_TEXTURE_SIZE") as record:
        gpu = renderer.draw(prep)
    msg = str(record[0].message)
    assert "32x16" in msg and "8x4" in msg and "texture" in msg
    assert_no_gl_error(renderer.ctx)
    assert gpu.coverage.sum() > 100
    cpu = cpu_draw(prep)
    assert np.array_equal(gpu.coverage, cpu.coverage)
    assert np.all(gpu.color[gpu.coverage] == (200, 120, 40))
    assert np.array_equal(gpu.color, cpu.color)


def test_normal_map_over_max_size_warns_too(renderer, monkeypatch, tmp_path):
    from tests.helpers import texture_file

    flat = np.empty((16, 32, 3), np.uint8)
    flat[...] = (128, 128, 255)
    scene = Scene(
        Image(24, 16, (0, 0, 0)),
        Camera(),
        (Light(),),
        RenderSettings(),
        (SceneObject(mesh=grid_plane(1, 1), normal_map=texture_file(tmp_path, flat)),),
    )
    prep = prepare_scene(scene)
    monkeypatch.setattr(renderer, "max_texture_size", 8)
    with pytest.warns(UserWarning, match="normal map of 32x16 exceeds GL_MAX_TEXTURE_SIZE 8"):
        gpu = renderer.draw(prep)
    assert_no_gl_error(renderer.ctx)
    assert gpu.coverage.sum() > 0


def test_texture_at_max_size_is_not_downscaled(renderer, monkeypatch, tmp_path, recwarn):
    from tests.helpers import texture_file

    tex = np.random.default_rng(2).integers(0, 256, (8, 8, 3), dtype=np.uint8)
    scene = Scene(
        Image(24, 16, (0, 0, 0)),
        Camera(),
        (Light(),),
        RenderSettings(),
        (SceneObject(mesh=grid_plane(1, 1), texture=texture_file(tmp_path, tex)),),
    )
    monkeypatch.setattr(renderer, "max_texture_size", 8)
    renderer.draw(prepare_scene(scene))
    assert not [w for w in recwarn if "GL_MAX_TEXTURE_SIZE" in str(w.message)]
