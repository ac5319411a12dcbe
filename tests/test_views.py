"""The composite's lighting and its colour-mapped views against their formulas, on known geometry.

The formulas are those of effects/composite.py (lighting) and effects/colormaps.py (where a
depth or a curvature falls on its colour map); the buffers are the frame's own exports, so each
check is the shader against the documented formula, pixel by pixel.
"""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES
from PIL import Image

from kurv.effects.colormaps import (
    curvature_coordinate,
    depth_coordinate,
    legend_ticks,
    lookup,
)
from kurv.tools.cli import main
from kurv.tools.legend import MIN_SIZE, draw_legend
from kurv.tools.options import parse_override


def _srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0.0, 1.0)
    return np.where(c < 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def test_composite_is_the_lighting_formula(render, offscreen):
    # SSAO in the inside corner of a box: A varies over the image, normals face three ways.
    sets = ["composite.ambient=0.6", "composite.key=0.5", "composite.key_occlusion=0.7",
            "composite.ao_power=1.7", "composite.light_azimuth=-30",
            "composite.light_elevation=20"]
    result = render("box_corner.toml", exports=("albedo", "normal", "ao", "depth"),
                    effect="ssao", radius=1.0, overrides=[parse_override(s) for s in sets])
    a = result.arrays
    az, el = np.radians(-30.0), np.radians(20.0)
    light = np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])
    ndl = np.maximum(a["normal"] @ light, 0.0)
    assert a["ao"][a["depth"] > 0].max() > 0.1  # the check sees occlusion
    occ = 1 - (1 - a["ao"]) ** 1.7  # ao_power: the contrast the lit image shows
    lit = a["albedo"] * (0.6 * (1 - occ) + 0.5 * (1 - 0.7 * occ) * ndl)[..., None]
    expected = np.round(_srgb(lit) * 255)
    covered = a["depth"] > 0
    error = np.abs(result.image.astype(float) - expected)[covered]
    assert np.percentile(error, 99) <= 1.0 and error.max() <= 3.0


def test_defaults_never_clip_a_white_surface_facing_the_light(offscreen):
    p = offscreen.pipeline.effects["composite"].Params()
    assert p.ambient + p.key == pytest.approx(1.0)  # open, facing the light: exactly white
    # AO darkens all the light by (1 - A)^2.2, which the sRGB encoding turns back into about
    # (1 - A) in display values: the lit image darkens a crease as the AO-only view shows it.
    assert p.key_occlusion == 1.0 and p.ao_power == pytest.approx(2.2)


def test_depth_view_is_viridis_over_the_bounding_sphere(render, offscreen):
    # The unit sphere, its centre 4 from the eye; the scene's radius is its bounding box's
    # half-diagonal, sqrt(3), so the map spans depths 4 -+ sqrt(3).
    result = render("sphere_outside.toml", exports=("depth",), view="depth")
    radius, (near, far) = offscreen.renderer.scene_extent(result.camera)
    assert radius == pytest.approx(np.sqrt(3), abs=1e-3)
    assert (near, far) == pytest.approx((4 - np.sqrt(3), 4 + np.sqrt(3)), abs=1e-3)
    depth = result.arrays["depth"]
    covered = depth > 0
    assert depth[covered].min() == pytest.approx(3.0, abs=0.01) and depth[covered].max() > 3.5
    expected = lookup("viridis", depth_coordinate(depth, near, far)) * 255
    error = np.abs(result.image.astype(float) - expected)[covered]
    assert error.max() <= 2.0
    assert np.all(result.image[~covered] == 128)  # flat neutral grey around it


def test_curvature_view_is_the_diverging_map_of_the_mean_curvature(render, offscreen):
    # The unit sphere from outside: k_max = k_min = -1 (convex); scale 1 puts it well into blue.
    result = render("sphere_outside.toml", exports=("curvature", "depth"), view="curvature",
                    overrides=[parse_override("composite.curvature_view_scale=1")])
    radius, _ = offscreen.renderer.scene_extent(result.camera)
    k = result.arrays["curvature"]
    h, w = k.shape[:2]
    centre = (slice(h // 2 - 20, h // 2 + 20), slice(w // 2 - 20, w // 2 + 20))
    assert np.allclose(k[centre], -1.0, atol=0.05)  # the estimator is right here
    expected = lookup("RdBu_r", curvature_coordinate(-1.0, 1.0, radius)) * 255
    assert expected[2] > expected[0] + 60  # blue: convex
    pixels = result.image[centre].reshape(-1, 3).astype(float)
    assert np.abs(pixels - expected).max() <= 6.0


def test_ao_view_is_visibility_on_grey(render):
    result = render("box_corner.toml", exports=("ao", "depth"), view="ao", effect="curvature_ao")
    covered = result.arrays["depth"] > 0
    expected = np.round((1 - result.arrays["ao"]) * 255)
    error = np.abs(result.image[..., 0].astype(float) - expected)[covered]
    assert error.max() <= 1.0
    assert np.all(result.image[~covered] == 128)


def test_legend_ticks_are_this_frames_numbers():
    depth = legend_ticks("depth", depth_range=(1.0, 3.0), radius=1.0, curvature_scale=0.05)
    assert depth is not None and depth.colormap == "viridis"
    assert [t for t, _ in depth.ticks] == pytest.approx([0, 0.25, 0.5, 0.75, 1])
    assert [label for _, label in depth.ticks] == ["3.00", "2.50", "2.00", "1.50", "1.00"]
    curv = legend_ticks("curvature", depth_range=(1.0, 3.0), radius=2.0, curvature_scale=0.1)
    assert curv is not None and curv.colormap == "RdBu_r"
    coords = [t for t, _ in curv.ticks]
    assert coords == sorted(coords) and coords[2] == 0.5
    for t, label in curv.ticks:  # each label sits where its value falls on the map
        assert t == pytest.approx(float(curvature_coordinate(float(label), 0.1, 2.0)))
    assert legend_ticks("composite", depth_range=(1, 3), radius=1, curvature_scale=1) is None


def test_legend_goes_where_it_hides_least():
    image = np.full((240, 320, 3), 128, np.uint8)
    covered = np.zeros((240, 320), bool)
    covered[120:, :] = True  # the model fills the bottom half
    scale = legend_ticks("depth", depth_range=(1.0, 3.0), radius=1.0, curvature_scale=0.05)
    out = draw_legend(image, scale, covered)
    changed = np.any(out != image, axis=-1)
    rows, cols = np.nonzero(changed)
    assert rows.max() < 120 and cols.min() < 40  # top left
    # The colour bar runs from the map's far end (viridis 0) to its near end (viridis 1).
    ends = (lookup("viridis", 0.0) * 255, lookup("viridis", 1.0) * 255)
    pixels = out[changed].astype(float)
    for end in ends:
        assert np.abs(pixels - end).max(axis=1).min() <= 2
    small = np.full((MIN_SIZE[1] - 1, MIN_SIZE[0] - 1, 3), 128, np.uint8)
    assert draw_legend(small, scale) is small


@pytest.mark.parametrize("view", ["depth", "curvature"])
def test_render_draws_the_legend_unless_told_not_to(tmp_path, capsys, gl, view):
    scene = str(SCENES / "sphere_outside.toml")
    for name, extra in (("with", []), ("without", ["--no-legend"])):
        assert main(["render", scene, "--view", view, "-o", str(tmp_path / f"{name}.png"),
                     *extra]) == 0
    capsys.readouterr()
    with_, without = (np.asarray(Image.open(tmp_path / f"{n}.png")) for n in ("with", "without"))
    changed = np.any(with_ != without, axis=-1)
    rows, cols = np.nonzero(changed)
    # One box, in a corner (the sphere is in the middle), covering a small part of the image.
    assert 0.01 < changed.mean() < 0.2
    assert (rows.min() < 20 or rows.max() > 220) and (cols.min() < 20 or cols.max() > 300)
