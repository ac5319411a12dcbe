"""The demo's ImGui panel, generated from the parameter declarations.

`param_widget` turns one declared parameter (engine/params.py) into a widget: a checkbox for a
bool, a combo for choices, a slider with the declared range and unit for a bounded number
(logarithmic when the range spans two decades or more), a drag field for an unbounded one; the
tooltip is the parameter's doc, its range and whether it selects a shader variant. `Panel` lays
out the AO effect and its presets, every parameter of that effect, the view, blur, the composite
lighting, scene loading, screenshots, the profiler (tools/demo/panel_profiler.py) and the hotkeys.

The panel changes the session directly; the frame after a change uses it (parameters are
uniforms or select cached shader variants). It records where each widget was drawn
(`Panel.rects`), which lets tests aim synthetic mouse input at a widget.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from imgui_bundle import imgui

from kurv.effects import NO_AO, registry
from kurv.effects.half_resolution import RESOLUTIONS
from kurv.engine.errors import KurvError
from kurv.engine.params import ParamSpec, specs
from kurv.tools.demo.orbit import NAVIGATION
from kurv.tools.demo.panel_profiler import draw_profiler
from kurv.tools.demo.session import HOTKEYS, DemoSession

PANEL_WIDTH = 330
LABEL_WIDTH = 130  # room for widget labels right of the frames
KEY_COLUMN = 80  # x of the descriptions in the key list
ERROR_COLOR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
LOG_RANGE = 100.0  # range ratio at and above which a slider is logarithmic
UNBOUNDED_FLOAT = 1e30  # a drag field's "no bound" (ImGui clamps drags to min/max)
UNBOUNDED_INT = 2**31 - 1

Rect = tuple[float, float, float, float]  # x0, y0, x1, y1 in window units (y down)


def _record(rects: dict[str, Rect] | None, key: str, width: float | None = None) -> None:
    """Store the last item's rectangle; `width` trims it to the frame (without the label)."""
    if rects is None:
        return
    lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    x1 = hi.x if width is None else min(hi.x, lo.x + width)
    rects[key] = (lo.x, lo.y, x1, hi.y)


def combo(label: str, items: Sequence[str], current: str, *, key: str,
          rects: dict[str, Rect] | None = None,
          names: Callable[[str], str] = str) -> str | None:
    """A combo box over `items`; the newly chosen item, or None. Items are recorded as
    ``key:item`` while the list is open."""
    width = imgui.calc_item_width()
    opened = imgui.begin_combo(label, names(current))
    _record(rects, key, width)
    chosen = None
    if opened:
        for item in items:
            if imgui.selectable(names(item), item == current)[0]:
                chosen = item
            _record(rects, f"{key}:{item}")
        imgui.end_combo()
    return chosen if chosen != current else None


def tooltip(s: ParamSpec) -> str:
    """A parameter's tooltip: its doc, its range and whether it is a shader variant."""
    lines = [s.doc] if s.doc else []
    lines.append(f"{s.name}: {s.describe_range()}, default {s.default}")
    if s.define:
        lines.append(f"shader variant (#define {s.define}); variants are cached")
    return "\n".join(lines)


def logarithmic(s: ParamSpec) -> bool:
    """Whether a bounded number gets a logarithmic slider: its range spans `LOG_RANGE` or more,
    from its lower bound, or for a range starting at 0 from its default (0 itself then sits at
    ImGui's epsilon, one unit of the format's last digit)."""
    if s.lo is None or s.hi is None or s.lo < 0:
        return False
    base = s.lo if s.lo > 0 else abs(s.default)
    return base > 0 and s.hi / base >= LOG_RANGE


def _drag_range(s: ParamSpec, kind: type) -> tuple[Any, Any]:
    """A drag field's (min, max): the declared bounds, a missing one as far as the type goes.

    ImGui reads min = max as "no bounds" only without AlwaysClamp; with it, an unbounded
    parameter passed as (0, 0) would be pinned to 0.
    """
    far = UNBOUNDED_INT if kind is int else UNBOUNDED_FLOAT
    return (kind(s.lo) if s.lo is not None else -far, kind(s.hi) if s.hi is not None else far)


def param_widget(s: ParamSpec, value: Any, *, key: str = "",
                 rects: dict[str, Rect] | None = None) -> tuple[bool, Any]:
    """Draw the widget for parameter `s` showing `value`; (changed, new value)."""
    key = key or s.name
    label = f"{s.name}##{key}"
    unit = f" {s.unit}".replace("%", "%%") if s.unit else ""
    clamp = imgui.SliderFlags_.always_clamp
    lo, hi = s.lo, s.hi
    width = imgui.calc_item_width()
    if s.kind is bool:
        changed, value = imgui.checkbox(label, value)
    elif s.choices:
        chosen = combo(label, s.choices, value, key=key, rects=rects)
        changed, value = chosen is not None, chosen or value
    elif s.kind is str:
        changed, value = imgui.input_text(label, value)
    elif s.kind is int:
        if lo is not None and hi is not None:
            changed, value = imgui.slider_int(label, value, int(lo), int(hi), f"%d{unit}", clamp)
        else:
            changed, value = imgui.drag_int(label, value, 1.0, *_drag_range(s, int),
                                            f"%d{unit}", clamp)
    elif s.kind is float:
        if lo is not None and hi is not None:
            flags = clamp | (imgui.SliderFlags_.logarithmic if logarithmic(s) else 0)
            changed, value = imgui.slider_float(label, value, lo, hi, f"%.4g{unit}", flags)
        else:
            speed = max(abs(value), 1e-3) * 0.01
            changed, value = imgui.drag_float(label, value, speed, *_drag_range(s, float),
                                              f"%.4g{unit}", clamp)
    elif s.kind is tuple and 2 <= len(value) <= 4:
        drag = getattr(imgui, f"drag_float{len(value)}")
        changed, value = drag(label, list(value), 0.01, *_drag_range(s, float), "%.3f", clamp)
        value = tuple(value)
    else:
        imgui.text(f"{s.name} = {value!r}")
        changed = False
    _record(rects, key, width)
    imgui.set_item_tooltip(tooltip(s))
    return changed, value


def draw_params(params: Any, owner: str, *, skip: Sequence[str] = (),
                rects: dict[str, Rect] | None = None) -> dict[str, Any]:
    """Widgets for every declared parameter of `params`; the changed values by name. One that
    has no effect in `params` (engine/params.py `Applies`) is drawn greyed out, saying when it
    applies; one that never applies is not drawn."""
    changes = {}
    for s in specs(params):
        if s.name in skip or (s.applies is not None and s.applies.never):
            continue
        inert = not s.applies_to(params)
        if inert:
            imgui.begin_disabled()
        changed, value = param_widget(s, getattr(params, s.name), key=f"{owner}.{s.name}",
                                      rects=rects)
        if inert:
            imgui.end_disabled()
            assert s.applies is not None
            imgui.set_item_tooltip(f"no effect now: applies only when {s.applies.describe()}")
        if changed and not inert:
            changes[s.name] = value
    return changes


class Panel:
    """The demo's control panel.

    Args:
        session: the demo session the panel shows and changes.
    """

    def __init__(self, session: DemoSession):
        self.session = session
        self.rects: dict[str, Rect] = {}
        self.scene_path = shown_path(session.scene.source)
        self.frame_ms: deque[float] = deque(maxlen=240)

    def draw(self, profiler: Any) -> None:
        """Draw the panel for this ImGui frame (between new_frame and render)."""
        io = imgui.get_io()
        self.frame_ms.append(io.delta_time * 1000.0)
        s = self.session
        # Docked to the left edge, the window's full height, opaque: the 3D view is the rest
        # of the window (DemoSession.viewport), so the panel covers none of the scene.
        imgui.set_next_window_pos(imgui.ImVec2(0, 0), imgui.Cond_.always)
        imgui.set_next_window_size(imgui.ImVec2(PANEL_WIDTH, max(io.display_size.y, 100)),
                                   imgui.Cond_.always)
        imgui.set_next_window_bg_alpha(1.0)
        flags = (imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_resize
                 | imgui.WindowFlags_.no_collapse)
        visible, _ = imgui.begin("kurv", None, flags)
        if visible:
            imgui.push_item_width(-LABEL_WIDTH)
            self._scene_section(s)
            self._effect_section(s)
            self._animation_section(s)
            self._camera_section(s)
            self._keys_section()  # above the profiler's plot, so it is on screen at 960 px
            if imgui.collapsing_header("Profiler", imgui.TreeNodeFlags_.default_open):
                draw_profiler(profiler, list(self.frame_ms))
            imgui.pop_item_width()
        imgui.end()

    @staticmethod
    def background() -> tuple[float, float, float]:
        """The panel's background colour (ImGui's window background, as drawn: opaque)."""
        c = imgui.get_style().color_(imgui.Col_.window_bg)
        return c.x, c.y, c.z

    # -- sections ----------------------------------------------------------------------------

    def _scene_section(self, s: DemoSession) -> None:
        model = s.model
        imgui.text(f"{s.scene.name}: {model.triangle_count:,} triangles, "
                   f"{s.size[0]}x{s.size[1]} px")
        imgui.text("scene file")  # its own line: the field gets the panel's whole width
        imgui.push_item_width(-1)
        _, self.scene_path = imgui.input_text("##path", self.scene_path)
        imgui.pop_item_width()
        _record(self.rects, "scene_path")
        imgui.set_item_tooltip(str(Path(self.scene_path).expanduser().absolute()))
        if imgui.button("Load"):
            s.load(self.scene_path)
        _record(self.rects, "load")
        imgui.same_line()
        if imgui.button("Reload (R)"):
            s.reload()
        _record(self.rects, "reload")
        if s.error:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(ERROR_COLOR, f"error: {s.error}")
            imgui.pop_text_wrap_pos()
            if imgui.small_button("dismiss"):
                s.error = None
            _record(self.rects, "dismiss")

    def _effect_section(self, s: DemoSession) -> None:
        imgui.separator_text("Ambient occlusion")
        chosen = combo("AO effect (E)", s.effect_names, s.effect, key="effect", rects=self.rects,
                       names=_effect_label)
        if chosen:
            s.set_effect(chosen)
        effect = s.active_effect
        occludes = effect.name != NO_AO  # "none" has nothing to tune
        if effect.presets:
            self._presets(s, effect)
        if occludes:
            changed, blur = imgui.checkbox("blur (B)", s.active_params.blur)
            _record(self.rects, "blur")
            if changed:
                s.set_params(effect.name, blur=blur)
            imgui.same_line()
            changed, accumulate = imgui.checkbox("accumulate (T)", s.active_params.accumulate)
            _record(self.rects, "accumulate")
            if changed:
                s.set_params(effect.name, accumulate=accumulate)
            if imgui.button("Reset history (C)"):
                s.reset_history()
            _record(self.rects, "reset_history")
            imgui.text_disabled(s.history_status)
        chosen = combo("view (V)", s.view_names, s.view, key="view", rects=self.rects)
        if chosen:
            s.set_view(chosen)
        if occludes:
            chosen = combo("AO resolution", list(RESOLUTIONS), s.ao_resolution,
                           key="ao_resolution", rects=self.rects)
            if chosen:
                s.set_ao_resolution(chosen)
        if occludes:
            self._params(s, effect.name, f"{effect.name} parameters",
                         skip=("blur", "accumulate"), open_=True)
            if s.active_params.accumulate:
                self._params(s, "temporal", "temporal accumulation", open_=False)
        self._params(s, "composite", "composite lighting", open_=False)

    def _presets(self, s: DemoSession, effect: Any) -> None:
        params = s.params(effect.name)
        current = next((name for name, values in effect.presets.items()
                        if all(getattr(params, k) == v for k, v in values.items())),
                       "custom")
        chosen = combo("preset", list(effect.presets), current, key="preset", rects=self.rects)
        if chosen:
            s.set_params(effect.name, **effect.presets[chosen])

    def _params(self, s: DemoSession, name: str, title: str, skip: Sequence[str] = (),
                open_: bool = True) -> None:
        flags = imgui.TreeNodeFlags_.default_open if open_ else 0
        expanded = imgui.collapsing_header(f"{title}##{name}", flags)
        _record(self.rects, f"header:{name}")
        if not expanded:
            return
        changes = draw_params(s.params(name), name, skip=skip, rects=self.rects)
        if changes:
            try:
                s.set_params(name, **changes)
            except KurvError as err:  # e.g. a value typed outside the range
                s.error = str(err)

    def _animation_section(self, s: DemoSession) -> None:
        clips = s.clips
        if not clips:
            return
        imgui.separator_text("Animation")
        names = [f"{i}: {name or '(unnamed)'} ({length:.2f} s)"
                 for i, (name, length) in enumerate(clips)]
        current = s.model.animation.clip_index(s.clip)
        chosen = combo("clip", names, names[current], key="clip", rects=self.rects)
        if chosen:
            s.set_clip(names.index(chosen))
        changed, playing = imgui.checkbox("play (A)", s.playing)
        _record(self.rects, "play")
        if changed and playing != s.playing:
            s.toggle_play()
        length = clips[current][1]
        changed, t = imgui.slider_float("time##clip", s.clip_time, 0.0, max(length, 1e-3),
                                        "%.3f s")
        _record(self.rects, "clip_time")
        if changed:
            s.set_clip_time(t)

    def _camera_section(self, s: DemoSession) -> None:
        imgui.separator_text("Camera and output")
        cameras = s.file_cameras()
        if cameras:
            names = [f"{c.index}: {c.name or 'camera'} (node {c.node})" for c in cameras]
            chosen = combo("file camera", ["orbit", *names], "orbit", key="file_camera",
                           rects=self.rects)
            if chosen:
                s.use_file_camera(names.index(chosen))
        if imgui.button("Frame the scene (F)"):
            s.frame_scene()
        _record(self.rects, "frame")
        imgui.same_line()
        if imgui.button("Screenshot (P)"):
            s.request_screenshot()
        _record(self.rects, "screenshot")
        _, s.vsync = imgui.checkbox("vsync (Y)", s.vsync)
        _record(self.rects, "vsync")
        if s.status:
            imgui.text_disabled(s.status)

    def _keys_section(self) -> None:
        if not imgui.collapsing_header("Keys"):  # closed at first: one line until opened
            return
        for hk in HOTKEYS:
            imgui.text(hk.name)
            imgui.same_line(KEY_COLUMN)
            imgui.text_disabled(hk.label)
        imgui.push_text_wrap_pos(0.0)
        for what, keys in NAVIGATION:
            imgui.text(f"{what}:")
            imgui.same_line(KEY_COLUMN)
            imgui.text_disabled(keys)
        imgui.pop_text_wrap_pos()


def shown_path(path: Path) -> str:
    """A scene path as the panel's field shows it: relative to the working folder when it lies
    inside it (short enough to read whole), else absolute."""
    absolute = Path(path).absolute()
    try:
        return str(absolute.relative_to(Path.cwd()))
    except ValueError:
        return str(absolute)


def _effect_label(name: str) -> str:
    return registry()[name].label or name
