"""Fixtures for the GPU-backend tests: one GL context and one GpuRenderer per session.

Without EGL / OpenGL 3.3 the tests that use them are skipped, unless
``RASTERLAB_REQUIRE_GPU=1``, which turns the skip into a failure (for CI machines that
are meant to have a GL driver).

Every GL test ends with ``ctx.error == "GL_NO_ERROR"`` (as moderngl's own tests do): the
function-scoped fixtures ``ctx`` and ``renderer`` check it on teardown, inside the context.

Current-context note: moderngl does not switch contexts by itself; a context is current
from its creation until another is created or entered. Several contexts live in one test
session here (``gl_ctx``, the session renderer's, and the fresh renderers of the fault
tests), so every fixture below enters its context (``with ctx:``) for the test's duration.
GpuRenderer.draw does not do this itself: see test_gpu_render.py::
test_two_renderers_each_draw_in_their_own_context.
"""

from __future__ import annotations

import os

import pytest

from rasterlab.errors import GpuUnavailableError


def require_gpu() -> bool:
    return os.environ.get("RASTERLAB_REQUIRE_GPU", "") == "1"


def no_gpu(reason: str):
    """Skip (or fail under RASTERLAB_REQUIRE_GPU=1) because the GPU backend cannot run."""
    if require_gpu():
        pytest.fail(f"RASTERLAB_REQUIRE_GPU=1 but the GPU backend is unavailable: {reason}")
    pytest.skip(f"GPU backend unavailable: {reason}")


def assert_no_gl_error(ctx) -> None:
    err = ctx.error
    assert err == "GL_NO_ERROR", f"OpenGL error left at the end of the test: {err}"


@pytest.fixture(scope="session")
def gl_ctx():
    """A standalone ModernGL context from gpu_ref.context.create_context(), made once."""
    from gpu_ref.context import create_context

    try:
        ctx = create_context()
    except GpuUnavailableError as e:
        no_gpu(str(e))
    yield ctx
    ctx.release()


@pytest.fixture
def ctx(gl_ctx):
    """``gl_ctx`` made current for one test; the test must leave no GL error behind."""
    with gl_ctx:
        yield gl_ctx
        assert_no_gl_error(gl_ctx)


@pytest.fixture(scope="session")
def gpu_renderer():
    """One gpu_ref.GpuRenderer for the session (its own context)."""
    from gpu_ref import GpuRenderer

    try:
        r = GpuRenderer()
    except GpuUnavailableError as e:
        no_gpu(str(e))
    yield r
    r.release()


@pytest.fixture
def renderer(gpu_renderer):
    """``gpu_renderer`` with its context current for one test; no GL error left behind."""
    with gpu_renderer.ctx:
        yield gpu_renderer
        assert_no_gl_error(gpu_renderer.ctx)


@pytest.fixture(scope="session")
def gpu_available(gl_ctx) -> bool:
    """For tests that make their own GpuRenderer: skip (or fail) where no EGL is."""
    return True
