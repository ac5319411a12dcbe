"""Drives `kurv demo` in a headless moderngl-window window (EGL, no display) for tests.

Synthetic input goes through the window's event functions, the same callbacks a real backend
calls, so it reaches the app's ``on_*`` handlers and ImGui exactly as a user's would. The demo's
window has its own GL context, which every call that draws makes current first (as the window
backend does before it calls the app), the way every other owner of a context does.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

from moderngl_window.context.base import KeyModifiers

from kurv.tools.demo.app import DemoApp, open_demo
from kurv.tools.demo.options import DemoOptions

FRAME_TIME = 1 / 60


class DemoDriver:
    """One demo app plus helpers to feed it frames and input.

    Args:
        options: the demo options (the window backend is forced to "headless").
    """

    def __init__(self, options: DemoOptions):
        options.window = "headless"
        self.app: DemoApp = open_demo(options)
        self.wnd = self.app.wnd
        self._time = 0.0
        self._mouse = (0, 0)

    @property
    def session(self):
        """The app's DemoSession."""
        return self.app.session

    @property
    def rects(self) -> dict[str, tuple[float, float, float, float]]:
        """Where the panel drew each widget in the last frame."""
        return self.app.panel.rects

    @contextlib.contextmanager
    def current(self) -> Iterator[Any]:
        """The demo's GL context, made current (``with ctx:`` would leave none current on exit:
        glcontext 3.0 does not restore the previous one)."""
        self.app.ctx.__enter__()
        yield self.app.ctx

    def frame(self, count: int = 1) -> None:
        """Render `count` frames."""
        with self.current():
            for _ in range(count):
                self._time += FRAME_TIME
                self.wnd.render(self._time, FRAME_TIME)
                self.wnd.swap_buffers()

    def load(self, path: Any) -> bool:
        """Load a scene file as the panel would (the upload needs the demo's context)."""
        with self.current():
            return self.session.load(path)

    def image(self):
        """The window's image after the last frame, (h, w, 3) uint8, row 0 at the top."""
        with self.current():
            return self.app.read_image()

    def read(self, name: str):
        """A buffer of the last frame (it must be in ``app.exports``) as a float32 array."""
        with self.current():
            return self.session.renderer.read(name, self.app.textures)

    def resize(self, width: int, height: int) -> None:
        """Resize the framebuffer as a window backend would (0 x 0: minimised)."""
        with self.current():
            if width > 0 and height > 0:
                # The headless window deletes its bound framebuffer and makes a new one, and
                # moderngl re-binds the previously bound (deleted) one after creating a
                # framebuffer: GL_INVALID_OPERATION. Bind the default framebuffer first.
                self.app.ctx.detect_framebuffer(0).use()
                self.wnd.size = (width, height)
                self.wnd.use()
            self.wnd.resize(width, height)

    # -- mouse -------------------------------------------------------------------------------

    def move(self, x: float, y: float) -> None:
        """Move the cursor (no button down), then render a frame."""
        dx, dy = x - self._mouse[0], y - self._mouse[1]
        self._mouse = (x, y)
        self.wnd.mouse_position_event_func(x, y, dx, dy)
        self.frame()

    def press(self, button: str = "left") -> None:
        """Press a button at the cursor, then render a frame."""
        code = getattr(self.wnd.mouse, button)
        setattr(self.wnd.mouse_states, button, True)  # backends set this before dispatching
        self.wnd.mouse_press_event_func(*self._mouse, code)
        self.frame()

    def drag_to(self, x: float, y: float, steps: int = 4) -> None:
        """Drag (with the pressed buttons) to (x, y) in `steps` moves, a frame after each."""
        x0, y0 = self._mouse
        for k in range(1, steps + 1):
            px, py = x0 + (x - x0) * k / steps, y0 + (y - y0) * k / steps
            dx, dy = px - self._mouse[0], py - self._mouse[1]
            self._mouse = (px, py)
            self.wnd.mouse_drag_event_func(px, py, dx, dy)
            self.frame()

    def release(self, button: str = "left") -> None:
        """Release a button at the cursor, then render a frame."""
        setattr(self.wnd.mouse_states, button, False)
        self.wnd.mouse_release_event_func(*self._mouse, getattr(self.wnd.mouse, button))
        self.frame()

    def scroll(self, steps: float) -> None:
        """Turn the wheel at the cursor, then render a frame."""
        self.wnd.mouse_scroll_event_func(0.0, steps)
        self.frame()

    def point(self, key: str, fx: float = 0.5, fy: float = 0.5) -> tuple[float, float]:
        """A point inside widget `key` at fractions (fx, fy) of its frame."""
        x0, y0, x1, y1 = self.rects[key]
        return x0 + fx * (x1 - x0), y0 + fy * (y1 - y0)

    def click(self, key: str, fx: float = 0.5) -> None:
        """Click widget `key` (at fraction `fx` of its width); the last frame shows the result.

        ImGui acts on a click while drawing the panel, after that frame's passes were declared,
        so one more frame follows the release."""
        self.move(*self.point(key, fx))
        self.press()
        self.release()
        self.frame()

    def drag_slider(self, key: str, start: float, end: float) -> None:
        """Press on slider `key` at fraction `start` of its frame and drag to `end`."""
        self.move(*self.point(key, start))
        self.press()
        self.drag_to(*self.point(key, end))
        self.release()

    def choose(self, key: str, item: str) -> None:
        """Open combo `key` and pick `item`."""
        self.click(key)
        self.frame()  # a popup is placed for real in its second frame
        self.click(f"{key}:{item}")

    # -- keys --------------------------------------------------------------------------------

    def key(self, name: str, shift: bool = False, ctrl: bool = False) -> None:
        """Press a key (moderngl-window key name) with modifiers, release it and them, with
        a frame after each."""
        keys = self.app.keys
        mods = KeyModifiers()
        mods.shift, mods.ctrl = shift, ctrl
        code = getattr(keys, name)
        self.wnd.key_event_func(code, keys.ACTION_PRESS, mods)
        self.frame()
        self.wnd.key_event_func(code, keys.ACTION_RELEASE, KeyModifiers())
        self.frame()

    def hold(self, name: str, frames: int, shift: bool = False) -> None:
        """Hold a key down for `frames` frames, then release it (a frame follows)."""
        keys = self.app.keys
        mods = KeyModifiers()
        mods.shift = shift
        self.wnd.key_event_func(getattr(keys, name), keys.ACTION_PRESS, mods)
        self.frame(frames)
        self.wnd.key_event_func(getattr(keys, name), keys.ACTION_RELEASE, KeyModifiers())
        self.frame()

    def close(self) -> None:
        """Close the window (the app frees what it made) and its context."""
        self.app.ctx.__enter__()
        self.wnd.close()
        self.wnd.destroy()
