"""What every `Session` call (tools/api.py) goes through: its thread, its GL errors, its end.

* **One session, one thread.** An OpenGL context is current in one thread at a time: a session
  used from another thread drew into no context (an all-black image, no error), and two threads
  sharing one got raw ``moderngl.Error``. A session belongs to the thread that made it; a call
  from any other is a `KurvError` that names the fix (one session per thread).
* **A GL error is a KurvError, and the session stays usable.** A ``moderngl.Error`` raised inside
  a call (an allocation the driver refuses, a stale error flag) becomes one `KurvError` line; the
  renderer's frame targets and pooled textures are freed and the error flags cleared
  (`OffscreenRenderer.recover`), so that the next call starts from a clean context.
* **A session dropped without `close()` is released** by its finalizer, with a
  ``ResourceWarning`` as Python's own files give (each leaked 6 to 15 MB of GL objects before).

`guarded` wraps a method, `guarded_iter` a generator method (checked at every step, since its
body runs while the caller iterates).
"""

from __future__ import annotations

import functools
import threading
import warnings
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from kurv.engine.errors import KurvError

F = TypeVar("F", bound=Callable[..., Any])


class ThreadBinding:
    """The thread a session belongs to (the one that made it)."""

    def __init__(self) -> None:
        self.ident = threading.get_ident()
        self.name = threading.current_thread().name

    def here(self) -> bool:
        """Whether the calling thread is the session's."""
        return threading.get_ident() == self.ident

    def check(self, what: str) -> None:
        """Raise KurvError when called from another thread than the session's."""
        if not self.here():
            raise KurvError(
                f"{what}: this session belongs to thread '{self.name}' and cannot be used from "
                f"thread '{threading.current_thread().name}' (an OpenGL context is current in "
                "one thread at a time); open one session per thread: call kurv.open() in the "
                "thread that renders")


def _is_gl_error(err: BaseException) -> bool:
    import moderngl  # loaded already: a GL error can only come once GL is

    return isinstance(err, moderngl.Error)


def _gl_failure(session: Any, what: str, err: BaseException) -> KurvError:
    """`err` as a KurvError, after putting the session's renderer back in order."""
    offscreen = getattr(session, "_offscreen", None)
    if offscreen is not None:
        offscreen.recover()
    return KurvError(f"{what}: OpenGL error ({err}); the session freed its frame's textures and "
                     "can be used again (a smaller size may fit)")


def guarded(method: F) -> F:
    """`method` checked for its thread, with GL errors turned into KurvError."""
    what = f"Session.{method.__name__}"

    @functools.wraps(method)
    def call(self: Any, *args: Any, **kwargs: Any) -> Any:
        self._thread.check(what)
        try:
            return method(self, *args, **kwargs)
        except Exception as err:
            if _is_gl_error(err):
                raise _gl_failure(self, what, err) from None
            raise

    return call  # type: ignore[return-value]


def guarded_iter(method: F) -> F:
    """`guarded` for a generator method: every step is checked."""
    what = f"Session.{method.__name__}"

    @functools.wraps(method)
    def call(self: Any, *args: Any, **kwargs: Any) -> Iterator[Any]:
        self._thread.check(what)
        steps = method(self, *args, **kwargs)
        try:
            while True:
                self._thread.check(what)
                try:
                    step = next(steps)
                except StopIteration:
                    return
                except Exception as err:
                    if _is_gl_error(err):
                        raise _gl_failure(self, what, err) from None
                    raise
                yield step
        finally:  # a loop left early: the method's own clean-up (camera, pose) runs now
            steps.close()

    return call  # type: ignore[return-value]


def finalize(session: Any) -> None:
    """A session's ``__del__``: release what an unclosed session holds, with a ResourceWarning.

    GL objects can only be released in the session's thread (its context is current there);
    a session collected in another thread says so in the warning and leaves them to the
    context's end.
    """
    if getattr(session, "_closed", True) or getattr(session, "_offscreen", None) is None:
        return
    try:  # a finalizer must not raise (at the interpreter's exit, modules and GL may be gone)
        here = session._thread.here()
        try:  # a warnings filter may make the warning an error: the release comes anyway
            warnings.warn(f"unclosed kurv session {session!r}: use 'with kurv.open(...)' or "
                          "close() " + ("(its GL objects were released now)" if here else
                                        "(collected in another thread: its GL objects could "
                                        "not be released)"), ResourceWarning, stacklevel=2,
                          source=session)
        finally:
            if here:
                session.close()
    except Exception:  # noqa: BLE001, S110
        pass
