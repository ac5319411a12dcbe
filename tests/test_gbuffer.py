"""G-buffer values on the analytic scenes, against closed forms, and its optional outputs."""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.effects.curvature import CURVATURE
from kurv.effects.gbuffer import ALBEDO, DEPTH, NORMAL, NORMAL_DEPTH, ZBUFFER
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import parse_override


def test_plane_depth_is_its_distance(render):
    result = render("plane.toml", exports=("depth", "normal"))
    depth, normal = result.arrays["depth"], result.arrays["normal"]
    assert depth.shape == (240, 320) and depth.dtype == np.float32
    np.testing.assert_allclose(depth, 2.0, rtol=1e-3)
    np.testing.assert_allclose(normal, np.broadcast_to([0, 0, 1], normal.shape), atol=2e-3)


def test_plane_depth_follows_the_camera(render):
    camera = Camera(eye=(0.3, -0.2, 3.5), target=(0.3, -0.2, 0.0), near=0.1, far=10.0)
    result = render(SceneFile.load(SCENES / "plane.toml", default_config()), exports=("depth",),
                    camera=camera)
    np.testing.assert_allclose(result.arrays["depth"], 3.5, rtol=1e-3)


def _sphere_pixels(result, eye_distance):
    """Analytic view-space points and normals of a unit sphere at the origin, per pixel."""
    depth = result.arrays["depth"]
    h, w = depth.shape
    cam = result.camera
    tan = np.tan(np.radians(cam.fov) / 2)
    ys, xs = np.mgrid[0:h, 0:w]
    ndc_x = (xs + 0.5) / w * 2 - 1
    ndc_y = 1 - (ys + 0.5) / h * 2  # row 0 is the top
    rays = np.stack([ndc_x * tan * w / h, ndc_y * tan, -np.ones_like(ndc_x)], axis=-1)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    centre = np.array([0.0, 0.0, -eye_distance])  # the sphere's centre in view space
    return rays, centre


def test_sphere_normals_match_the_analytic_normals(render):
    result = render("sphere_outside.toml", exports=("depth", "normal"))
    rays, centre = _sphere_pixels(result, 4.0)
    b = rays @ centre
    disc = b**2 - (centre @ centre - 1.0)
    inside = disc > 0.02  # away from the silhouette
    t = b - np.sqrt(np.where(inside, disc, 0))
    points = rays * t[..., None]
    expected = points - centre
    normal = result.arrays["normal"][inside]
    cos = np.sum(normal * expected[inside], axis=-1) / np.linalg.norm(normal, axis=-1)
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert inside.sum() > 5000
    assert angle.max() < 1.0
    np.testing.assert_allclose(result.arrays["depth"][inside], -points[inside][:, 2], rtol=1e-3)
    assert np.all(result.arrays["depth"][disc < -0.02] == 0)  # background is 0


def test_inside_of_sphere_faces_the_camera(render):
    result = render("sphere_inside.toml", exports=("depth", "normal"))
    rays, _ = _sphere_pixels(result, 0.0)
    normal = result.arrays["normal"]
    # From the centre every normal points straight back along the view ray.
    cos = -np.sum(normal * rays, axis=-1) / np.linalg.norm(normal, axis=-1)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() < 1.0
    np.testing.assert_allclose(result.arrays["depth"], -rays[..., 2], rtol=1e-3)


def test_no_effect_means_no_occlusion(render):
    result = render("box_corner.toml", exports=("ao", "ao_raw"), effect="none")
    assert not result.arrays["ao"].any() and not result.arrays["ao_raw"].any()


def test_composite_parameters_change_the_image(render):
    dim = render("sphere_outside.toml", overrides=[parse_override("composite.ambient=0.1")])
    bright = render("sphere_outside.toml", overrides=[parse_override("composite.ambient=1.0")])
    centre = (slice(100, 140), slice(140, 180))
    assert bright.image[centre].mean() > dim.image[centre].mean() + 40


def test_changing_scene_and_size_between_frames_leaves_no_gl_error(render):
    # Regression: releasing the bound framebuffer made moderngl re-bind a deleted name.
    for scene, size in (("sphere_outside.toml", None), ("plane.toml", (160, 120)),
                        ("plane.toml", (160, 120)), ("sphere_outside.toml", None)):
        result = render(scene, exports=("depth",), size=size)
        assert result.arrays["depth"].max() > 0


def _gbuffer_frame(offscreen, effect, *settings, view="composite"):
    """The live passes of a frame (by name) with this AO effect and these --set values."""
    stage = offscreen.stage(SceneFile.load(SCENES / "plane.toml", default_config()),
                            effect=effect, size=(64, 48), view=view,
                            overrides=[parse_override(s) for s in settings])
    config = stage.config
    graph = offscreen.renderer.declare(None, (64, 48), stage.camera, config)
    return {p.name: p for p in graph.compile().live}


@pytest.mark.parametrize(("effect", "settings", "view", "targets"), [
    # The lit image reads the albedo target only (its alpha holds the key light and coverage).
    ("none", (), "composite", {"albedo": ALBEDO}),
    # The curvature estimators: one RGBA32F normal with the depth in w, no second depth.
    ("curvature_ao", ("curvature_ao.pipeline=fused",), "composite",
     {"normal": NORMAL_DEPTH, "albedo": ALBEDO}),
    ("curvature_ao", ("curvature_ao.pipeline=two_pass",), "composite",
     {"normal": NORMAL_DEPTH, "albedo": ALBEDO}),
    ("curvature_ao", ("curvature_ao.blur=true",), "composite",
     {"normal": NORMAL_DEPTH, "albedo": ALBEDO}),  # the blur reads the normal's w
    # SSAO, HBAO and GTAO: full-float depth, half-float normal.
    ("ssao", (), "composite", {"normal": NORMAL, "depth": DEPTH, "albedo": ALBEDO}),
    ("gtao", ("gtao.normals=depth",), "composite", {"depth": DEPTH, "albedo": ALBEDO}),
    ("none", (), "ao", {"depth": DEPTH}),  # the AO view masks the background with the depth
    ("none", (), "normal", {"normal": NORMAL}),
])
def test_the_gbuffer_pass_writes_only_what_the_frame_reads(offscreen, gl, effect, settings, view,
                                                          targets):
    gbuffer = _gbuffer_frame(offscreen, effect, *settings, view=view)["gbuffer"]
    assert gbuffer.writes == {**targets, "zbuffer": ZBUFFER}


def test_the_frame_without_ao_is_the_gbuffer_and_the_composite(offscreen, gl):
    passes = _gbuffer_frame(offscreen, "none")
    assert list(passes) == ["gbuffer", "composite"]  # the cleared AO is not read
    assert set(passes["composite"].reads.values()) == {"albedo"}
    passes = _gbuffer_frame(offscreen, "none", view="ao")  # the AO view still shows it
    assert "no_ao" in passes


def test_the_depth_in_the_normal_target_is_read_back_as_depth(render):
    result = render("plane.toml", exports=("depth", "normal"), effect="curvature_ao")
    np.testing.assert_allclose(result.arrays["depth"], 2.0, rtol=1e-3)
    assert result.arrays["normal"].shape == (240, 320, 3)


def test_an_ao_effect_can_have_the_gbuffer_pass_write_curvature(offscreen, gl):
    passes = _gbuffer_frame(offscreen, "curvature_ao", "curvature_ao.pipeline=gbuffer")
    # Extra colour targets follow the asked ones (fragment output locations from the pass).
    assert list(passes["gbuffer"].writes) == ["albedo", "curvature", "zbuffer"]
    assert passes["gbuffer"].writes["curvature"] == CURVATURE
    assert "curvature" not in passes  # the screen-space estimator does not run
    assert passes["curvature_ao"].reads == {"u_curvature": "curvature"}


def test_extras_read_back_the_same_whatever_else_the_pass_writes(render):
    # The pass gives each extra the output location after the targets before it: one extra
    # alone and three together (curvature, the glTF surface, motion) must land in their own
    # targets, so every buffer reads back the same in both frames.
    gbuffer = [parse_override("curvature_ao.pipeline=gbuffer")]

    def frame(effect, view, exports, overrides=()):
        return render("damaged_helmet.toml", exports=exports, effect=effect, view=view,
                      size=(96, 72), overrides=list(overrides))

    curvature_alone = frame("curvature_ao", "normal", ("curvature",), gbuffer)
    three = frame("curvature_ao", "baked", ("curvature", "motion", "depth"), gbuffer)
    surface_motion = frame("none", "baked", ("motion",))
    surface_alone = frame("none", "baked", ())
    np.testing.assert_array_equal(three.arrays["curvature"], curvature_alone.arrays["curvature"])
    np.testing.assert_array_equal(three.image, surface_alone.image)
    np.testing.assert_array_equal(surface_motion.image, surface_alone.image)
    np.testing.assert_array_equal(three.arrays["motion"], surface_motion.arrays["motion"])
    covered = three.arrays["depth"] > 0
    assert covered.mean() > 0.2
    motion = three.arrays["motion"]
    assert np.abs(motion[..., :2]).max() < 1e-3  # the camera held still: no motion in pixels,
    # and the previous depth is this frame's
    np.testing.assert_allclose(motion[covered, 2], three.arrays["depth"][covered], rtol=1e-5)
    curvature = three.arrays["curvature"][covered]
    assert np.isfinite(curvature).all() and np.abs(curvature).max() > 0  # a real estimate
    baked = three.image[covered].astype(float)
    assert baked.std() > 5  # the helmet's baked occlusion varies: a real surface target


def test_the_gbuffer_value_names_its_targets_and_refuses_one_not_written():
    from kurv.effects.gbuffer import MOTION_EXTRA, SURFACE_EXTRA, GBuffer, MissingTargetError

    packed = GBuffer("zbuffer", depth_target="normal", normal_target="normal",
                     extras={"motion": "motion"})
    assert (packed.depth, packed.normal, packed.depth_channel) == ("normal", "normal", "w")
    assert packed.has(MOTION_EXTRA) and not packed.has(SURFACE_EXTRA)
    assert packed.extra(MOTION_EXTRA) == "motion"
    with pytest.raises(TypeError):
        packed.extras["surface"] = "surface"  # type: ignore[index]
    assert packed.by_name() == {"zbuffer": "zbuffer", "depth": "normal", "normal": "normal",
                                "motion": "motion"}
    split = GBuffer("zbuffer", depth_target="depth", normal_target="normal")
    assert split.depth_channel == "r"
    with pytest.raises(MissingTargetError, match="no 'albedo'.*gbuffer_inputs"):
        split.albedo  # noqa: B018
    with pytest.raises(MissingTargetError, match="no 'surface'"):
        split.extra(SURFACE_EXTRA)
    with pytest.raises(MissingTargetError, match="no 'depth'"):
        GBuffer("zbuffer").depth_channel  # noqa: B018


def test_effects_take_their_params_from_the_type_argument():
    from dataclasses import dataclass

    from kurv.effects.base import AOEffect, AOParams
    from kurv.effects.blur import Blur, BlurParams
    from kurv.effects.gbuffer import GBufferPass
    from kurv.effects.hbao import HBAO, HBAOParams
    from kurv.engine.render.effect import NoParams

    assert (HBAO.Params, Blur.Params, AOEffect.Params, GBufferPass.Params) == (
        HBAOParams, BlurParams, AOParams, NoParams)

    @dataclass(frozen=True)
    class Mine(AOParams):
        pass

    with pytest.raises(TypeError, match="type argument"):
        type("Twice", (AOEffect,), {"Params": Mine})
