"""Timer queries through ctypes: the GL entry points moderngl does not expose.

moderngl's `Query` reads GL_TIME_ELAPSED with the 32-bit ``glGetQueryObjectuiv`` (clamped at
4.29 s), blocks when the result is not ready, and has no ``glQueryCounter`` and no ``glFlush``.
The profiler needs all of these, so `TimerQueries` fetches them from the context's own function
loader (the one moderngl created the context with: EGL, GLX, WGL, or a window library's), and
falls back to ``eglGetProcAddress``.

Only the calls the profiler makes are bound; `TimerQueries.load(ctx)` returns None when the
driver lacks timer queries (GL < 3.3 without GL_ARB_timer_query), and the profiler then uses
finish-fenced wall-clock timing.
"""

from __future__ import annotations

import ctypes
from typing import Any

GL_TIMESTAMP = 0x8E28
GL_TIME_ELAPSED = 0x88BF
GL_QUERY_RESULT = 0x8866
GL_QUERY_RESULT_AVAILABLE = 0x8867

_UINT = ctypes.c_uint
_INT = ctypes.c_int
_SIGNATURES: dict[str, tuple[Any, ...]] = {
    "glGenQueries": (None, _INT, ctypes.POINTER(_UINT)),
    "glDeleteQueries": (None, _INT, ctypes.POINTER(_UINT)),
    "glBeginQuery": (None, _UINT, _UINT),
    "glEndQuery": (None, _UINT),
    "glQueryCounter": (None, _UINT, _UINT),
    "glGetQueryObjectiv": (None, _UINT, _UINT, ctypes.POINTER(_INT)),
    "glGetQueryObjectui64v": (None, _UINT, _UINT, ctypes.POINTER(ctypes.c_uint64)),
    "glGetInteger64v": (None, _UINT, ctypes.POINTER(ctypes.c_int64)),
    "glFlush": (None,),
}


def gl_loader(ctx: Any):
    """name -> function address, from the loader moderngl made the context with."""
    backend = getattr(getattr(ctx, "mglo", None), "_context", None)
    for attr in ("load_opengl_function", "load"):
        fn = getattr(backend, attr, None)
        if callable(fn):
            return fn
    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return None
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    return lambda name: egl.eglGetProcAddress(name.encode())


class TimerQueries:
    """GL timer-query calls for one context. Make it with `TimerQueries.load(ctx)`.

    All times are in nanoseconds, as GL reports them. Methods must be called with the context
    current (as every moderngl call is).
    """

    def __init__(self, functions: dict[str, Any]):
        self._fn = functions

    @classmethod
    def load(cls, ctx: Any) -> TimerQueries | None:
        """The timer-query calls of `ctx`, or None when the driver has none."""
        if getattr(ctx, "version_code", 0) < 330 and "GL_ARB_timer_query" not in getattr(
            ctx, "extensions", ()
        ):
            return None
        load = gl_loader(ctx)
        if load is None:
            return None
        functions = {}
        for name, (restype, *argtypes) in _SIGNATURES.items():
            address = load(name)
            if not address:
                return None
            functions[name] = ctypes.CFUNCTYPE(restype, *argtypes)(address)
        return cls(functions)

    def generate(self, count: int) -> list[int]:
        """`count` new query object names."""
        ids = (_UINT * count)()
        self._fn["glGenQueries"](count, ids)
        return list(ids)

    def delete(self, ids: list[int]) -> None:
        """Delete query objects."""
        if ids:
            self._fn["glDeleteQueries"](len(ids), (_UINT * len(ids))(*ids))

    def begin_elapsed(self, query: int) -> None:
        """Start a GL_TIME_ELAPSED query (only one may be active at a time)."""
        self._fn["glBeginQuery"](GL_TIME_ELAPSED, query)

    def end_elapsed(self) -> None:
        """End the active GL_TIME_ELAPSED query."""
        self._fn["glEndQuery"](GL_TIME_ELAPSED)

    def timestamp(self, query: int) -> None:
        """Record the GPU time when all earlier commands have completed (glQueryCounter)."""
        self._fn["glQueryCounter"](query, GL_TIMESTAMP)

    def flush(self) -> None:
        """glFlush: submit the queued commands (on llvmpipe: close the current scene)."""
        self._fn["glFlush"]()

    def available(self, query: int) -> bool:
        """Whether the result of `query` can be read without waiting."""
        value = _INT(0)
        self._fn["glGetQueryObjectiv"](query, GL_QUERY_RESULT_AVAILABLE, ctypes.byref(value))
        return bool(value.value)

    def result(self, query: int) -> int:
        """The 64-bit result of `query` (waits if it is not available: check `available`)."""
        value = ctypes.c_uint64(0)
        self._fn["glGetQueryObjectui64v"](query, GL_QUERY_RESULT, ctypes.byref(value))
        return value.value

    def now(self) -> int:
        """The GL clock now (glGetInteger64v(GL_TIMESTAMP)), for aligning it with the CPU's."""
        value = ctypes.c_int64(0)
        self._fn["glGetInteger64v"](GL_TIMESTAMP, ctypes.byref(value))
        return value.value
