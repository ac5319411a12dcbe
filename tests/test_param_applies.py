"""Parameters that declare when they apply (issue 24, item 9; engine/params.py `when`).

A parameter with an effect only under some values of its own set says so once, in its
declaration; `kurv params`, the panel, the profile JSON and the note for a --set that does
nothing all read that one declaration.
"""

from __future__ import annotations

import pytest
from paths import SCENES

from kurv.effects import registry
from kurv.engine.params import inapplicable, spec
from kurv.tools.cli import main

CURVATURE_AO = registry()["curvature_ao"].Params


def test_quadrature_applies_only_to_the_exact_pixel_scale_estimator():
    q = spec(CURVATURE_AO, "quadrature")
    assert not q.applies_to(CURVATURE_AO())  # default: scale = area
    assert q.applies_to(CURVATURE_AO(scale="pixel"))
    assert not q.applies_to(CURVATURE_AO(scale="pixel", mode="paper"))
    # two_pass carries curvature through a texture: the pixel-scale estimator, whatever scale
    assert q.applies_to(CURVATURE_AO(pipeline="two_pass"))
    assert q.applies.describe() == "mode = exact and estimator scale = pixel"
    area = ["azimuths", "distances", "reach", "levels", "area", "interleave", "circle",
            "direct", "occluder", "thickness", "thin", "thin_test", "link_rise", "link_drop",
            "cut", "falloff", "max_offset", "clamp", "offscreen",
            "stagger", "stagger_far", "gain", "tolerance", "balance"]
    assert inapplicable(CURVATURE_AO(scale="pixel")) == ["placement", "normal", *area]
    # the default, the area estimator, has knobs of its own and none of the others' (and the
    # column's depth only with occluder = column, the thin-occluder stretch only with slice)
    assert inapplicable(CURVATURE_AO()) == ["mode", "quadrature", "surface", "placement",
                                            "normal", "thickness"]
    assert "thin" in inapplicable(CURVATURE_AO(occluder="column"))
    # the joined-side test's knobs only with it (the default; second stretches every sample)
    assert {"link_rise", "link_drop"} <= set(inapplicable(CURVATURE_AO(thin_test="all")))
    assert "thickness" not in inapplicable(CURVATURE_AO(occluder="column"))
    assert {"tolerance", "balance", "stagger", "stagger_far"} <= set(
        inapplicable(CURVATURE_AO(interleave="off")))


def test_none_has_no_radius_or_blur_that_applies():
    none = registry()["none"].Params()
    assert inapplicable(none) == ["radius", "blur"]
    assert spec(none, "radius").applies.describe() == "never (no AO: nothing reaches)"


def test_kurv_params_marks_what_applies_and_leaves_out_what_never_does(capsys):
    assert main(["params", "none", "curvature_ao", "gtao"]) == 0
    out = capsys.readouterr().out
    assert "none.radius" not in out and "none.blur" not in out
    rows = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "curvature_ao.quadrature" in rows and "curvature_ao.scale" in rows
    joined = " ".join(out.split())
    assert "applies only when mode = exact and estimator scale = pixel (not with the " \
           "defaults)" in joined
    assert "applies only when mode = bitmask (not with the defaults)" in joined
    assert "applies only when blur = true" in joined  # gtao's denoise passes: it blurs


@pytest.mark.gl
def test_setting_a_parameter_that_does_not_apply_is_a_one_line_note(tmp_path, capsys,
                                                                   gl_context):
    out = tmp_path / "q.png"
    argv = ["render", str(SCENES / "sphere_outside.toml"), "--size", "32x24", "-o", str(out)]
    assert main([*argv, "--effect", "curvature_ao", "--set",
                 "curvature_ao.quadrature=4"]) == 0
    captured = capsys.readouterr()
    assert captured.err == ("kurv: note: curvature_ao.quadrature has no effect here: it "
                            "applies only when mode = exact and estimator scale = pixel\n")
    assert main([*argv, "--effect", "curvature_ao", "--set", "curvature_ao.scale=pixel",
                 "--set", "curvature_ao.quadrature=4"]) == 0
    assert capsys.readouterr().err == ""  # it applies there
    assert main([*argv, "--effect", "none", "--set", "none.blur=true"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "kurv: note: none.blur has no effect here: no AO: nothing to blur\n"
    assert captured.out == f"wrote {out} (none: no AO)\n"  # and no radius it does not use
