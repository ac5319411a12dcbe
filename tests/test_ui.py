"""The demo's panel: widgets generated from declarations, and the panel driving the renderer.

The first tests run the generic widget code in a bare ImGui context (no GL) with synthetic
mouse events. The rest drive the whole demo in a headless moderngl-window window (EGL, no
display) through the window's event functions, and check the parameters, the session and the
next frame's buffers read back through the renderer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from demo_driver import FRAME_TIME, DemoDriver
from imgui_bundle import imgui
from paths import SCENES
from PIL import Image

from kurv.effects import ao_effect_names, default_config
from kurv.engine.params import param, specs
from kurv.engine.render.graph import NullProfiler
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.demo.options import DemoOptions
from kurv.tools.demo.panel import PANEL_WIDTH, draw_params, logarithmic, tooltip
from kurv.tools.demo.panel_profiler import pass_timings, time_series

# -- generic widgets, in a bare ImGui context ----------------------------------------------------


@dataclass
class ToyParams:
    """One parameter of every kind the panel generates widgets for."""

    enabled: bool = param(True, doc="Switch the toy on")
    mode: str = param("b", choices=("a", "b", "c"), doc="Toy mode")
    taps: int = param(8, 1, 32, doc="Samples per pixel", define="TOY_TAPS")
    radius: float = param(0.5, 0.0, 2.0, unit="world units", doc="Toy radius")
    scale: float = param(1.0, 0.01, 100.0, doc="Spans four decades")
    strength: float = param(1.0, 0.0, 1000.0, doc="From 0, three decades above its default")
    offset: float = param(0.0, doc="Unbounded")
    tint: tuple = param((1.0, 0.5, 0.25), 0.0, 1.0, doc="Colour")


class Widgets:
    """Draws ToyParams in an ImGui window each frame and feeds it mouse events."""

    def __init__(self):
        self.context = imgui.create_context()
        io = imgui.get_io()
        io.set_ini_filename("")
        # Textures are never drawn here; ImGui just needs a renderer that says it makes them.
        io.backend_flags |= imgui.BackendFlags_.renderer_has_textures
        io.display_size = imgui.ImVec2(600, 400)
        io.delta_time = 1 / 60
        self.params = ToyParams()
        self.rects: dict = {}

    def frame(self) -> dict:
        imgui.new_frame()
        imgui.set_next_window_pos(imgui.ImVec2(0, 0))
        imgui.set_next_window_size(imgui.ImVec2(600, 400))
        imgui.begin("toy")
        changes = draw_params(self.params, "toy", rects=self.rects)
        imgui.end()
        imgui.render()
        for name, value in changes.items():
            setattr(self.params, name, value)
        return changes

    def click(self, key: str, fx: float) -> list[dict]:
        x0, y0, x1, y1 = self.rects[key]
        io = imgui.get_io()
        io.add_mouse_pos_event(x0 + fx * (x1 - x0), (y0 + y1) / 2)
        changes = [self.frame()]
        io.add_mouse_button_event(0, True)
        changes.append(self.frame())
        io.add_mouse_button_event(0, False)
        changes.append(self.frame())
        return changes


@pytest.fixture
def widgets():
    w = Widgets()
    w.frame()
    yield w
    imgui.destroy_context(w.context)


def test_no_input_changes_nothing(widgets):
    assert [widgets.frame() for _ in range(3)] == [{}, {}, {}]
    assert set(widgets.rects) >= {f"toy.{s.name}" for s in specs(ToyParams)}


def test_slider_uses_the_declared_range(widgets):
    changes = widgets.click("toy.radius", 0.75)
    assert [set(c) for c in changes if c] == [{"radius"}]  # only the clicked parameter
    # The grab is 10 px wide, so the value is within a few percent of 3/4 of [0, 2].
    assert widgets.params.radius == pytest.approx(1.5, abs=0.08)


def test_wide_ranges_get_a_logarithmic_slider(widgets):
    widgets.click("toy.scale", 0.5)
    # The middle of a logarithmic [0.01, 100] is their geometric mean 1; linear would be 50.
    assert 0.6 < widgets.params.scale < 1.6


def test_ranges_from_zero_are_logarithmic_above_the_default(widgets):
    by_name = {s.name: s for s in specs(ToyParams)}
    assert logarithmic(by_name["strength"]) and logarithmic(by_name["scale"])
    assert not logarithmic(by_name["radius"])  # [0, 2] around 0.5: linear
    widgets.click("toy.strength", 0.5)
    # [0, 1000] with 0 at ImGui's epsilon 1e-4 (format %.4g): the middle is near 10^-0.5, far
    # below the linear 500.
    assert 0.05 < widgets.params.strength < 2.0


def test_int_slider_clamps_to_its_bounds(widgets):
    widgets.click("toy.taps", 0.999)
    assert widgets.params.taps == 32
    widgets.click("toy.taps", 0.001)
    assert widgets.params.taps == 1


def test_checkbox_and_choices(widgets):
    widgets.click("toy.enabled", 0.02)
    assert widgets.params.enabled is False
    widgets.click("toy.mode", 0.5)  # opens the list
    widgets.frame()  # a popup is placed for real in its second frame
    widgets.click("toy.mode:c", 0.5)
    assert widgets.params.mode == "c"


def test_tooltip_names_doc_range_unit_and_variant():
    by_name = {s.name: s for s in specs(ToyParams)}
    text = tooltip(by_name["radius"])
    assert "Toy radius" in text and "[0, 2] world units" in text and "default 0.5" in text
    assert "#define TOY_TAPS" in tooltip(by_name["taps"])
    assert "one of a, b, c" in tooltip(by_name["mode"])


def test_profiler_view_falls_back_without_timings():
    assert pass_timings(NullProfiler()) == {}
    series = time_series(NullProfiler(), [16.0, 17.0])
    assert list(series) == ["frame"] and series["frame"].tolist() == [16.0, 17.0]

    class History:
        mode = "fenced"

        def history(self):
            return {"gbuffer": [1.0, 2.0], "frame": [5.0, 6.0]}

    series = time_series(History(), [99.0])
    assert series["frame"].tolist() == [5.0, 6.0] and series["gbuffer"].tolist() == [1.0, 2.0]


# -- the panel in the demo window -----------------------------------------------------------------

SIZE = (640, 720)
VIEWPORT = (SIZE[0] - PANEL_WIDTH, SIZE[1])  # the 3D view beside the docked panel (no HiDPI)
DEMO_SCENE = SCENES / "sphere_inside.toml"  # concave everywhere (k = 1): curvature AO > 0
needs_curvature_ao = pytest.mark.skipif("curvature_ao" not in ao_effect_names(),
                                        reason="effects/curvature_ao.py is not on this branch")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    driver = DemoDriver(DemoOptions(scene=DEMO_SCENE, size=SIZE,
                                    vsync=False, shot_dir=tmp_path_factory.mktemp("shots")))
    driver.frame(3)  # the panel lays itself out
    yield driver
    driver.close()


@pytest.fixture
def fresh(demo):
    """The demo, reset to its scene's settings, with no GL error left behind."""
    s = demo.session
    assert demo.load(DEMO_SCENE), s.error
    s.show_ui = True
    demo.app.exports = ()
    demo.frame(2)
    yield demo
    assert demo.app.gl_errors == []


def _scene_region(image: np.ndarray) -> np.ndarray:
    """The part of the window right of the panel."""
    return image[:, 360:]


def test_ui_is_a_pass_after_composite_timed_like_any_pass(fresh):
    live = [p.name for p in fresh.session.renderer.last_graph.compile().live]
    assert live[-2:] == ["composite", "ui"]
    profiler = fresh.session.renderer.profiler
    assert profiler.mode in ("elapsed", "timestamp", "fenced")  # engine/profiling/profiler.py, auto
    fresh.frame(6)
    with fresh.current():
        profiler.resolve()  # results are read a few frames late; wait for them here
    timings = profiler.rolling()
    assert list(timings)[-2:] == ["composite", "ui"]
    assert timings["ui"].gpu_ms > 0 and timings["ui"].cpu_ms > 0
    fresh.key("H")  # hide the panel: no ui pass
    assert fresh.session.show_ui is False
    fresh.frame()
    assert fresh.session.renderer.last_graph.compile().live[-1].name == "composite"


def test_view_selector_changes_the_next_frame(fresh):
    before = fresh.image()
    fresh.choose("view", "normal")
    assert fresh.session.view == "normal"
    after = fresh.image()
    # Seen from the centre, the inside of the sphere faces the camera: the view-space normal
    # is minus the pixel's view ray, shown as n / 2 + 1/2. The view is the viewport right of
    # the panel: its pixel x - x0.
    x0, _, w, h = fresh.session.viewport()
    assert x0 > 0 and x0 + w == SIZE[0]
    ys, xs = np.mgrid[100:700:50, 400:640:40]
    tan = math.tan(math.radians(fresh.session.orbit.fov) / 2)
    rays = np.stack([((xs - x0 + 0.5) / w * 2 - 1) * tan * w / h, (1 - (ys + 0.5) / h * 2) * tan,
                     -np.ones(xs.shape)], axis=-1)
    normals = -rays / np.linalg.norm(rays, axis=-1, keepdims=True)
    np.testing.assert_allclose(after[ys, xs], (normals / 2 + 0.5) * 255, atol=3)
    assert np.abs(_scene_region(after).astype(int) - _scene_region(before)).mean() > 20


def test_composite_slider_is_live(fresh):
    if "composite.ambient" not in fresh.rects:
        fresh.click("header:composite")  # the section starts collapsed
    before = _scene_region(fresh.image()).mean()
    fresh.drag_slider("composite.ambient", 0.4, 0.02)
    # [0, 4], dragged to 2 % of the frame (the grab's half width keeps it off 0).
    assert fresh.session.params("composite").ambient < 0.3
    assert _scene_region(fresh.image()).mean() < before - 30  # less ambient light: darker
    fresh.click("header:composite")  # collapse it again


def test_hotkeys_cycle_views_and_effects(fresh):
    s = fresh.session
    fresh.key("V")
    assert s.view == s.view_names[1]
    fresh.key("V", shift=True)
    assert s.view == s.view_names[0]
    names = s.effect_names
    start = s.effect
    fresh.key("E")
    assert s.effect == names[(names.index(start) + 1) % len(names)]


def test_orbit_drag_and_zoom_outside_the_panel(fresh):
    s = fresh.session
    yaw, distance = s.orbit.yaw, s.orbit.distance
    fresh.move(500, 360)
    fresh.press()
    fresh.drag_to(540, 360)
    fresh.release()
    assert s.orbit.yaw == pytest.approx(yaw - math.radians(0.3) * 40)  # drag right: eye left
    assert s.orbit.distance == pytest.approx(distance)
    fresh.scroll(2)
    assert s.orbit.distance == pytest.approx(distance * 0.85**2)


def test_pan_drags_and_keyboard_navigation(fresh):
    s = fresh.session
    orbit = s.orbit
    target, yaw, distance = orbit.target.copy(), orbit.yaw, orbit.distance
    right, _ = orbit.basis()
    scale = orbit.world_per_pixel(SIZE[1])
    fresh.move(500, 400)
    fresh.press("right")  # right drag pans: the scene follows the cursor
    fresh.drag_to(530, 400)
    fresh.release("right")
    np.testing.assert_allclose(orbit.target, target - right * 30 * scale, atol=1e-9)
    assert orbit.yaw == yaw and orbit.distance == distance
    fresh.hold("RIGHT", 6)  # arrows orbit at 90 degrees a second: the eye moves right
    assert orbit.yaw == pytest.approx(yaw + math.radians(90) * 6 * FRAME_TIME)
    target = orbit.target.copy()
    fresh.hold("UP", 3, shift=True)  # Shift+arrows pan half a viewport a second
    _, up = orbit.basis()
    np.testing.assert_allclose(orbit.target, target + up * 0.5 * SIZE[1] * 3 * FRAME_TIME * scale,
                               atol=1e-9)
    fresh.hold("MINUS", 6)  # zoom out: the distance grows by 1/0.35 a second
    assert orbit.distance == pytest.approx(distance / 0.35 ** (6 * FRAME_TIME))


def test_frame_key_fits_the_scene_from_the_current_direction(fresh):
    s = fresh.session
    s.orbit.rotate(0.4, 0.2)
    direction = s.orbit.direction.copy()
    s.orbit.zoom(5.0)
    s.orbit.pan(0.3, -0.2)
    fresh.key("F")
    fitted = Camera.fit(s.model.sample_points(), VIEWPORT[0] / VIEWPORT[1], fov=s.orbit.fov,
                        direction=tuple(direction), up=tuple(s.orbit.up))
    np.testing.assert_allclose(s.orbit.eye, fitted.eye, atol=1e-9)
    np.testing.assert_allclose(s.orbit.target, fitted.target, atol=1e-9)
    np.testing.assert_allclose(s.orbit.direction, direction, atol=1e-9)


def test_the_view_is_the_window_beside_the_panel(fresh):
    s = fresh.session
    assert fresh.load(SCENES / "sphere_outside.toml")  # the camera looks at the sphere's centre
    fresh.app.exports = ("depth",)
    fresh.frame(2)
    panel = np.round(np.array(fresh.app.panel_colour) * 255)

    def check(viewport):
        x0, y0, w, h = s.viewport()
        assert (x0, y0, w, h) == viewport
        depth = fresh.read("depth")
        assert depth.shape == (h, w)  # the frame is rendered at the viewport's size
        # The scene's centre projects to the viewport's centre: the sphere is centred there,
        # in the frame and in the window.
        rows, cols = np.nonzero(depth > 0)
        assert cols.mean() == pytest.approx((w - 1) / 2, abs=0.5)
        assert rows.mean() == pytest.approx((h - 1) / 2, abs=0.5)
        image = fresh.image().astype(int)
        lit = np.abs(image[:, x0:] - image[0, -1]).sum(axis=-1) > 30  # not the top right
        _, cols = np.nonzero(lit)  # columns from the viewport's left edge (symmetric in x)
        assert cols.mean() == pytest.approx((w - 1) / 2, abs=1.0)
        return np.all(np.abs(image[:, :PANEL_WIDTH] - panel) <= 1, axis=-1)

    under_panel = check((PANEL_WIDTH, 0, *VIEWPORT))
    # Under the panel is panel: its (opaque) background wherever no widget is drawn (the
    # window padding left of the widgets, say); no scene.
    assert under_panel.mean() > 0.5 and under_panel[SIZE[1] // 2, 2]
    fresh.key("H")  # hidden: the view takes the whole window
    assert not check((0, 0, *SIZE)).any()
    fresh.key("H")
    assert s.show_ui and check((PANEL_WIDTH, 0, *VIEWPORT)).mean() > 0.5


def test_vsync_switch_reaches_the_window(fresh):
    s = fresh.session
    fresh.frame()
    assert fresh.wnd.vsync is s.vsync
    fresh.key("Y")
    assert fresh.wnd.vsync is s.vsync
    fresh.click("vsync", 0.02)
    assert fresh.wnd.vsync is s.vsync


def test_drag_over_the_panel_does_not_move_the_camera(fresh):
    s = fresh.session
    eye = s.orbit.eye.copy()
    fresh.move(*fresh.point("frame", 0.5))
    fresh.press()
    fresh.drag_to(300, 200)
    fresh.release()
    np.testing.assert_allclose(s.orbit.eye, eye)


def test_broken_scene_from_the_panel_keeps_the_scene(fresh, tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text('model = "no/such/model.glb"\n')
    s = fresh.session
    before = s.scene
    fresh.click("scene_path")
    fresh.key("A", ctrl=True)  # select all, then type the new path
    for char in str(broken):
        fresh.wnd.unicode_char_entered_func(char)
    fresh.frame()
    assert fresh.app.panel.scene_path == str(broken)
    fresh.click("load")
    assert s.scene is before
    assert str(broken) in s.error and "not found" in s.error
    # The error is drawn in the panel's error colour (1.0, 0.45, 0.4), between the Load button
    # and the dismiss button.
    top, bottom = int(fresh.rects["load"][3]), int(fresh.rects["dismiss"][1])
    assert _error_pixels(fresh.image()[top:bottom, :330]) > 50
    fresh.click("dismiss")
    assert s.error is None
    assert _error_pixels(fresh.image()[top:bottom, :330]) == 0
    fresh.click("reload")
    assert s.error is None and s.scene.source == before.source  # the one shown, not the broken


def _error_pixels(image: np.ndarray) -> int:
    rgb = image.reshape(-1, 3).astype(int)
    return int(np.sum((rgb[:, 0] > 200) & (rgb[:, 1] < 140) & (rgb[:, 2] < 130)))


def test_screenshot_button_writes_a_scene_file_that_renders_the_same(fresh, offscreen, gl):
    s = fresh.session
    s.orbit.rotate(0.3, 0.2)  # a view of its own
    fresh.click("screenshot")  # the frame after the click is the shot
    png = sorted(s.options.shot_dir.glob("*.png"))[-1]
    shot = np.asarray(Image.open(png).convert("RGB"))
    assert shot.shape == (VIEWPORT[1], VIEWPORT[0], 3)  # the viewport, without the panel
    scene = SceneFile.load(png.with_suffix(".toml"), default_config())
    settings = scene.config.settings
    assert scene.size == VIEWPORT and settings.view == s.view and settings.effect == s.effect
    stage = offscreen.stage(scene)
    again = offscreen.render(stage).image
    # Same renderer, camera, size and parameters: the same image, and no panel in either.
    assert np.abs(again.astype(int) - shot).max() <= 1


def test_resize_to_nothing_and_back(fresh):
    frames = fresh.app.frames
    fresh.resize(0, 0)
    fresh.frame(3)
    assert fresh.app.frames == frames  # minimised: nothing rendered, no crash
    fresh.resize(400, 300)
    fresh.frame(2)
    assert fresh.image().shape == (300, 400, 3)
    for i in range(50):  # a burst of resizes, one frame each
        fresh.resize(200 + 7 * i, 150 + 5 * i)
        fresh.frame()
    assert fresh.image().shape == (150 + 5 * 49, 200 + 7 * 49, 3)
    fresh.resize(*SIZE)
    fresh.frame(2)
    assert imgui.get_io().display_size.x == SIZE[0]


def test_switching_effects_and_views_every_frame(fresh):
    s = fresh.session
    fresh.app.exports = ("ao",)
    views = s.view_names
    for i in range(2 * len(views)):
        s.set_view(views[i % len(views)])
        s.set_effect(s.effect_names[i % len(s.effect_names)])
        fresh.frame()
        assert fresh.read("ao").shape == (VIEWPORT[1], VIEWPORT[0])


def _use_effect_with(demo, attribute: str):
    """Select the first AO effect with a `blur` parameter or with presets; skip if none."""
    from kurv.effects import registry

    def has(name):
        cls = registry()[name]
        if attribute in ("blur", "accumulate"):  # every AO effect has them; "none" has
            # nothing to blur or accumulate
            return name != "none" and any(s.name == attribute for s in specs(cls.Params))
        return bool(getattr(cls, attribute))

    names = [n for n in ao_effect_names() if has(n)]
    if not names:
        pytest.skip(f"no AO effect with {attribute} on this branch")
    demo.session.set_effect(names[0])
    demo.frame(2)
    return demo.session


def test_effect_selector_runs_each_ao_effect(fresh):
    s = fresh.session
    if not ao_effect_names():
        pytest.skip("no AO effect on this branch")
    assert fresh.load(SCENES / "box_corner.toml"), s.error  # each AO effect darkens its corner
    fresh.app.exports = ("ao",)
    for name in ao_effect_names()[1:]:  # after "none"
        fresh.choose("effect", name)
        assert s.effect == name
        live = s.renderer.last_graph.compile().live
        assert any(p.owner == name for p in live) and live[-1].name == "ui"
        assert fresh.read("ao").max() > 0.1
    fresh.choose("effect", "none")
    assert s.effect == "none" and not fresh.read("ao").any()


def test_blur_checkbox_and_hotkey(fresh):
    s = _use_effect_with(fresh, "blur")
    blur = s.active_params.blur
    fresh.click("blur", 0.02)
    assert s.active_params.blur is (not blur)
    fresh.key("B")
    assert s.active_params.blur is blur
    s.set_params(s.effect, blur=False)
    fresh.frame()
    assert s.renderer.last_graph.buffers["ao"] == "ao_raw"  # no blur: ao is ao_raw
    s.set_params(s.effect, blur=True)
    fresh.frame()
    assert s.renderer.last_graph.buffers["ao"] == "ao"
    assert {"blur_h", "blur_v"} <= {p.name for p in s.renderer.last_graph.passes}


def test_accumulation_checkbox_hotkey_and_history_reset(fresh):
    s = _use_effect_with(fresh, "accumulate")
    assert s.active_params.accumulate is False
    fresh.click("accumulate", 0.02)
    assert s.active_params.accumulate is True
    fresh.frame(3)
    live = [p.name for p in s.renderer.last_graph.compile().live]
    assert "temporal" in live
    history = s.renderer.history
    assert history.valid(f"{s.effect}_history") and history.allocated_bytes > 0
    frames = s.renderer.frame_index
    assert frames >= 3 and f"frame {frames} " in s.history_status
    resets = history.resets
    fresh.click("reset_history", 0.02)  # the button: a cut, the counter starts again
    assert history.resets == resets + 1 and s.renderer.frame_index < frames
    assert s.status == "history reset"
    fresh.frame()
    fresh.key("C")
    assert history.resets == resets + 2
    fresh.key("T")
    assert s.active_params.accumulate is False
    fresh.frame()
    assert "temporal" not in [p.name for p in s.renderer.last_graph.passes]


def test_presets_apply_their_values(fresh):
    s = _use_effect_with(fresh, "presets")
    for name, values in s.active_effect.presets.items():
        fresh.choose("preset", name)
        assert {k: getattr(s.active_params, k) for k in values} == values


# -- the curvature AO parameters, live ------------------------------------------------------------


def _quadric_ao(x: float, surface: str = "parabola") -> float:
    """Curvature AO of the inside of a unit sphere (k = 1) at radius x: sin²h with the horizon
    of the parabola, c*(x) = (sqrt(1 + x^2) - 1) / x, or of the circle, min(x / 2, 1)
    (docs/curvature-ao.md)."""
    if surface == "circle":
        return min(x / 2, 1.0) ** 2
    return ((math.sqrt(1 + x * x) - 1) / x) ** 2


def _central(ao: np.ndarray) -> np.ndarray:
    """The middle half of the frame in each direction: inside the sphere at the radii these tests
    drag to (at most about 0.16 of the frame's height of reach), every area sample stays on the
    screen there, so the closed form holds (near the edges curvature AO's `offscreen` policy
    decides, tests/test_area_horizon.py)."""
    h, w = ao.shape
    return ao[h // 4:h - h // 4, w // 4:w - w // 4]


def _expected_ao(session) -> float:
    p = session.shown_params("curvature_ao")  # an unset radius as the one it runs with
    # the shader uses radius x scale x k
    return _quadric_ao(p.radius * p.curvature_scale, p.surface_model())


@needs_curvature_ao
@pytest.mark.parametrize("name, end", [("radius", 0.75), ("curvature_scale", 0.65)])
def test_curvature_ao_slider_changes_the_next_ao(fresh, name, end):
    s = fresh.session
    fresh.choose("effect", "curvature_ao")
    assert s.effect == "curvature_ao"
    fresh.app.exports = ("ao",)
    fresh.frame()
    before_value = getattr(s.shown_params("curvature_ao"), name)
    before = np.median(_central(fresh.read("ao")))
    assert before == pytest.approx(_expected_ao(s), rel=0.05, abs=2e-3)
    fresh.drag_slider(f"curvature_ao.{name}", 0.1, end)  # both sliders are logarithmic
    value = getattr(s.shown_params("curvature_ao"), name)
    assert value > before_value
    # The frame after the drag already shows the closed form for the new value: more radius
    # or more curvature, more occlusion.
    after = np.median(_central(fresh.read("ao")))
    assert after == pytest.approx(_expected_ao(s), rel=0.05, abs=2e-3)
    assert after > before + 0.01


@needs_curvature_ao
def test_effect_selector_switches_the_ao(fresh):
    s = fresh.session
    fresh.app.exports = ("ao",)
    fresh.choose("effect", "none")
    assert s.effect == "none" and not fresh.read("ao").any()
    fresh.choose("effect", "curvature_ao")
    assert s.effect == "curvature_ao"
    assert np.median(fresh.read("ao")) == pytest.approx(_expected_ao(s), rel=0.05, abs=2e-3)


@needs_curvature_ao
def test_a_shader_variant_parameter_selects_a_cached_variant(fresh):
    s = fresh.session
    assert fresh.load(SCENES / "cylinder_inside.toml"), s.error  # k = (1, 0): not umbilic
    fresh.choose("effect", "curvature_ao")
    fresh.choose("curvature_ao.scale", "pixel")  # the estimator that reads `mode`
    fresh.app.exports = ("ao",)
    fresh.frame()
    exact = fresh.read("ao")
    fresh.choose("curvature_ao.mode", "paper")  # define="MODE": another program, not a rebuild
    assert s.params("curvature_ao").mode == "paper"
    paper = fresh.read("ao")
    cached = s.renderer.rc.shaders.cached
    fresh.choose("curvature_ao.mode", "exact")
    fresh.choose("curvature_ao.mode", "paper")
    assert s.renderer.rc.shaders.cached == cached  # both variants came from the cache
    np.testing.assert_array_equal(fresh.read("ao"), paper)
    # Away from umbilic points the paper's isotropic Eq. 8 differs from the exact integral.
    assert np.abs(np.median(paper) - np.median(exact)) > 1e-3

