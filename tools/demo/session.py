"""The demo's state and actions, apart from any window.

A `DemoSession` holds what `kurv demo` shows (the scene file and model, the renderer, the orbit
camera, the frame configuration) and everything the panel, the hotkeys and the mouse can do to
it: select effects and views, change parameters (each change makes a new `FrameConfig`, layered
over the scene file's and the command line's), load or reload scenes (a broken file leaves the
current scene in place and reports the error), frame the scene, and write a screenshot with the
scene file that re-renders it. tools/demo/app.py connects it to a window; tests drive it
directly.

The 3D view is the window less the panel: while the panel is shown it is docked to the left
edge, `panel_width` pixels wide, and the frame is rendered into the rest (`viewport`), so the
camera's aspect, the fitted camera and `frame_scene` are the viewport's, and the panel hides
nothing. A window too narrow to leave `MIN_VIEWPORT_WIDTH` pixels beside the panel shows the
view in the whole window, the panel over it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kurv.effects import ao_effect_names, default_config, pipeline, registry
from kurv.effects.base import AOEffect
from kurv.effects.composite import view_names
from kurv.effects.frame_settings import ao_radius
from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.errors import KurvError
from kurv.engine.output import write_png, write_text
from kurv.engine.params import Override, specs
from kurv.engine.render.limits import check_frame_memory, check_frame_size
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.model import Scene
from kurv.engine.scene.scene_file import SceneFile, clip_range
from kurv.tools.demo.options import DemoOptions
from kurv.tools.demo.orbit import Orbit

MIN_VIEWPORT_WIDTH = 160  # pixels beside the docked panel, or the view takes the whole window


@dataclass(frozen=True)
class Hotkey:
    """A key that runs a session action; listed in the panel."""

    key: str  # moderngl-window key name, e.g. "E" or "F5"
    label: str
    action: Callable[[DemoSession], Any]
    shift: bool = False

    @property
    def name(self) -> str:
        """How the key is written, e.g. ``Shift+E``."""
        return f"Shift+{self.key}" if self.shift else self.key


HOTKEYS = (
    Hotkey("E", "next AO effect", lambda s: s.cycle_effect(1)),
    Hotkey("E", "previous AO effect", lambda s: s.cycle_effect(-1), shift=True),
    Hotkey("V", "next view", lambda s: s.cycle_view(1)),
    Hotkey("V", "previous view", lambda s: s.cycle_view(-1), shift=True),
    Hotkey("B", "blur on/off", lambda s: s.toggle_blur()),
    Hotkey("T", "temporal accumulation on/off", lambda s: s.toggle_accumulate()),
    Hotkey("C", "reset the history (a camera cut)", lambda s: s.reset_history()),
    Hotkey("F", "frame the scene", lambda s: s.frame_scene()),
    Hotkey("R", "reload the scene file", lambda s: s.reload()),
    Hotkey("P", "screenshot: PNG + scene file", lambda s: s.request_screenshot()),
    Hotkey("Y", "vsync on/off", lambda s: setattr(s, "vsync", not s.vsync)),
    Hotkey("H", "hide/show this panel", lambda s: setattr(s, "show_ui", not s.show_ui)),
    Hotkey("A", "play/pause the glTF animation", lambda s: s.toggle_play()),
)


class DemoSession:
    """The demo's scene, renderer, camera and settings.

    Args:
        ctx: the moderngl context to render with (the window's).
        options: the command-line options.
        panel_width: framebuffer pixels the docked panel takes from the window's left edge
            while it is shown (0: the view always takes the whole window).

    Raises:
        KurvError: when the initial scene cannot be loaded.
    """

    def __init__(self, ctx: Any, options: DemoOptions, panel_width: int = 0):
        self.options = options
        self.offscreen = OffscreenRenderer(pipeline(), ctx)  # model cache, uploaded model
        self.renderer = self.offscreen.renderer
        scene = SceneFile.load(options.scene, default_config())
        self.window_size: tuple[int, int] = options.size or scene.size  # the app keeps it
        self.panel_width = panel_width
        self.vsync: bool = options.vsync
        self.show_ui: bool = options.ui
        self.size: tuple[int, int] = self.viewport()[2:]  # the last frame's size
        self.error: str | None = None  # the last failed action, shown in the panel
        self.status = ""  # the last completed action
        self.screenshot_requested = False
        self.scene: SceneFile = scene
        self.model: Scene  # the model shown (engine.scene.model.Scene)
        self.config: FrameConfig  # the configuration the next frame renders with
        self.orbit: Orbit
        self._apply(scene)

    # -- scenes ----------------------------------------------------------------------------

    def _apply(self, scene: SceneFile) -> None:
        """Show `scene` with the command line's effect, view and ``--set`` values on top."""
        opts = self.options
        try:
            shown = scene.with_camera(opts.camera)
        except KurvError as err:
            raise KurvError(err.message.removeprefix("camera: "), "--camera") from None
        stage = self.offscreen.stage(shown, overrides=opts.overrides, effect=opts.effect,
                                     view=opts.view, radius=opts.radius)
        model = stage.model
        w, h = self.viewport()[2:]  # a fitted camera frames the model in the viewport
        orbit = Orbit.from_camera(scene.resolve_camera(model, w / max(h, 1)))
        # An animated glTF model plays its clip (the scene's [animation], else the first),
        # looping, from the scene's time (stage() checked the clip).
        clip, clip_time = stage.pose
        self.scene, self.model, self.orbit, self.config = scene, model, orbit, stage.config
        self.clip, self.clip_time = clip, clip_time
        if model.animation is not None and self.clip is None:
            self.clip = 0
        self.playing = model.animation is not None

    # -- animation ---------------------------------------------------------------------------

    def toggle_play(self) -> None:
        """Pause or resume the animation (a model without one ignores it)."""
        self.playing = not self.playing and self.model.animation is not None

    @property
    def clips(self) -> list[tuple[str | None, float]]:
        """(name, duration in seconds) of the model's animations (none for a static model)."""
        return self.model.animation.clips if self.model.animation is not None else []

    def set_clip(self, clip: int | str) -> None:
        """Play another clip (name or index) from its start."""
        self.model.animation.clip_index(clip)  # a SceneError for an unknown one
        self.clip, self.clip_time = clip, 0.0
        self.model.set_pose(self.clip, 0.0)

    def set_clip_time(self, seconds: float) -> None:
        """Pose the model at `seconds` of its clip (the panel's scrubber)."""
        if self.model.animation is None:
            return
        duration = self.clips[self.model.animation.clip_index(self.clip)][1]
        self.clip_time = min(max(float(seconds), 0.0), duration)
        self.model.set_pose(self.clip, self.clip_time)

    def file_cameras(self) -> list[Any]:
        """The model file's cameras that kurv can look through (gltf_scene.FileCamera)."""
        from kurv.engine.scene.gltf_batches import file_cameras

        return [c for c in file_cameras(self.model) if c.camera is not None]

    def use_file_camera(self, index: int) -> None:
        """Look through the file's camera `index` (of `file_cameras`); orbiting starts there.
        A cut: the history starts again."""
        self.orbit = Orbit.from_camera(self.file_cameras()[index].camera)
        self.renderer.reset_history()

    def advance(self, seconds: float) -> None:
        """Move the playing clip on by `seconds` of wall time (times the scene's speed),
        looping at its end, and pose the model there."""
        if not self.playing or self.model.animation is None:
            return
        speed = self.scene.animation.speed if self.scene.animation is not None else 1.0
        duration = self.model.animation.clips[self.model.animation.clip_index(self.clip)][1]
        t = self.clip_time + speed * seconds
        self.clip_time = t % duration if duration > 0 else 0.0
        self.model.set_pose(self.clip, self.clip_time)

    def load(self, path: str | Path) -> bool:
        """Load another scene file; on failure keep the current scene and set `error`.

        Everything that can fail happens before anything shown is replaced: the scene file is
        read, the model decoded (textures included) and checked, the camera and the pose
        resolved and the model uploaded (`OffscreenRenderer.stage`); only then does the
        session switch. Whatever goes wrong, a bug included, becomes the panel's one error
        line: the window stays up with the scene it had.
        """
        try:
            self._apply(SceneFile.load(Path(path), default_config()))
        except KurvError as err:
            self.error = str(err)
            return False
        except Exception as err:  # noqa: BLE001 - a bug must not take the window down
            reason = f"{type(err).__name__}: {err}"
            self.error = str(KurvError(f"internal error ({reason[:200]}); please report it to "
                                       "the kurv developers with this file", path))
            return False
        self.error = None
        self.status = f"loaded {path}"
        clear = getattr(self.renderer.profiler, "clear", None)
        if callable(clear):
            clear()  # timings of the previous scene would mislead
        return True

    def reload(self) -> bool:
        """Read the current scene file again (edits to it show up)."""
        return self.load(self.scene.source)

    # -- effects, views, parameters ----------------------------------------------------------

    @property
    def effect_names(self) -> list[str]:
        """The selectable AO effects, "none" first."""
        return ao_effect_names()

    @property
    def effect(self) -> str:
        """The selected AO effect name (or "none")."""
        return self.config.settings.effect

    @property
    def view(self) -> str:
        """The selected view."""
        return self.config.settings.view

    @property
    def active_effect(self) -> AOEffect:
        """The selected AO effect's instance."""
        effect = self.renderer.effects[self.effect]
        assert isinstance(effect, AOEffect)
        return effect

    @property
    def active_params(self) -> Any:
        """The selected AO effect's current parameters."""
        return self.config.of(self.effect)

    def set_effect(self, name: str) -> None:
        """Select an AO effect by name; the next frame uses it. Raises KurvError if unknown."""
        self.config = self.config.with_layer([Override(SETTINGS, "effect", name)])

    @property
    def view_names(self) -> list[str]:
        """The views the composite can show."""
        return list(view_names())

    @property
    def ao_resolution(self) -> str:
        """The AO's resolution: "full" or "half"."""
        return self.config.settings.ao_resolution

    def set_ao_resolution(self, value: str) -> None:
        """Run the AO at "full" or "half" resolution from the next frame."""
        self.config = self.config.with_layer([Override(SETTINGS, "ao_resolution", value)])

    def set_view(self, name: str) -> None:
        """Select a view by name; the next frame shows it. Raises KurvError if unknown."""
        self.config = self.config.with_layer([Override(SETTINGS, "view", name)])

    def cycle_effect(self, step: int) -> None:
        """Select the next (step 1) or previous (-1) AO effect."""
        self.set_effect(_cycle(self.effect_names, self.effect, step))

    def cycle_view(self, step: int) -> None:
        """Show the next (step 1) or previous (-1) view."""
        self.set_view(_cycle(self.view_names, self.view, step))

    def params(self, effect: str) -> Any:
        """The current parameters of `effect`."""
        return self.config.of(effect)

    def shown_params(self, effect: str) -> Any:
        """`params(effect)` as the panel shows them: an AO effect's unset radius as the radius
        it runs with (effects/frame_settings.py `ao_radius`: the frame's, "auto" a fraction of
        the model's size), in world units, so that its widget drags from there in steps of its
        size. Nothing is written back: the effect's own radius is set only when it is changed."""
        params = self.params(effect)
        if getattr(params, "radius", 0) is None:
            shown = ao_radius(self.config, self.model.rest_radius, effect)
            return dataclasses.replace(params, radius=shown)
        return params

    def set_params(self, effect: str, **changes: Any) -> None:
        """Change parameters of `effect` (checked against their declarations)."""
        self.config = self.config.with_layer(Override.each(effect, changes))

    def toggle_blur(self) -> None:
        """Switch the selected effect's blur on or off."""
        self.set_params(self.effect, blur=not self.active_params.blur)

    def toggle_accumulate(self) -> None:
        """Switch the selected effect's temporal accumulation on or off."""
        self.set_params(self.effect, accumulate=not self.active_params.accumulate)

    def reset_history(self) -> None:
        """A camera cut: the next frame starts the history again (frame 0)."""
        self.renderer.reset_history()
        self.status = "history reset"

    @property
    def history_status(self) -> str:
        """The frame counter and the history's memory, as the panel shows them."""
        r = self.renderer
        mib = r.history.allocated_bytes / 2**20
        return f"frame {r.frame_index} since reset ({r.history.resets} resets), {mib:.1f} MiB"

    # -- viewport and camera -----------------------------------------------------------------

    def viewport(self) -> tuple[int, int, int, int]:
        """Where the 3D view goes in the window: (x, y, width, height) in framebuffer pixels,
        GL's convention (origin at the bottom left): right of the docked panel while it is
        shown, else the whole window."""
        w, h = self.window_size
        docked = self.show_ui and 0 < self.panel_width <= w - MIN_VIEWPORT_WIDTH
        x = self.panel_width if docked else 0
        return x, 0, w - x, h

    def camera(self) -> Camera:
        """The current view, with clip distances that keep the whole model in view."""
        near, far = clip_range(self.orbit.eye, self.model.bounds)
        return self.orbit.camera(near, far)

    def frame_scene(self) -> None:
        """Frame the model from the current direction (Camera.fit), keeping up and fov."""
        fitted = Camera.fit(self.model.sample_points(), self.size[0] / max(self.size[1], 1),
                            fov=self.orbit.fov, direction=tuple(self.orbit.direction),
                            up=tuple(self.orbit.up))
        self.orbit = Orbit.from_camera(fitted)
        self.renderer.reset_history()  # a cut

    def hotkey(self, key: str, shift: bool) -> bool:
        """Run the action bound to `key` (a moderngl-window key name); whether there was one."""
        for hk in HOTKEYS:
            if hk.key == key and hk.shift == shift:
                hk.action(self)
                return True
        return False

    def check_size(self, size: tuple[int, int]) -> None:
        """Raise KurvError when a frame of `size` (width, height) cannot be drawn: past the
        driver's limits or `MAX_FRAME_BYTES` for the current configuration (checked before
        anything of that size is allocated, as `OffscreenRenderer.stage` does)."""
        ctx = self.offscreen.ctx
        check_frame_size(ctx, size)
        check_frame_memory(self.renderer.declare(None, size, self.camera(), self.config))

    # -- frames and screenshots --------------------------------------------------------------

    def render(self, target: Any, size: tuple[int, int], exports: tuple[str, ...] = ()):
        """Render one frame into framebuffer `target`; the exported textures by name."""
        self.size = size
        return self.renderer.render(target, size, self.camera(), self.config, exports)

    def scene_file(self) -> SceneFile:
        """The current settings as a scene file: size, effect, view and every parameter."""
        config = self.config.with_layer([Override(SETTINGS, "size", tuple(self.size))])
        tables = tuple(name for name, cls in registry().items() if specs(cls.Params))
        return dataclasses.replace(self.scene.with_config(config, tables), output=None)

    def request_screenshot(self) -> None:
        """Ask for a screenshot of the next frame, rendered without the panel."""
        self.screenshot_requested = True

    def write_screenshot(self, image: Any) -> tuple[Path, Path] | None:
        """Write `image` and the scene file that re-renders it (same stem) into ``shot_dir``.

        Returns:
            The PNG and the TOML paths, or None when they cannot be written (`error` says why).
        """
        folder = self.options.shot_dir
        stem = self.scene.name
        index = 1
        while (folder / f"{stem}-{index:03d}.png").exists():
            index += 1
        png, toml = folder / f"{stem}-{index:03d}.png", folder / f"{stem}-{index:03d}.toml"
        text = self.scene_file().to_toml(camera=self.camera(), relative_to=folder)
        try:
            write_text(toml, f"# Written by kurv demo; render it with: kurv render {toml.name}\n"
                       + text)
            write_png(png, image)
        except KurvError as err:  # e.g. a read-only folder: say so, keep running
            self.error = str(err)
            return None
        self.status = f"wrote {png} and {toml.name}"
        return png, toml


def _cycle(names: Iterable[str], current: str, step: int) -> str:
    names = list(names)
    return names[(names.index(current) + step) % len(names)] if current in names else names[0]
