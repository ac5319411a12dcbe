"""The AO radius: one frame-level setting for every AO effect, "auto" scaling with the scene,
world units otherwise, an effect's own radius winning when set, and every report stating it."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from paths import SCENES

from kurv.effects import ao_effect_names, pipeline
from kurv.effects.frame_settings import AUTO_RADIUS, TINY_RADIUS, ao_radius
from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.errors import KurvError
from kurv.engine.params import Override
from kurv.engine.scene.analytic import box_corner
from kurv.tools.api import Session
from kurv.tools.cli import main

AO_EFFECTS = [e for e in ao_effect_names() if e != "none"]
SCALES = (0.001, 1.0, 1000.0)


def _corner_with_ball(path, scale):
    """The box corner (side 4) with a ball of radius 0.6 resting in it, scaled by `scale`:
    creases, a contact and open faces, so every AO effect finds something to occlude."""
    ball = trimesh.creation.icosphere(subdivisions=3, radius=0.6)
    ball.apply_translation([1.2, 0.6, 1.2])
    scene = trimesh.Scene()
    for i, mesh in enumerate([*box_corner(), ball]):
        mesh = mesh.copy()
        mesh.apply_scale(scale)
        scene.add_geometry(mesh, geom_name=f"part{i}")
    path.write_bytes(scene.export(file_type="glb", include_normals=True))
    return path


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_auto_radius_gives_the_same_ao_at_any_scale(tmp_path, gl, effect):
    # The model file gets a fitted camera, which scales with it, and radius "auto" a fraction
    # of its bounding radius: the image of occlusion A must not depend on the model's units.
    arrays = []
    with Session(ctx=gl, report=lambda line: None) as session:
        session.set(effect=effect, size=(96, 72))
        for scale in SCALES:
            session.open(_corner_with_ball(tmp_path / f"corner_{scale:g}.glb", scale))
            assert session.radius == pytest.approx(AUTO_RADIUS * session.stage.model.radius)
            arrays.append(session.render("ao"))
    # There is occlusion to compare (SSAO's and HBAO's default blur spreads the thin creases of
    # a 96x72 image: their maxima are 0.014 to 0.023 here, 0.06 to 0.09 raw).
    assert arrays[1].max() > 0.01
    for scaled in (arrays[0], arrays[2]):
        assert np.abs(scaled - arrays[1]).max() < 1e-3


def test_an_effects_radius_in_a_scene_file_still_means_world_units(tmp_path, gl):
    # The inside of a unit sphere seen from its centre (tests/test_curvature_scenes.py checks
    # its closed form): the 0.5 of [params.curvature_ao] is 0.5 world units, whatever the
    # frame's radius says, and gives the image the frame's radius 0.5 gives.
    scene = tmp_path / "inside.toml"
    scene.write_text(f'model = "{SCENES / "assets/analytic/sphere_inside.glb"}"\n'
                     'effect = "curvature_ao"\nsize = [64, 48]\nradius = 0.9\n'
                     '[camera]\neye = [0, 0, 0]\ntarget = [0, 0, -1]\nfov = 60\n'
                     '[params.curvature_ao]\nradius = 0.5\n')
    with Session(ctx=gl) as session:
        session.open(scene)
        assert session.radius == 0.5
        own = session.render("ao")
        session.set(params={"curvature_ao": {"radius": None}}, radius=0.5)  # unset: the frame's
        assert session.radius == 0.5
        np.testing.assert_array_equal(session.render("ao"), own)
        session.set(radius=0.9)
        assert session.radius == 0.9 and session.render("ao").mean() > own.mean()


def test_the_effects_own_radius_wins_over_the_frames():
    config = FrameConfig.defaults(pipeline()).with_layer(
        [Override(SETTINGS, "radius", 0.1), Override("ssao", "radius", 0.3)])
    assert ao_radius(config, 7.0, "ssao") == 0.3
    assert ao_radius(config, 7.0, "hbao") == 0.1
    auto = config.with_layer([Override(SETTINGS, "radius", "auto")])
    assert ao_radius(auto, 7.0, "hbao") == pytest.approx(AUTO_RADIUS * 7.0)
    assert ao_radius(auto, 7.0, "ssao") == 0.3


@pytest.mark.parametrize("value", [1e6, 1e-9, "auto", 42])
def test_any_positive_finite_radius_is_accepted(value):
    config = FrameConfig.defaults(pipeline()).with_layer([Override(SETTINGS, "radius", value)])
    assert config.settings.radius == value
    assert FrameConfig.defaults(pipeline()).with_layer([Override("hbao", "radius", 5e4)]).of(
        "hbao").radius == 5e4


def test_a_tiny_radius_renders_with_a_warning(tmp_path, capsys, gl_context):
    png = tmp_path / "tiny.png"
    radius = float(TINY_RADIUS * 0.1 * np.sqrt(3))  # a tenth of the threshold, unit sphere
    status = main(["render", str(SCENES / "sphere_outside.toml"), "--effect", "hbao",
                   "--radius", repr(radius), "--size", "32x24", "-o", str(png)])
    out, err = capsys.readouterr()
    assert status == 0 and png.exists()
    assert err.count("\n") == 1 and "warning" in err and "smaller than a pixel" in err
    assert f"radius {radius:.4g} world units" in out


@pytest.mark.parametrize("args, message", [
    (["--radius", "0"], "--radius: 0 is out of range (0, inf] world units"),
    (["--radius", "-2"], "--radius: -2 is out of range (0, inf] world units"),
    (["--radius", "inf"], "--radius: inf is not a finite number"),
    (["--radius", "big"], "--radius: 'big' is not auto or a number in (0, inf] world units"),
    (["--set", "ssao.radius=-1"], "--set: ssao.radius: -1 is out of range (0, inf] world units"),
    (["--set", "ssao.samples=8"], "--set: ssao.samples is a parameter of ssao, which is not "
     "running (the effect is curvature_ao); make ssao the effect to use it"),
    (["--effect", "hbao", "--set", "curvature_ao.radius=0.1"], "--set: curvature_ao.radius is a "
     "parameter of curvature_ao, which is not running (the effect is hbao)"),
])
def test_bad_radius_and_parameters_of_effects_not_running_fail_in_one_line(
        tmp_path, capsys, gl_context, args, message):
    png = tmp_path / "out.png"
    scene = tmp_path / "scene.toml"  # the default scene without its [params] tables
    scene.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\n'
                     'effect = "curvature_ao"\n')
    assert main(["render", str(scene), "--size", "32x24", "-o", str(png), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kurv: {message}") and err.count("\n") == 1
    assert not png.exists()


def test_a_parameter_of_an_effect_the_scene_has_a_table_for_is_a_note(tmp_path, capsys,
                                                                      gl_context):
    scene = tmp_path / "scene.toml"
    scene.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\neffect = "hbao"\n'
                     '[params.ssao]\nsamples = 8\n')
    png = tmp_path / "out.png"
    assert main(["render", str(scene), "--size", "32x24", "-o", str(png),
                 "--set", "ssao.samples=32"]) == 0
    err = capsys.readouterr().err
    assert err == ("kurv: note: --set: ssao.samples: ssao is not running (the effect is hbao); "
                   "the value stays with the scene's [params.ssao]\n")
    assert png.exists()


def test_every_report_states_the_radius_in_world_units(tmp_path, capsys, gl_context,
                                                      monkeypatch):
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    corner = SCENES / "box_corner.toml"  # bounding radius 2 sqrt(3): auto 0.05 x that
    auto = AUTO_RADIUS * 2 * np.sqrt(3)
    assert main(["render", str(corner), "--effect", "ssao", "--size", "32x24",
                 "-o", str(tmp_path / "a.png")]) == 0
    out = capsys.readouterr().out
    assert f"(ssao, radius {auto:.4g} world units (auto: 0.05 x bounding radius 3.464))" in out
    scores = tmp_path / "scores.json"
    assert main(["compare", str(corner), "--effects", "ssao", "--size", "32x24", "--spp", "4",
                 "--workers", "1", "--json", str(scores)]) == 0
    assert json.loads(scores.read_text())["radius"] == pytest.approx(auto)
    # kurv profile's JSON states each effect's radius (tests/test_profile_cli.py).


def test_the_reference_uses_the_resolved_radius(tmp_path, gl, monkeypatch):
    # The reference traced for --aov reference is the one compare scores against at the
    # effect's radius: the same rays of the same length.
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    with Session(ctx=gl) as session:
        session.open(SCENES / "box_corner.toml").set(effect="hbao", size=(32, 24))
        shot = session.shot("reference", spp=4)
        result = session.compare(["hbao"], spp=4, workers=1)
        assert result.reference.settings.radius == session.radius == shot.radius
        np.testing.assert_array_equal(result.reference.ao, shot.arrays["reference"])


def test_the_api_checks_parameters_of_effects_not_running(gl):
    with Session(ctx=gl) as session:
        session.open(SCENES / "plane.toml").set(effect="hbao", params={"ssao": {"samples": 8}})
        with pytest.raises(KurvError) as err:
            session.render()
        assert err.value.message.startswith("ssao.samples is a parameter of ssao, which is not "
                                            "running (the effect is hbao)")
        session.set(effect="ssao")
        assert session.render("ao").shape == (240, 320)


def test_auto_stays_put_while_an_animation_plays(gl):
    # CesiumMan walks: his bounding box changes frame by frame, the radius "auto" does not.
    with Session(ctx=gl) as session:
        session.open(SCENES / "cesium_man.toml").set(size=(48, 36), radius="auto")
        model = session.stage.model
        radii, boxes = [], []
        for shot in session.animation_shots(4, fps=2.0):
            radii.append(shot.radius)
            boxes.append(model.radius)
        assert max(boxes) - min(boxes) > 1e-3 * max(boxes)  # the pose moves the bounds
        assert radii == [pytest.approx(AUTO_RADIUS * model.rest_radius)] * 4
