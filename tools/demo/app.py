"""The `kurv demo` window: moderngl-window events, the ImGui pass and scripted runs.

This is the only module that imports moderngl-window's window classes. `DemoApp` connects a
window to a `DemoSession` (tools/demo/session.py): mouse and keys move the orbit camera or go to
ImGui (whichever the cursor is over), hotkeys run session actions, and each frame the session's
Renderer draws into the window's framebuffer, imported as ``screen``, with the panel as the pass
``ui`` after ``composite`` (Renderer.overlays), so the profiler times it like any other pass.

The frame is rendered at the size of the session's viewport (the window less the docked panel)
and drawn into that rectangle of the window: the window framebuffer's viewport is set to it
while the frame's passes run (a framebuffer's ``use()`` applies its viewport; the ImGui pass
sets the whole window's itself), and the strip under the panel is cleared to the panel's colour.

Scripted runs (``--frames N --screenshot PATH``) render N frames, write the final window image,
panel included, print ``wrote PATH`` and close. The screenshot button writes the viewport alone.
A zero-sized framebuffer (a minimised window) renders nothing.
"""

from __future__ import annotations

import logging
import os
import warnings
from typing import Any

import moderngl
import numpy as np
from imgui_bundle import imgui, implot

with warnings.catch_warnings():  # known harmless, filtered here where it arises: moderngl-window
    # imports PyGLM as `import glm`, which PyGLM 2.8 answers with a PendingDeprecationWarning
    # (once: the module is cached); kurv itself imports `from pyglm import glm`
    warnings.filterwarnings("ignore", message='Importing PyGLM via "import glm"',
                            category=PendingDeprecationWarning)
    import moderngl_window as mglw

from kurv.effects import default_config, pipeline
from kurv.engine.errors import MAX_LINE_CHARS, KurvError, printable, say
from kurv.engine.output import write_png
from kurv.engine.profiling.profiler import create_profiler
from kurv.engine.render.offscreen import MAX_ERROR_FLAGS
from kurv.engine.render.resources import release_framebuffer
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.demo.imgui_input import ImGuiInput, key_codes
from kurv.tools.demo.imgui_renderer import ImGuiRenderer
from kurv.tools.demo.options import WINDOW_BACKENDS, DemoOptions
from kurv.tools.demo.panel import PANEL_WIDTH, Panel
from kurv.tools.demo.session import DemoSession

log = logging.getLogger("kurv.demo")
MIN_DT = 1e-4  # ImGui needs a positive frame time


def window_keys(wnd: Any) -> Any:
    """The window's key codes; GLFW's for the headless window, whose keys are all undefined
    (it has no keyboard, so synthetic key events use GLFW codes)."""
    if key_codes(wnd.keys):
        return wnd.keys
    from moderngl_window.context.glfw.keys import Keys

    return Keys


class DemoApp(mglw.WindowConfig):
    """The demo window. Build it with `open_demo()`, run it with `run_demo()`.

    Attributes:
        session: the scene, renderer, camera and settings.
        exports: buffers each frame keeps readable (`Renderer.read(name, textures)`).
        textures: the last frame's exported textures.
        gl_errors: GL errors seen after frames (should stay empty).
    """

    title = "kurv demo"
    gl_version = (3, 3)
    aspect_ratio = None  # type: ignore[assignment]  # the default 16:9 letterboxes others
    resizable = True
    clear_color = None  # type: ignore[assignment]  # composite covers every pixel
    log_level = logging.WARNING

    def __init__(self, options: DemoOptions, **kwargs: Any):
        super().__init__(**kwargs)
        self.options = options
        self.size: tuple[int, int] = (int(self.wnd.buffer_size[0]), int(self.wnd.buffer_size[1]))
        self.session = DemoSession(self.ctx, options, panel_width=self._panel_pixels())
        self.session.window_size = self.size
        self.session.renderer.profiler = create_profiler(self.ctx, mode="auto")
        self.session.renderer.overlays.append(self._add_ui_pass)
        self.keys = window_keys(self.wnd)
        self._key_names = key_codes(self.keys)
        self.wnd.exit_key = None  # Esc is handled here: it must not quit while typing
        self.minimised = False
        self.frames = 0
        self.exports: tuple[str, ...] = ()
        self.textures: dict[str, Any] = {}
        self.gl_errors: list[str] = []
        self.frame_errors: list[str] = []  # GL errors raised inside a frame (recovered from)
        self._held: set[str] = set()
        self._shift = False
        self._camera_drag = False
        self._ui_now = False
        self._readback: tuple[Any, Any] | None = None
        self._imgui_context: Any = imgui.create_context()
        self._implot_context: Any = implot.create_context()
        imgui.get_io().set_ini_filename("")  # no imgui.ini in the working folder
        self.imgui = ImGuiRenderer(self.ctx)
        self.input = ImGuiInput(self.keys, self.wnd.mouse, self._imgui_context)
        self.input.resize(self.wnd.size, self.size)
        self.panel = Panel(self.session)
        self.panel_colour = Panel.background()  # ImGui's context is current here

    # -- frames ------------------------------------------------------------------------------

    def on_render(self, time: float, frame_time: float) -> None:
        """Render one frame (skipped while the framebuffer is empty)."""
        w, h = self.size
        if w <= 0 or h <= 0 or self.minimised:
            return
        s = self.session
        if self.wnd.vsync != s.vsync:
            self.wnd.vsync = s.vsync
        shot = s.screenshot_requested
        self._ui_now = s.show_ui and not shot
        if not self._ui_wants_keyboard():
            s.orbit.navigate(self._held, self._shift, frame_time, h)
        self.input.io.delta_time = max(frame_time, MIN_DT)
        s.advance(frame_time)  # an animated glTF model plays its clip
        s.window_size = (w, h)
        x, y, vw, vh = s.viewport()
        fbo = self.wnd.fbo
        if x > 0:  # under the panel: its own colour, so no stale pixels show through
            fbo.clear(*self.panel_colour, viewport=(0, 0, x, h))
        fbo.viewport = (x, y, vw, vh)
        try:
            self.textures = s.render(fbo, (vw, vh), self.exports)
        except moderngl.Error as err:  # the window and its context stay: see _recover
            self._recover(err)
            return
        finally:
            fbo.viewport = (0, 0, w, h)
        error = self.ctx.error
        if error != "GL_NO_ERROR":
            self.gl_errors.append(error)
            log.warning("GL error after frame %d: %s", self.frames, error)
        if shot:  # the viewport alone, rendered without the panel
            s.screenshot_requested = False
            written = s.write_screenshot(self.read_image()[h - y - vh:h - y, x:x + vw])
            if written:
                say("wrote " + " and ".join(str(path) for path in written))
        self.frames += 1
        if self.options.frames is not None and self.frames >= self.options.frames:
            if self.options.screenshot is not None:
                write_png(self.options.screenshot, self.read_image())
                say(f"wrote {self.options.screenshot}")
            self.wnd.close()

    def _recover(self, err: Exception) -> None:
        """A GL error inside a frame: free the frame's pooled textures and the read-back
        target (an allocation the driver refused may have left one half made), clear the error
        flags, bind the window's framebuffer and say so in the panel; the next frame renders
        from scratch in the same context."""
        self.frame_errors.append(str(err))
        self.session.renderer.pool.clear()
        self._release_readback()
        self.textures = {}
        for _ in range(MAX_ERROR_FLAGS):
            if self.ctx.error == "GL_NO_ERROR":
                break
        self.wnd.use()
        self.session.error = printable(f"OpenGL error in a frame ({err}); its textures were "
                                       "freed and the demo goes on", MAX_LINE_CHARS)
        log.warning("GL error inside frame %d: %s", self.frames, err)

    def _panel_pixels(self) -> int:
        """The docked panel's width in framebuffer pixels (ImGui lays it out in window units)."""
        window_w = max(int(self.wnd.size[0]), 1)
        return round(PANEL_WIDTH * self.size[0] / window_w)

    def _add_ui_pass(self, frame: Any) -> None:
        if self._ui_now:
            frame.graph.add_pass("ui", writes={"screen": None}, run=self._draw_ui)

    def _draw_ui(self, pc: Any) -> None:
        imgui.set_current_context(self._imgui_context)
        implot.set_current_context(self._implot_context)
        imgui.new_frame()
        self.panel.draw(self.session.renderer.profiler)
        imgui.render()
        self.imgui.render(imgui.get_draw_data())

    def read_image(self) -> np.ndarray:
        """The window's current image, (h, w, 3) uint8, row 0 at the top.

        Copied into a texture first: moderngl's ``read()`` of a window's default framebuffer
        selects a colour attachment it does not have and leaves GL_INVALID_OPERATION behind.
        """
        w, h = self.size
        if self._readback is None or self._readback[0].size != (w, h):
            self._release_readback()
            texture = self.ctx.texture((w, h), 3)
            self._readback = (texture, self.ctx.framebuffer([texture]))
        texture, framebuffer = self._readback
        self.ctx.copy_framebuffer(framebuffer, self.wnd.fbo)
        data = texture.read()
        return np.frombuffer(data, dtype=np.uint8).reshape(h, w, 3)[::-1].copy()

    def _release_readback(self) -> None:
        if self._readback is not None:
            texture, framebuffer = self._readback
            release_framebuffer(self.ctx, framebuffer)
            texture.release()
            self._readback = None

    # -- window events -----------------------------------------------------------------------

    def on_resize(self, width: int, height: int) -> None:
        """The framebuffer is now width x height pixels (0 x 0 when minimised). A size no frame
        can be drawn at (the driver's limits, `MAX_FRAME_BYTES`) is refused before anything is
        allocated: the view keeps the last good size, and the panel says so."""
        size = (int(width), int(height))
        if width > 0 and height > 0 and size != self.size:
            try:
                self.session.check_size(size)
            except KurvError as err:
                w, h = self.size
                self.session.error = printable(f"window size {width}x{height} refused "
                                               f"({err.message}); the view stays {w}x{h}",
                                               MAX_LINE_CHARS)
                return
        self.size = size
        if width > 0 and height > 0:
            self.input.resize(self.wnd.size, self.size)
            self.session.panel_width = self._panel_pixels()  # the framebuffer scale may change

    def on_iconify(self, iconified: bool) -> None:
        """Stop rendering while minimised."""
        self.minimised = bool(iconified)

    def on_key_event(self, key: Any, action: Any, modifiers: Any) -> None:
        """Keys go to ImGui; unless it is typing, hotkeys run and navigation keys are held."""
        self.input.key(key, action, modifiers)
        self._shift = bool(getattr(modifiers, "shift", False))
        name = self._key_names.get(key)
        if name is None:
            return
        if action == self.keys.ACTION_RELEASE:
            self._held.discard(name)
            return
        self._held.add(name)
        if action != self.keys.ACTION_PRESS or self._ui_wants_keyboard():
            return
        if name == "ESCAPE":
            self.wnd.close()
        else:
            self.session.hotkey(name, self._shift)

    def on_unicode_char_entered(self, char: str) -> None:
        """Typed text goes to ImGui."""
        self.input.text(char)

    def on_mouse_position_event(self, x: int, y: int, dx: int, dy: int) -> None:
        """The cursor moved with no button down."""
        self.input.mouse_position(x, y)

    def on_mouse_press_event(self, x: int, y: int, button: int) -> None:
        """A press over the panel goes to ImGui; elsewhere it starts a camera drag."""
        self.input.mouse_button(x, y, button, True)
        self._camera_drag = not self._ui_wants_mouse()

    def on_mouse_release_event(self, x: int, y: int, button: int) -> None:
        """A button went up."""
        self.input.mouse_button(x, y, button, False)
        if not self.wnd.mouse_states.any:
            self._camera_drag = False

    def on_mouse_drag_event(self, x: int, y: int, dx: int, dy: int) -> None:
        """Drag: left orbits; right, middle or Shift+left pans."""
        self.input.mouse_position(x, y)
        if self._camera_drag:
            buttons = self.wnd.mouse_states
            pan = buttons.right or buttons.middle or self._shift or self.wnd.modifiers.shift
            self.session.orbit.drag(dx, dy, bool(pan), self.wnd.size[1])  # window units

    def on_mouse_scroll_event(self, x_offset: float, y_offset: float) -> None:
        """The wheel scrolls the panel when over it, else zooms."""
        self.input.scroll(x_offset, y_offset)
        if not self._ui_wants_mouse():
            self.session.orbit.scroll(y_offset)

    def _ui_wants_mouse(self) -> bool:
        return self._ui_now and self.input.wants_mouse

    def _ui_wants_keyboard(self) -> bool:
        return self._ui_now and self.input.wants_keyboard

    def on_close(self) -> None:
        """Free the ImGui renderer and contexts while GL is still alive."""
        self.release()

    def release(self) -> None:
        """Free what the app made (idempotent)."""
        if self._imgui_context is None:
            return
        self._release_readback()
        close = getattr(self.session.renderer.profiler, "close", None)
        if callable(close):
            close()  # its GL queries
        imgui.set_current_context(self._imgui_context)
        self.imgui.release()
        implot.destroy_context(self._implot_context)
        imgui.destroy_context(self._imgui_context)
        self._imgui_context = self._implot_context = None
        self.session.offscreen.close()  # the renderer's GL objects (the window owns the context)


# -- opening and running ---------------------------------------------------------------------


def open_demo(options: DemoOptions) -> DemoApp:
    """Open the window and the app on it (the window is closed again if the app fails)."""
    if options.window not in WINDOW_BACKENDS:
        raise KurvError(f"unknown window backend '{options.window}' "
                        f"(known: {', '.join(WINDOW_BACKENDS)})", "--window")
    scene = SceneFile.load(options.scene, default_config())  # a broken scene fails before a window
    size = options.size or scene.size
    _check_window_size(scene, options, size)
    window = _create_window(options, size)
    try:
        app = DemoApp(options, ctx=window.ctx, wnd=window, timer=mglw.Timer())
    except BaseException:
        window.destroy()
        raise
    window.config = app
    window.swap_buffers()  # may report the real framebuffer size
    window.set_default_viewport()
    return app


def _check_window_size(scene: SceneFile, options: DemoOptions, size: tuple[int, int]) -> None:
    """Refuse a window no frame can be drawn in (the driver's limits, `MAX_FRAME_BYTES`) before
    it opens: a 16384x16384 window took 5.4 GB and then failed. Checked on a headless context
    with the scene as the demo shows it; without one (no EGL), the first frame's check stays."""
    from kurv.engine.errors import ContextError, ParamError
    from kurv.engine.render.limits import FrameSizeError
    from kurv.engine.render.offscreen import OffscreenRenderer

    try:
        checker = OffscreenRenderer(pipeline())
    except ContextError:
        return
    with checker:
        try:
            shown = scene.with_camera(options.camera)
            checker.stage(shown, overrides=options.overrides, effect=options.effect,
                          view=options.view, radius=options.radius, size=size)
        except FrameSizeError as err:
            raise ParamError(err.message, "--size" if options.size else scene.source) from None
        except KurvError:
            return  # anything else is the session's to report, as before


def _create_window(options: DemoOptions, size: tuple[int, int]) -> Any:
    kwargs: dict[str, Any] = dict(title=DemoApp.title, gl_version=DemoApp.gl_version, size=size,
                                  resizable=True, vsync=options.vsync, aspect_ratio=None)
    if options.window == "headless":
        kwargs["backend"] = "egl"  # no X display needed
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:  # pyglet connects to the display when its module is imported
            window = mglw.get_local_window_cls(options.window)(**kwargs)
        except Exception as err:
            detail = str(caught[0].message) if caught else str(err) or type(err).__name__
            display = os.environ.get("DISPLAY", "")
            raise KurvError(f"cannot open a {options.window} window on display '{display}' "
                            f"({detail.strip().splitlines()[0]}); use 'kurv render' for "
                            "headless images") from None
    mglw.activate_context(window=window)
    return window


def run_demo(options: DemoOptions) -> int:
    """Run the demo until the window closes (or N frames); the exit status."""
    app = open_demo(options)
    mglw.run_window_config_instance(app)
    if app.gl_errors:
        say(f"kurv: {len(app.gl_errors)} frames ended with a GL error "
            f"(first: {app.gl_errors[0]})", stderr=True)
        return 1
    return 0
