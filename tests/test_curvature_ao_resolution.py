"""Curvature AO's own resolution (``curvature_ao.resolution``, effects/curvature_ao.py): the area
estimator runs at half resolution by itself where the image is large enough (`HALF_FROM`), the
preset ``full`` keeps it at full resolution, and the other scales follow the frame's
``ao_resolution`` as every other effect does."""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.effects.curvature_ao import HALF_FROM, CurvatureAO
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import parse_override

LARGE = (640, 480)  # the smallest size auto runs at half
SMALL = (320, 240)


def _passes(offscreen, size, *settings, ao_resolution=None):
    """The live passes of a curvature AO frame of `size` on the plane, by name."""
    scene = SceneFile.load(SCENES / "plane.toml", default_config())
    config = offscreen.configure(scene, effect="curvature_ao", size=size,
                                 ao_resolution=ao_resolution,
                                 overrides=[parse_override(s) for s in settings])
    graph = offscreen.renderer.declare(None, size, offscreen.camera, config, ())
    return graph, {p.name: p for p in graph.compile().live}


def test_auto_runs_the_area_estimator_at_half_resolution_from_640x480(offscreen, gl):
    assert min(LARGE) == HALF_FROM and CurvatureAO.Params().resolution == "auto"
    graph, passes = _passes(offscreen, LARGE)
    assert list(passes) == ["gbuffer", "ao_downsample", "curvature_ao_area",
                            "curvature_ao_resolve_h", "curvature_ao_resolve_v",
                            "upsample_ao_full", "composite"]
    for name in ("curvature_ao_area", "curvature_ao_resolve_h", "curvature_ao_resolve_v"):
        assert passes[name].depth_test == "zbuffer_half"
        for desc in passes[name].writes.values():
            assert desc.resolve(graph.size) == (320, 240)
    assert passes["upsample_ao_full"].writes["ao_full"].resolve(graph.size) == LARGE
    assert {passes[n].owner for n in ("ao_downsample", "upsample_ao_full")} == {"curvature_ao"}
    # Below 480 pixels on the shorter side, and in portrait orientation too, by the shorter side.
    for size in (SMALL, (479, 900)):
        _, passes = _passes(offscreen, size)
        assert "ao_downsample" not in passes and "curvature_ao_area" in passes
    _, passes = _passes(offscreen, (480, 900))
    assert "ao_downsample" in passes


@pytest.mark.parametrize("settings", [("curvature_ao.resolution=full",),
                                      ("curvature_ao.scale=radius",),
                                      ("curvature_ao.scale=pixel", "curvature_ao.mode=paper")])
def test_full_and_the_other_scales_stay_at_the_frames_resolution(offscreen, gl, settings):
    _, passes = _passes(offscreen, LARGE, *settings)
    assert "ao_downsample" not in passes
    # The frame's ao_resolution = half still takes them to half.
    _, passes = _passes(offscreen, LARGE, *settings, ao_resolution="half")
    assert "ao_downsample" in passes


def test_half_runs_at_half_resolution_at_any_size(offscreen, gl):
    _, passes = _passes(offscreen, SMALL, "curvature_ao.resolution=half")
    assert "ao_downsample" in passes and "upsample_ao_full" in passes


def test_the_composites_extras_keep_half_resolution(offscreen, gl):
    # The baked-AO term has the G-buffer write the surface target, which only the composite
    # reads: the AO still runs at half resolution (only the AO effect's own extras, made while
    # rasterising at full size, keep it at full).
    _, passes = _passes(offscreen, LARGE, "composite.baked_ao=0.5")
    assert "ao_downsample" in passes
    assert "u_surface" in passes["composite"].reads
    _, passes = _passes(offscreen, LARGE, "curvature_ao.pipeline=gbuffer",
                        ao_resolution="half")
    assert "ao_downsample" not in passes


def _ao(render, scene, size, *settings):
    result = render(scene, exports=("ao", "depth"), size=size, effect="curvature_ao",
                    overrides=[parse_override(s) for s in ("curvature_ao.radius=0.5",
                                                           *settings)])
    return result.arrays["ao"].astype(np.float64), result.arrays["depth"] > 0


def test_auto_is_full_or_half_resolution_bit_for_bit(render):
    # auto is one of the two, not a third image: the full-resolution estimator below HALF_FROM
    # (the preset full, the default before), the half-resolution one from it up.
    small, _ = _ao(render, "box_corner.toml", SMALL)
    np.testing.assert_array_equal(small, _ao(render, "box_corner.toml", SMALL,
                                             "curvature_ao.resolution=full")[0])
    large, geometry = _ao(render, "box_corner.toml", LARGE)
    np.testing.assert_array_equal(large, _ao(render, "box_corner.toml", LARGE,
                                             "curvature_ao.resolution=half")[0])
    full, _ = _ao(render, "box_corner.toml", LARGE, "curvature_ao.resolution=full")
    assert large[geometry].max() > 0.2
    assert not np.array_equal(large, full)
    # ... and close to the full-resolution image (the corner's creases: a few pixels differ)
    assert np.mean(np.abs(large - full)[geometry]) < 0.01


def test_inside_a_sphere_the_default_stays_exact_at_half_resolution(render):
    ao, geometry = _ao(render, "sphere_inside.toml", LARGE)
    exact = 0.5 ** 2 / 4  # (r / 2)^2 at r = 0.5
    inner = ao[120:-120, 160:-160]  # away from the image border (samples off screen)
    assert abs(inner.mean() - exact) < 0.002
    assert np.mean(np.abs(inner - exact) <= 0.01) >= 0.99
