"""An effect chosen with presets, ``curvature_ao[high]``, wherever an effect is chosen: a scene
file's ``effect``, ``kurv render --effect`` and `kurv.open` / `Session.set` (one parser,
engine/config.py `FrameConfig.effect_choice`), and a variant of ``kurv compare/profile
--effects`` (tools/variants.py), both expanding presets by `preset_overrides`. The preset's
values come before the file's ``[params]`` tables, ``--set`` and ``params``, which still win; a
bad preset is one line."""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES
from refusal import refused

import kurv
from kurv.effects import default_config, registry
from kurv.effects.curvature_ao import CurvatureAO
from kurv.effects.hbao import HBAO
from kurv.engine.config import SETTINGS
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.cli import main
from kurv.tools.variants import parse_variants

SPHERE = SCENES / "assets" / "analytic" / "sphere_inside.glb"


def test_an_effect_choice_is_the_effect_then_its_presets_values():
    config = default_config()
    assert config.effect_choice("ssao") == [Override(SETTINGS, "effect", "ssao")]
    assert config.effect_choice("hbao[4x4]") == [
        Override(SETTINGS, "effect", "hbao"), *Override.each("hbao", HBAO.presets["4x4"])]
    # two presets in order: the later one's values win where both set one
    layered = config.with_layer(config.effect_choice("curvature_ao[radius, high]"))
    p = layered.of("curvature_ao")
    assert (layered.settings.effect, p.scale, p.azimuths, p.distances) == (
        "curvature_ao", "radius", 3, 3)
    assert CurvatureAO.presets["high"] == {"azimuths": 3, "distances": 3}


@pytest.mark.parametrize("text, message", [
    ("curvature_ao[bogus]", "'bogus' is not a preset of curvature_ao (presets: radius, multi,"),
    ("ssao[high]", "'high' is not a preset of ssao (it has no presets)"),
])
def test_a_bad_preset_is_named_with_the_effects_presets(text, message):
    with pytest.raises(ParamError) as err:
        default_config().effect_choice(text)
    assert err.value.message.startswith(message)


# Every declared preset of every AO effect, and two in a row (the later wins where both set one).
CHOICES = [f"{name}[{preset}]" for name, cls in registry().items() for preset in cls.presets]


@pytest.mark.parametrize("text", [*CHOICES, "curvature_ao[radius,high]", "gtao[ultra,low]"])
def test_an_effect_choice_and_a_variant_expand_a_preset_alike(text):
    name, _, inside = text.partition("[")
    presets = registry()[name].presets
    values = [(k, v) for preset in inside.rstrip("]").split(",")
              for k, v in presets[preset].items()]
    (variant,) = parse_variants(text, registry())
    choice = default_config().effect_choice(text)
    assert choice[0] == Override(SETTINGS, "effect", name) and variant.effect == name
    assert choice[1:] == list(variant.overrides) == [Override(name, k, v) for k, v in values]


@pytest.mark.parametrize("text", ["curvature_ao[bogus]", "ssao[high]", "hbao[4x4,8x8]"])
def test_an_effect_choice_and_a_variant_refuse_a_bad_preset_alike(text):
    with pytest.raises(ParamError) as choice:
        default_config().effect_choice(text)
    with pytest.raises(KurvError) as variant:
        parse_variants(text, registry())
    assert variant.value.message == f"{text}: {choice.value.message}"
    assert variant.value.source == "--effects"


def test_a_variants_bare_parameter_name_asks_for_its_value():
    # ssao[radius] in an effect list is a parameter written without its value, not a preset
    with pytest.raises(KurvError) as err:
        parse_variants("ssao[radius]", registry())
    assert err.value.message == ("ssao[radius]: 'radius' is a parameter of ssao, not a preset: "
                                 "give it a value (radius=...)")


@pytest.mark.parametrize("text", ["curvature_ao[high", "bogus[high]", "ssao]"])
def test_any_other_text_is_checked_as_the_effects_name(text):
    config = default_config()
    assert config.effect_choice(text) == [Override(SETTINGS, "effect", text)]
    with pytest.raises(ParamError) as err:
        config.with_layer(config.effect_choice(text))
    assert "is not one of none, curvature_ao" in err.value.message


def _scene_file(tmp_path, effect: str, table: str = "") -> SceneFile:
    path = tmp_path / "preset.toml"
    path.write_text(f'model = "{SPHERE.as_posix()}"\neffect = "{effect}"\n{table}')
    return SceneFile.load(path, default_config())


def test_a_scene_files_effect_takes_presets_and_its_table_wins(tmp_path):
    scene = _scene_file(tmp_path, "curvature_ao[high]", "[params.curvature_ao]\ndistances = 4\n")
    p = scene.config.of("curvature_ao")
    assert (scene.config.settings.effect, p.azimuths, p.distances) == ("curvature_ao", 3, 4)
    # written back, the preset's values are the effect's [params] table: the same configuration
    again = tmp_path / "again.toml"
    again.write_text(scene.to_toml(relative_to=tmp_path))
    assert SceneFile.load(again, default_config()).config == scene.config
    plain = _scene_file(tmp_path, "curvature_ao[high]")
    assert plain.tables == ("curvature_ao",)
    assert plain.config.of("curvature_ao").distances == 3


def test_a_scene_files_bad_preset_is_one_line_naming_the_file(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(f'model = "{SPHERE.as_posix()}"\neffect = "curvature_ao[nope]"\n')
    out = tmp_path / "out.png"
    status = main(["render", str(path), "-o", str(out)])
    refused(status, capsys.readouterr().err, path, "'nope' is not a preset of curvature_ao")
    assert not out.exists()


def test_render_effect_with_a_preset_is_its_values(tmp_path, capsys, gl):
    arrays = {}
    for name, options in {"preset": ["--effect", "curvature_ao[high]"],
                          "values": ["--effect", "curvature_ao", "--set",
                                     "curvature_ao.azimuths=3", "--set",
                                     "curvature_ao.distances=3"],
                          "default": ["--effect", "curvature_ao"]}.items():
        npy = tmp_path / f"{name}.npy"
        status = main(["render", str(SCENES / "sphere_inside.toml"), "--size", "96x72",
                       *options, "--aov", f"ao={npy}", "-o", str(tmp_path / f"{name}.png")])
        assert status == 0, capsys.readouterr().err
        arrays[name] = np.load(npy)
    np.testing.assert_array_equal(arrays["preset"], arrays["values"])
    assert np.abs(arrays["preset"] - arrays["default"]).max() > 0  # other samples: not the same
    # --set still wins over the preset's values
    status = main(["render", str(SCENES / "sphere_inside.toml"), "--size", "96x72", "--effect",
                   "curvature_ao[high]", "--set", "curvature_ao.azimuths=2", "--set",
                   "curvature_ao.distances=2", "--aov", f"ao={tmp_path / 'back.npy'}",
                   "-o", str(tmp_path / "back.png")])
    assert status == 0
    np.testing.assert_array_equal(np.load(tmp_path / "back.npy"), arrays["default"])


def test_render_effect_with_a_bad_preset_is_refused(tmp_path, capsys):
    out = tmp_path / "out.png"
    status = main(["render", str(SCENES / "sphere_inside.toml"), "--effect",
                   "curvature_ao[fast]", "-o", str(out)])
    refused(status, capsys.readouterr().err, "--effect", "'fast' is not a preset of curvature_ao")
    assert not out.exists()


def test_a_session_chooses_presets_and_drops_them_with_the_next_effect(gl):
    with kurv.open(SCENES / "sphere_inside.toml", size=(64, 48),
                   effect="curvature_ao[high]") as scene:
        assert scene.stage.config.of("curvature_ao").azimuths == 3
        scene.set(params={"curvature_ao": {"azimuths": 4}})  # params win over the preset
        assert scene.stage.config.of("curvature_ao").azimuths == 4
        scene.set(effect="ssao")  # a new effect choice: the preset's values go with the last
        assert scene.stage.config.of("curvature_ao").distances == 2
        scene.set(effect="hbao[4x4]")
        p = scene.stage.config.of("hbao")
        assert (scene.stage.config.settings.effect, p.directions, p.steps) == ("hbao", 4, 4)
        with pytest.raises(ParamError):
            scene.set(effect="hbao[8x8]")
        assert scene.stage.config.settings.effect == "hbao"  # kept as it was
