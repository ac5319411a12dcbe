"""Sessions under misuse (tools/session_guard.py): another thread, a dropped session, a GL
error inside a call, and every API call in any order on a fresh session."""

from __future__ import annotations

import gc
import threading
import warnings

import numpy as np
import pytest
from paths import SCENES

import kurv
from kurv.engine.errors import KurvError

ANIMATED = SCENES / "cesium_man.toml"  # a skinned clip: every call, animation included, runs
SIZE = (32, 24)


def _rss_mib() -> float:
    with open("/proc/self/status") as status:
        return int(next(line.split()[1] for line in status if line.startswith("VmRSS:"))) / 1024


def test_another_thread_gets_a_kurv_error_naming_the_fix(gl):
    with kurv.open(ANIMATED, size=SIZE, ctx=gl) as session:
        mine = np.asarray(session.render())
        errors: list[BaseException] = []

        def use() -> None:
            for call in (session.render, lambda: session.set(effect="ssao"),
                         lambda: next(iter(session.turntable_shots(2))), session.close):
                try:
                    call()
                except BaseException as err:  # noqa: BLE001 - collected for the assert
                    errors.append(err)

        threads = [threading.Thread(target=use) for _ in range(2)]  # two sharing it, too
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert len(errors) == 8 and all(isinstance(e, KurvError) for e in errors), errors
        assert all("one session per thread" in str(e) for e in errors)
        assert not session.closed  # the other thread's close() was refused, not half done
        np.testing.assert_array_equal(np.asarray(session.render()), mine)  # still usable


def test_one_session_per_thread_renders_what_the_main_thread_does(gl):
    with kurv.open(ANIMATED, size=SIZE, ctx=gl) as session:
        expected = np.asarray(session.render())
    images: list[np.ndarray] = []

    def own() -> None:
        with kurv.open(ANIMATED, size=SIZE) as mine:  # its own headless context
            images.append(np.asarray(mine.render()))

    thread = threading.Thread(target=own)
    thread.start()
    thread.join()
    gl.__enter__()
    assert len(images) == 1
    np.testing.assert_array_equal(images[0], expected)  # not the all-black image of before


def test_a_dropped_session_is_released_with_a_resource_warning():
    session = kurv.open(SCENES / "plane.toml", size=SIZE)
    session.render()
    offscreen = session._offscreen
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        del session
        gc.collect()
    assert [w.category for w in caught] == [ResourceWarning], [str(w.message) for w in caught]
    assert "unclosed kurv session" in str(caught[0].message) and offscreen._closed
    # A closed session's finalizer says nothing.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with kurv.open(SCENES / "plane.toml", size=SIZE) as closed:
            closed.render()
        del closed
        gc.collect()
    assert caught == []


def test_dropped_sessions_do_not_leak():
    # Each dropped session leaked 6 to 15 MB of GL objects and its context before.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResourceWarning)
        for _ in range(3):  # the driver's and Python's own first allocations
            kurv.open(SCENES / "plane.toml", size=(256, 192)).render()
            gc.collect()
        before = _rss_mib()
        for _ in range(12):
            kurv.open(SCENES / "plane.toml", size=(256, 192)).render()
            gc.collect()
    assert _rss_mib() - before < 24, (before, _rss_mib())  # 12 x 6 MB = 72 MB leaked before


def test_a_gl_error_inside_a_call_is_a_kurv_error_and_the_session_recovers(gl):
    with kurv.open(ANIMATED, size=SIZE, ctx=gl) as session:
        expected = np.asarray(session.render())
        session.offscreen._release_target()
        # A real GL error: a deleted framebuffer left bound (what a profile as the first call
        # did). moderngl re-binds it after making the next framebuffer: GL_INVALID_OPERATION.
        texture = gl.texture(SIZE, 4)
        stale = gl.framebuffer([texture])
        stale.use()
        stale.release()
        texture.release()
        with pytest.raises(KurvError, match="OpenGL error .*can be used again"):
            session.render()
        np.testing.assert_array_equal(np.asarray(session.render()), expected)
        assert gl.error == "GL_NO_ERROR"


# Every public call, as a first call and as the call after any other. `None` marks a call that
# must be refused with a KurvError in that state (after close()).
CALLS = {
    "open": lambda s: s.open(ANIMATED) and None,
    "set": lambda s: s.set(effect="ssao", time=0.25) and None,
    "properties": lambda s: (s.scene.name, s.config.settings.size, s.camera.eye, s.radius),
    "render": lambda s: np.asarray(s.render()),
    "render_ao": lambda s: s.render("ao"),
    "reference": lambda s: s.render("reference", spp=4),
    "turntable": lambda s: [np.asarray(i) for i in s.turntable(2)],
    "animation": lambda s: [np.asarray(i) for i in s.animation(2)],
    "profile": lambda s: sorted(s.profile(["ssao"], frames=1, warmup=0,
                                                  timer="elapsed").report),
    "compare": lambda s: s.compare(["ssao"], spp=4).scores["ssao"]["mae"],
    "close": lambda s: s.close(),
}


def _fresh(gl):
    return kurv.open(ANIMATED, size=SIZE, ctx=gl, report=lambda line: None)


def _equal(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def alone(gl_context, cache_dir):
    """Each call alone on a fresh session: the values expected after any other call."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("KURV_CACHE_DIR", str(cache_dir))
        values = {}
        for name, call in CALLS.items():
            with _fresh(gl_context) as session:
                values[name] = call(session)
    return values


@pytest.mark.parametrize("first", list(CALLS))
def test_every_call_works_after_any_other_on_a_fresh_session(gl, first, alone, cache_dir,
                                                              monkeypatch):
    monkeypatch.setenv("KURV_CACHE_DIR", str(cache_dir))
    for second, call in CALLS.items():
        with _fresh(gl) as session:
            CALLS[first](session)
            if first == "close" and second != "close":  # close() itself is idempotent
                with pytest.raises(KurvError, match="closed"):
                    call(session)
                continue
            if first == "set" and second not in ("set", "close"):
                continue  # another effect and time: compared below, against its own
            got = call(session)
            assert _equal(got, alone[second]), (first, second)
            assert gl.error == "GL_NO_ERROR", (first, second)
    # After set(), each call renders what a session opened with those settings renders.
    with kurv.open(ANIMATED, size=SIZE, ctx=gl, effect="ssao", time=0.25) as direct, \
            _fresh(gl) as changed:
        changed.set(effect="ssao", time=0.25)
        for name in ("render", "render_ao", "turntable", "animation"):
            assert _equal(CALLS[name](changed), CALLS[name](direct)), name
