"""`kurv compare` and `kurv render --aov reference` end to end, with a test-only AO effect.

`ConstantAO` writes a constant occlusion on geometry; it is registered only inside these tests
(the registry's dict is patched, and restored afterwards), so its scores are known in closed form:
on the plane, whose reference is 0, MAE = RMSE = bias = the constant.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from paths import SCENES
from refusal import refused

from kurv.effects import default_config, registry
from kurv.effects.base import AOBuffers, AOEffect, AOParams
from kurv.engine.params import param
from kurv.engine.render.resources import TextureDesc
from kurv.tools.cli import main
from kurv.tools.options import parse_override
from kurv.tools.variants import parse_variants

FRAGMENT = """#version 330 core
uniform sampler2D u_depth;
uniform float u_level;
in vec2 v_uv;
out float out_ao;
void main() { out_ao = texture(u_depth, v_uv).r > 0.0 ? u_level : 0.0; }
"""


@dataclass(frozen=True)
class ConstantParams(AOParams):
    level: float = param(0.25, 0.0, 1.0, doc="The occlusion written on geometry")


class ConstantAO(AOEffect[ConstantParams]):
    name = "constant_ao"
    label = "Constant AO (test only)"
    presets = {"dark": {"level": 0.75}}

    def __init__(self, rc):
        super().__init__(rc)
        self._program = None

    def add(self, frame, params, gbuffer):
        if self._program is None:
            self._program = self.rc.ctx.program(
                vertex_shader=self.rc.shaders.source("fullscreen.vert"), fragment_shader=FRAGMENT)
        program = self._program

        def run(pc):
            program["u_level"] = params.level
            self.rc.draw_fullscreen(program)

        self.add_pass(frame, "constant_ao", reads={"u_depth": gbuffer.depth},
                      writes={"ao_raw": TextureDesc(1, "f2")}, run=run, program=program)
        return AOBuffers("ao_raw")

    def release(self):
        if self._program is not None:
            self._program.release()
            self._program = None


@pytest.fixture
def constant_ao(monkeypatch, tmp_path, gl):
    """Registers ConstantAO and points the reference cache at a fresh folder."""
    monkeypatch.setitem(registry(), ConstantAO.name, ConstantAO)
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    return ConstantAO


def _compare(*args):
    return main(["compare", "--size", "64x48", "--spp", "8", "--workers", "1", *map(str, args)])


def test_compare_writes_the_documented_json(constant_ao, tmp_path, capsys):
    out = tmp_path / "scores.json"
    status = _compare(SCENES / "plane.toml", "--effects", "constant_ao", "constant_ao[level=0.5]",
                      "constant_ao[dark]", "--radius", "0.5", "--json", out)
    assert status == 0
    data = json.loads(out.read_text())
    assert set(data) == {"scene", "size", "radius", "spp", "weighting", "temporal_views",
                         "effects"}
    assert data["temporal_views"] == 0
    assert (data["scene"], data["size"], data["radius"], data["spp"], data["weighting"]) == (
        "plane", [64, 48], 0.5, 8, "cosine")
    assert list(data["effects"]) == ["constant_ao", "constant_ao[level=0.5]",
                                     "constant_ao[dark]"]
    for name, level in zip(data["effects"], (0.25, 0.5, 0.75), strict=True):
        scores = data["effects"][name]
        assert set(scores) == {"mae", "rmse", "bias", "ssim", "artefact", "flip", "echo",
                               "temporal", "regions"}
        assert scores["artefact"] == pytest.approx(0.0, abs=1e-6)  # a constant error is smooth
        assert scores["echo"] == 0.0  # and has no edges
        assert 0 < scores["flip"] < 1
        assert scores["temporal"] is None  # no --temporal
        assert set(scores["regions"]) == {"smooth", "crease", "contact"}
        for key in ("mae", "rmse", "bias"):
            assert scores[key] == pytest.approx(level, abs=1e-3)  # the reference is 0
            assert scores["regions"]["smooth"][key] == pytest.approx(level, abs=1e-3)
        assert scores["regions"]["contact"] == {"mae": None, "rmse": None, "bias": None}
        assert scores["ssim"] < 0.05  # a constant offset from an all-zero reference
    table = capsys.readouterr().out
    assert "constant_ao[dark]" in table and "0.7500" in table


def test_compare_temporal_reports_the_temporal_error(constant_ao, tmp_path, capsys):
    # A constant A on the plane (reference 0): the error is the same at every surface point in
    # every view, so it does not change along the orbit.
    out = tmp_path / "scores.json"
    status = _compare(SCENES / "plane.toml", "--effects", "constant_ao", "--radius", "0.5",
                      "--temporal", "3", "--json", out)
    assert status == 0
    data = json.loads(out.read_text())
    assert data["temporal_views"] == 3
    scores = data["effects"]["constant_ao"]
    assert scores["temporal"] == pytest.approx(0.0, abs=1e-6)
    assert scores["mae"] == pytest.approx(0.25, abs=1e-3)
    assert "temporal" in capsys.readouterr().out


def test_compare_temporal_needs_two_views(constant_ao, capsys):
    assert _compare(SCENES / "plane.toml", "--effects", "constant_ao", "--temporal", "1") == 2
    err = capsys.readouterr().err
    assert "--temporal" in err and "Traceback" not in err


def test_compare_out_writes_the_grid_and_consistent_arrays(constant_ao, tmp_path):
    folder, out = tmp_path / "out", tmp_path / "scores.json"
    status = _compare(SCENES / "box_corner.toml", "--effects", "constant_ao[level=0]",
                      "--radius", "1.0", "--json", out, "--out", folder)
    assert status == 0
    scores = json.loads(out.read_text())["effects"]["constant_ao[level=0]"]
    reference = np.load(folder / "reference.npy")
    regions = np.load(folder / "regions.npy")
    estimate = np.load(folder / "constant_ao_level_0.npy")
    error = np.load(folder / "constant_ao_level_0_error.npy")
    assert reference.shape == regions.shape == estimate.shape == (48, 64)
    assert reference.dtype == np.float32 and not estimate.any()
    scored = regions > 0
    assert reference[scored].mean() > 0.01  # the corner occludes
    # An effect that writes 0 under-occludes by exactly the reference.
    assert scores["bias"] == pytest.approx(-reference[scored].mean(), rel=1e-5)
    assert scores["mae"] == pytest.approx(reference[scored].mean(), rel=1e-5)
    for i, name in enumerate(("smooth", "crease", "contact")):
        region = regions == i + 1
        if name == "contact":  # nothing in the box corner stands in front of anything
            assert not region.any() and scores["regions"][name]["bias"] is None
            continue
        assert region.any()
        assert scores["regions"][name]["bias"] == pytest.approx(-reference[region].mean(),
                                                               rel=1e-5, abs=1e-9)
    np.testing.assert_allclose(error[scored], -reference[scored])
    png = (folder / "compare.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000


def test_render_exports_the_same_reference(constant_ao, tmp_path):
    folder = tmp_path / "out"
    assert _compare(SCENES / "box_corner.toml", "--effects", "constant_ao", "--radius", "1.0",
                    "--out", folder) == 0
    path = tmp_path / "reference.npy"
    status = main(["render", str(SCENES / "box_corner.toml"), "--size", "64x48",
                   "--aov", f"reference={path}", "--reference-radius", "1.0",
                   "--reference-spp", "8", "-o", str(tmp_path / "box.png")])
    assert status == 0
    np.testing.assert_array_equal(np.load(path), np.load(folder / "reference.npy"))


@pytest.mark.parametrize("args, message", [
    (["--effects", "no_such_ao"], "unknown AO effect 'no_such_ao'"),
    (["--effects", "constant_ao[levle=0.5]"], "unknown parameter 'constant_ao.levle'"),
    (["--effects", "constant_ao[level=2]"], "out of range"),
    (["--effects", "constant_ao[bright]"], "'bright' is not a preset of constant_ao"),
    (["--effects", "constant_ao", "--radius", "0"], "--radius"),
    (["--effects", "constant_ao", "--radius", "-1"], "--radius"),
    (["--effects", "constant_ao[radius=0.2]"], "use --radius"),
    (["--effects", "constant_ao", "--spp", "0"], "spp must be"),
    (["--effects", "constant_ao", "--json", "scores.txt"], "must end with .json"),
])
def test_compare_rejects_bad_input_in_one_line(constant_ao, tmp_path, capsys, args, message):
    out = tmp_path / "scores.json"
    refused(_compare(SCENES / "plane.toml", "--json", out, *args), capsys.readouterr().err,
            message)
    assert not out.exists()


@pytest.mark.parametrize("args, message", [
    (["--radius", "0.5", "1", "--out", "grid"], "--out: takes one scene and one radius"),
    (["--radius", "0.5", "1", "--temporal", "2"], "--temporal: takes one scene and one"),
    (["--radius", "0.5", "1", "--spp", "0"], "spp must be"),
    (["--radius", "0.5", "1", "--jobs", "0"], "--jobs: 0 is not a number of processes"),
])
def test_several_cases_reject_bad_input_before_any_task(tmp_path, capsys, args, message):
    out = tmp_path / "scores.json"
    refused(_compare(SCENES / "plane.toml", "--effects", "ssao", "--json", out, *args),
            capsys.readouterr().err, message)
    assert not out.exists()


def test_variants_parse_settings_and_presets(constant_ao):
    # tools/variants.py is shared with `kurv profile`; this checks what compare relies on.
    (v,) = parse_variants("constant_ao[ dark, level=0.5 ]", registry())
    assert v.name == "constant_ao[dark,level=0.5]" and v.effect == "constant_ao"
    params = ConstantParams()
    for o in v.overrides:
        params = o.apply(params)
    assert params.level == 0.5  # applied left to right
    both = parse_variants("constant_ao,constant_ao[dark],none", registry())
    assert [x.name for x in both] == ["constant_ao", "constant_ao[dark]", "none"]


def test_no_ao_scores_the_reference_itself(constant_ao, tmp_path):
    out = tmp_path / "scores.json"
    folder = tmp_path / "out"
    assert _compare(SCENES / "box_corner.toml", "--effects", "none", "--radius", "1.0",
                    "--json", out, "--out", folder) == 0
    scores = json.loads(out.read_text())["effects"]["none"]
    reference, regions = np.load(folder / "reference.npy"), np.load(folder / "regions.npy")
    assert scores["mae"] == pytest.approx(reference[regions > 0].mean(), rel=1e-5)


def test_reference_radius_follows_the_selected_effect(offscreen, gl):
    from kurv.effects.frame_settings import AUTO_RADIUS
    from kurv.engine.scene.scene_file import SceneFile
    from kurv.tools.reference import reference_radius

    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    stage = offscreen.stage(scene, effect="none")  # radius "auto": a fraction of the bounds
    assert reference_radius(stage) == pytest.approx(AUTO_RADIUS * stage.model.radius)
    assert reference_radius(stage, 0.7) == 0.7
    stage = offscreen.stage(scene, effect="ssao", radius=0.5)  # the frame's radius
    assert reference_radius(stage) == 0.5
    stage = offscreen.stage(scene, effect="ssao", radius=0.5,
                            overrides=[parse_override("ssao.radius=0.35")])  # the effect's own wins
    assert reference_radius(stage) == 0.35


def test_compare_scores_raw_estimators_unless_asked(constant_ao, tmp_path, capsys):
    # SSAO renders blurred by default (as it is used); compare scores it raw unless the variant
    # or --set asks for the blur.
    scene, folder = SCENES / "box_corner.toml", tmp_path / "out"
    assert _compare(scene, "--effects", "ssao,ssao[blur=true]", "--radius", "0.5",
                    "--out", folder) == 0
    rendered = {}
    for name, extra in (("default", []), ("raw", ["--set", "ssao.blur=false"])):
        path = tmp_path / f"{name}.npy"
        assert main(["render", str(scene), "--effect", "ssao", "--size", "64x48", "--set",
                     "ssao.radius=0.5", *extra, "--aov", f"ao={path}",
                     "-o", str(tmp_path / f"{name}.png")]) == 0
        rendered[name] = np.load(path)
    capsys.readouterr()
    assert not np.array_equal(rendered["default"], rendered["raw"])  # the blur changes it
    np.testing.assert_array_equal(np.load(folder / "ssao.npy"), rendered["raw"])
    np.testing.assert_array_equal(np.load(folder / "ssao_blur_true.npy"), rendered["default"])


def test_compare_motion_scores_every_frame_with_and_without_accumulation(constant_ao, tmp_path,
                                                                         capsys):
    # A constant A on the plane (reference 0): every frame's MAE is the constant, and A does
    # not change at any surface point, with accumulation or without.
    out = tmp_path / "motion.json"
    status = _compare(SCENES / "plane.toml", "--effects", "constant_ao", "--radius", "0.5",
                      "--motion", "orbit:4:3", "--json", out, "--out", tmp_path / "gif")
    assert status == 0
    data = json.loads(out.read_text())
    assert data["sequence"] == {"kind": "orbit", "frames": 4, "step": 3.0}
    assert list(data["effects"]) == ["constant_ao", "constant_ao +acc"]
    for scores in data["effects"].values():
        assert scores["mae"] == pytest.approx([0.25] * 4, abs=1e-3)
        assert scores["flicker"] == pytest.approx(0.0, abs=1e-3)
        assert scores["temporal_error"] == pytest.approx(0.0, abs=1e-3)
        assert scores["lag"] == 0
    assert (tmp_path / "gif" / "motion_error.gif").exists()
    assert "constant_ao +acc" in capsys.readouterr().out


@pytest.mark.parametrize("spec, message", [
    ("orbit:1", "out of range"), ("spin:4", "orbit:FRAMES"), ("orbit:x", "whole number"),
    ("clip:4", "needs an animated glTF model"), ("clip:4:0", "frames per second"),
])
def test_compare_motion_rejects_bad_sequences_in_one_line(constant_ao, tmp_path, capsys, spec,
                                                          message):
    out = tmp_path / "motion.json"
    refused(_compare(SCENES / "plane.toml", "--effects", "constant_ao", "--motion", spec,
                     "--json", out), capsys.readouterr().err, message)
    assert not out.exists()
