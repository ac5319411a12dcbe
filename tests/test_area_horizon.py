"""Curvature AO's area estimator (``scale = area``, shaders/lib/area_horizon.glsl) against closed
forms and against the ray-traced reference of small scenes built here: the inside of a sphere,
a plane, the floor of a slot between fins, an orb's contact shadow, a rod beyond the radius in
front of a wall, the wall behind a rod within it; and the presets that keep the earlier
estimators."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from paths import DATA, SCENES

from kurv.effects import default_config
from kurv.effects.curvature_ao import MAX_OFFSET, CurvatureAO
from kurv.engine.reference import perceptual
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.reference.reference_ao import ReferenceSettings, trace_occlusion
from kurv.engine.scene import stress
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import parse_override

SIZE = (320, 240)
INTERLEAVES = ("off", "2x2", "4x4")
OCCLUDERS = ("fade", "slice")
# The area estimator's first default (before the second tuning study, docs/curvature-ao.md).
FIRST_AREA_DEFAULT = ("curvature_ao.occluder=fade", "curvature_ao.stagger=0",
                      "curvature_ao.stagger_far=0", "curvature_ao.clamp=each",
                      "curvature_ao.max_offset=0.25")
# The second study's default (the slice, XeGTAO's stretch on every sample): preset second.
SECOND_AREA_DEFAULT = ("curvature_ao.thin_test=all", "curvature_ao.thin=1")
# The fourth study's preset high, spelled as --set spells it: more samples, the same estimator.
HIGH = tuple(f"curvature_ao.{k}={v}" for k, v in CurvatureAO.presets["high"].items())


def _render(render, scene, *settings, size=SIZE):
    overrides = [parse_override(s) for s in ("curvature_ao.scale=area", *settings)]
    if not isinstance(scene, SceneFile):
        scene = SceneFile.load(scene, default_config())
    result = render(scene, exports=("ao_raw",), size=size, effect="curvature_ao",
                    overrides=overrides)
    return result.arrays["ao_raw"].astype(np.float64), result.camera


# A quarter of the shorter side (the radius scale's longest offset) and the resolve's taps.
MARGIN = int(MAX_OFFSET * min(SIZE)) + 4


def _inner(ao):
    """The pixels at least MARGIN from the edges: where every sample stays on screen for offsets
    up to a quarter of the shorter side (the area estimator's reach at the radius in use decides
    whether its offsets are that short; `_samples_on_screen` computes it for the sphere)."""
    return ao[MARGIN:-MARGIN, MARGIN:-MARGIN]


def _stress(name: str, folder):
    """A stress scene of engine/scene/stress.py, its scene file and its visible surface."""
    built = stress.scene(name)
    path = stress.write_scene(built, folder, SIZE)
    scene = SceneFile.load(path, default_config())
    rays = RayScene.from_scene(load_model(scene.model))
    return built, scene, rays


def test_the_presets_keep_the_earlier_estimators():
    presets = CurvatureAO.presets
    assert presets["radius"] == {"scale": "radius"}  # today's radius scale, 8 samples
    assert presets["paper"] == {"scale": "pixel", "mode": "paper"}
    # the first area default (fade: the side up to its highest sample; checked bit for bit
    # against the build before the second study on the dragon, Sponza and the bunny)
    assert presets["fade"] == {"occluder": "fade", "stagger": 0.0, "stagger_far": 0.0,
                               "clamp": "each", "max_offset": 0.25, "offscreen": "skip"}
    # the second study's default (checked bit for bit against the builds before the third
    # study's two halves on the dragon, Sponza, the bunny and the fins, rod and orb stress scenes
    # at 640x480): what the third study changed, back
    assert presets["second"] == {"thin_test": "all", "thin": 1.0, "offscreen": "skip"}
    changed = {k for k, v in vars(CurvatureAO.Params()).items()
               if v != getattr(CurvatureAO.Params(**presets["second"]), k)}
    assert changed == set(presets["second"])
    assert CurvatureAO.Params().scale == "area"
    assert CurvatureAO.Params().occluder == "slice"
    assert CurvatureAO.Params().thin_test == "linked"
    assert CurvatureAO.Params().offscreen == "horizon"
    assert CurvatureAO.Params().tolerance == 1.0  # the resolve as the second study left it


def test_preset_second_is_the_second_default_whatever_the_joined_test_says(render, tmp_path):
    # With every sample stretched (thin_test = all) the joined-side test's knobs reach nothing:
    # the preset's shader is the second study's, bit for bit; the default differs from it.
    _, fins, _ = _stress("fins-p0.25", tmp_path)
    settings = [f"curvature_ao.{k}={v}" for k, v in CurvatureAO.presets["second"].items()]
    preset, _ = _render(render, fins, *settings)
    turned, _ = _render(render, fins, *settings, "curvature_ao.link_rise=0.7",
                        "curvature_ao.link_drop=0.3")
    default, _ = _render(render, fins)
    np.testing.assert_array_equal(preset, turned)
    assert np.abs(default - preset).mean() > 0.01


def test_preset_high_is_the_default_with_more_samples(capsys):
    # The fourth study's pick (benchmarks/results/curvature-area4-high-tune.md): 3 azimuths x 3
    # distances x 2 sides, 18 samples a pixel in place of the default's 8; nothing else moves,
    # whether the preset is read from its declaration or from the command line's spelling.
    from kurv.effects import registry
    from kurv.tools.cli import main
    from kurv.tools.variants import parse_variants

    assert CurvatureAO.presets["high"] == {"azimuths": 3, "distances": 3}
    default = CurvatureAO.Params()
    assert (default.azimuths, default.distances) == (2, 2)
    (variant,) = parse_variants("curvature_ao[high]", registry())
    assert variant.effect == "curvature_ao" and variant.name == "curvature_ao[high]"
    high = default
    for o in variant.overrides:
        high = o.apply(high)
    assert (high.azimuths, high.distances) == (3, 3)
    changed = {k for k, v in vars(default).items() if v != getattr(high, k)}
    assert changed == {"azimuths", "distances"}
    assert main(["params", "curvature_ao"]) == 0
    rows = [" ".join(line.split()) for line in capsys.readouterr().out.splitlines()]
    assert "curvature_ao[high] preset sets azimuths = 3, distances = 3" in rows


@pytest.mark.parametrize("preset", ["radius", "paper"])
def test_the_area_knobs_leave_the_presets_untouched(render, preset):
    # The presets keep the earlier estimators bit for bit (checked against the build before
    # issue 19 on four scenes, docs/curvature-ao.md): none of the area estimator's parameters
    # reaches their shaders.
    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    settings = [f"curvature_ao.{k}={v}" for k, v in CurvatureAO.presets[preset].items()]
    knobs = ["curvature_ao.azimuths=3", "curvature_ao.distances=3", "curvature_ao.reach=1.2",
             "curvature_ao.levels=2", "curvature_ao.interleave=off", "curvature_ao.circle=mean",
             "curvature_ao.direct=false", "curvature_ao.cut=2", "curvature_ao.falloff=0.5",
             "curvature_ao.occluder=column", "curvature_ao.thickness=0.3",
             "curvature_ao.thin=2", "curvature_ao.stagger=0.3", "curvature_ao.stagger_far=0.7",
             "curvature_ao.clamp=each", "curvature_ao.max_offset=0.1", "curvature_ao.gain=1.5",
             "curvature_ao.thin_test=all", "curvature_ao.link_rise=0.5",
             "curvature_ao.link_drop=0.2"]
    plain = render(scene, exports=("ao_raw",), effect="curvature_ao",
                   overrides=[parse_override(o) for o in settings])
    turned = render(scene, exports=("ao_raw",), effect="curvature_ao",
                    overrides=[parse_override(o) for o in settings + knobs])
    assert plain.arrays["ao_raw"].max() > 0.05
    np.testing.assert_array_equal(plain.arrays["ao_raw"], turned.arrays["ao_raw"])


def _samples_on_screen(radius, size=SIZE, fov=60.0):
    """Inside the unit sphere seen from its centre (scenes/sphere_inside.toml): the pixels whose
    farthest area samples (reach x radius x focal / depth pixels, capped at max_offset of the
    shorter side) and the resolve's taps all stay on screen, so no side is moved in (the
    offscreen policy decides only for the others)."""
    params = CurvatureAO.Params()
    w, h = size
    focal = 0.5 * h / np.tan(np.radians(fov) / 2)
    y, x = np.mgrid[0:h, 0:w] + 0.5
    depth = 1.0 / np.sqrt(1.0 + ((x - w / 2) / focal) ** 2 + ((y - h / 2) / focal) ** 2)
    reach = np.minimum(params.reach * radius * focal / depth, params.max_offset * min(w, h))
    to_edge = np.minimum(np.minimum(x, w - x), np.minimum(y, h - y))
    return to_edge > reach + 4


@pytest.mark.parametrize("occluder", OCCLUDERS)
@pytest.mark.parametrize("interleave", INTERLEAVES)
@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_inside_of_a_sphere_is_exact(render, interleave, radius, occluder):
    # Every circle through the point and a point of the sphere tangent to it there is a great
    # circle: sin h = r / (2ρ) from every sample, whichever pyramid block it reads (its points
    # lie on the sphere), and every sample's own elevation lies below that horizon (so does
    # its horizon in the view-space slice: the samples lie within r, where the sphere is
    # below the circle's horizon). Where sides leave the screen the offscreen policy decides
    # (the tests below).
    ao, _ = _render(render, SCENES / "sphere_inside.toml", f"curvature_ao.radius={radius}",
                    f"curvature_ao.interleave={interleave}", f"curvature_ao.occluder={occluder}")
    inner = ao[_samples_on_screen(radius)]
    assert inner.size > 2000
    exact = (radius / 2) ** 2
    assert abs(inner.mean() - exact) < 0.002
    assert np.mean(np.abs(inner - exact) <= 0.01) >= 0.99


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_inside_of_a_sphere_preset_high_is_exact(render, radius):
    # The same closed form as the default's (above): every sample of the preset's 3 distances
    # and 3 azimuths lies on the sphere too, so each circle is a great circle, sin h = r / (2ρ).
    ao, _ = _render(render, SCENES / "sphere_inside.toml", f"curvature_ao.radius={radius}", *HIGH)
    default, _ = _render(render, SCENES / "sphere_inside.toml", f"curvature_ao.radius={radius}")
    inner = _samples_on_screen(radius)
    exact = (radius / 2) ** 2
    assert abs(ao[inner].mean() - exact) < 0.002  # 2e-5 off
    assert np.mean(np.abs(ao[inner] - exact) <= 0.01) >= 0.99
    # the same answer as the default's from other samples: 6e-5 apart (the R16F rounding)
    assert np.abs(ao - default)[inner].max() < 1e-3


@pytest.mark.parametrize("counts", [(2, 2), (3, 4)])
@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_inside_of_a_sphere_at_half_resolution_is_exact(render, radius, counts):
    # The fifth study's half-resolution configurations (docs/curvature-ao.md, "The fifth study":
    # the default's counts and the most accurate candidate, `ao_resolution = half`): the
    # half-size G-buffer's points lie on the sphere, so each circle is still a great circle,
    # sin h = r / (2ρ), and the depth-aware upsample of a constant is that constant. The pixels
    # checked are those whose samples stay on the half-size screen (its own focal length and
    # max_offset), one half-size pixel more for the upsample's taps.
    azimuths, distances = counts
    scene = SceneFile.load(SCENES / "sphere_inside.toml", default_config())
    settings = ("curvature_ao.scale=area", f"curvature_ao.radius={radius}",
                f"curvature_ao.azimuths={azimuths}", f"curvature_ao.distances={distances}")
    result = render(scene, exports=("ao",), size=SIZE, effect="curvature_ao",
                    ao_resolution="half", overrides=[parse_override(o) for o in settings])
    assert result.config is not None and result.config.settings.ao_resolution == "half"
    ao = result.arrays["ao"].astype(np.float64)
    assert ao.shape == (SIZE[1], SIZE[0])  # brought back to full size by the upsample
    half = (SIZE[0] // 2, SIZE[1] // 2)
    on_screen = _samples_on_screen(radius, size=half)
    on_screen &= np.roll(on_screen, 1, 0) & np.roll(on_screen, -1, 0)
    on_screen &= np.roll(on_screen, 1, 1) & np.roll(on_screen, -1, 1)
    inner = ao[on_screen.repeat(2, 0).repeat(2, 1)]
    assert inner.size > 6000
    exact = (radius / 2) ** 2
    # measured: the mean 1e-5 to 2.4e-5 off, no pixel more than 2.8e-4 (R16F and the samples'
    # rounding to half-size texels)
    assert abs(inner.mean() - exact) < 2e-4
    assert np.abs(inner - exact).max() < 2e-3


def test_the_offscreen_policy_changes_only_the_sides_that_leave_the_screen(render):
    # offscreen = skip, open and edge differ only for a side whose farthest sample would leave
    # the screen: away from the edges (the offsets at the scene's radius stay under 64 pixels)
    # the images are the same bit for bit, near them they are not.
    scene = SCENES / "sphere_inside.toml"
    skip, _ = _render(render, scene, "curvature_ao.offscreen=skip")
    for mode in ("open", "edge"):
        other, _ = _render(render, scene, f"curvature_ao.offscreen={mode}")
        np.testing.assert_array_equal(_inner(other), _inner(skip))
        assert np.abs(other - skip).max() > 1e-3


@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_inside_of_a_sphere_to_the_screens_edge(render, radius):
    # offscreen = edge moves the samples of a side that would leave the screen in along it, to
    # its last texel: they still lie on the sphere, so the circle stays exact in principle, but
    # a sample a few pixels away amplifies the rounding of the depth and the normal by about
    # (r / |v|)², so near the edges it is exact only on average (skip keeps the other sides'
    # mean there, which inside a sphere is exact: 1e-4).
    ao, _ = _render(render, SCENES / "sphere_inside.toml", f"curvature_ao.radius={radius}",
                    "curvature_ao.offscreen=edge")
    exact = (radius / 2) ** 2
    band = np.ones(ao.shape, bool)  # where some sides leave the screen, less the outer 3 pixels
    band[MARGIN:-MARGIN, MARGIN:-MARGIN] = False
    band[:3] = band[-3:] = band[:, :3] = band[:, -3:] = False
    error = np.abs(ao - exact)
    assert abs(_inner(ao).mean() - exact) < 0.002
    assert error[band].mean() < 0.01  # 0.002 at r = 0.5, 0.006 at r = 1
    assert np.mean(error[band] <= 0.01) > 0.85  # 0.96, 0.90


def test_the_horizon_policy_takes_no_circle_from_samples_moved_in_far(render):
    # offscreen = horizon moves the samples as edge does, but a moved sample's circle fades out
    # as it is moved in to half its reach: inside a sphere near the screen's edges the circle
    # then comes only from the samples that stayed (nearly) put, so A never rises above the
    # closed form there, where edge's moved samples a few pixels away over-occlude in spots.
    radius = 1.0
    scene = SCENES / "sphere_inside.toml"
    exact = (radius / 2) ** 2
    edge, _ = _render(render, scene, f"curvature_ao.radius={radius}", "curvature_ao.offscreen=edge")
    horizon, _ = _render(render, scene, f"curvature_ao.radius={radius}",
                         "curvature_ao.offscreen=horizon")
    inner = np.zeros(edge.shape, bool)
    inner[3:-3, 3:-3] = True
    assert edge[inner].max() > exact + 0.05  # + 0.27
    assert horizon[inner].max() < exact + 0.002  # + 2e-4 (and down to - 0.18: under-occluded)


def test_offsets_past_the_cap_are_shortened_together(render, tmp_path):
    # At a radius whose footprint passes the longest offset: capped each alone (clamp = each),
    # both distances land on the cap's texel, so two samples per side give the image of one;
    # shortened together (the default), the nearer keeps its place between (fins half the
    # radius apart, where it matters), and inside the sphere every sample still lies on it, so
    # the circle stays exact.
    plain = ("curvature_ao.radius=3", "curvature_ao.stagger=0", "curvature_ao.stagger_far=0",
             "curvature_ao.max_offset=0.05")
    _, fins, _ = _stress("fins-p0.5", tmp_path)
    each, _ = _render(render, fins, *plain, "curvature_ao.clamp=each")
    one, _ = _render(render, fins, *plain, "curvature_ao.clamp=each", "curvature_ao.distances=1")
    together, _ = _render(render, fins, *plain)
    np.testing.assert_array_equal(each, one)
    assert np.abs(together - each).mean() > 1e-3
    inside, _ = _render(render, SCENES / "sphere_inside.toml", "curvature_ao.radius=1.5",
                        *plain[1:])
    assert abs(_inner(inside).mean() - (1.5 / 2) ** 2) < 0.002


@pytest.mark.parametrize("occluder", OCCLUDERS)
@pytest.mark.parametrize("interleave", INTERLEAVES)
@pytest.mark.parametrize("scene", ["plane.toml", "sphere_outside.toml"])
def test_plane_and_convex_sphere_are_open(render, interleave, scene, occluder):
    # The pyramid holds points of the surface, not averages: a plane stays a plane.
    ao, _ = _render(render, SCENES / scene, "curvature_ao.radius=1",
                    f"curvature_ao.interleave={interleave}", f"curvature_ao.occluder={occluder}")
    assert ao.max() < 1e-4


@pytest.mark.parametrize("settings", [("curvature_ao.interleave=off", "curvature_ao.azimuths=3"),
                                      ()])
def test_an_oblique_plane_stays_open_in_the_slice(render, settings):
    # Two triangles seen obliquely, at a radius of a few pixels: a sample is read at its texel's
    # centre, up to 0.7 px off the screen line through the pixel, so its direction leaves the
    # slice's plane; measured from the view vector it rose above the tangent line (A up to 0.09
    # with 3 azimuths, before the slice read a sample's height over the tangent plane instead).
    path = DATA / "simple-meshes" / "glTF" / "SimpleMeshes.gltf"
    ao, _ = _render(render, path, "curvature_ao.radius=0.0168", "curvature_ao.occluder=slice",
                    *settings)
    assert ao.max() < 1e-4


@dataclass(frozen=True)
class FinsAgainstTheReference:
    """The fins stress scene half the radius apart at r = 1, its default AO and the ray tracer's."""

    scene: SceneFile
    settings: tuple[str, ...]  # the radius, for the other renders to compare
    default: np.ndarray  # the default's AO
    slot: np.ndarray  # the slots' floors, away from the fins' ends (a pixel mask)
    truth: float  # the reference's mean over the slots' floors
    reference: np.ndarray
    visible: np.ndarray  # the pixels with geometry

    def mae(self, ao: np.ndarray) -> float:
        """`ao`'s mean absolute error to the reference over every pixel with geometry."""
        return float(np.abs(ao - self.reference)[self.visible].mean())


def _fins_against_the_reference(render, tmp_path) -> FinsAgainstTheReference:
    _, scene, rays = _stress("fins-p0.5", tmp_path)
    radius = 1.0
    settings = (f"curvature_ao.radius={radius}",)
    default, camera = _render(render, scene, *settings)
    hits = primary_hits(rays, camera, SIZE)
    slot = (hits.mask & (hits.normals[..., 1] > 0.999) & (hits.points[..., 1] < 1e-3)
            & (np.abs(hits.points[..., 2]) < 2.0))
    assert slot.sum() > 200
    reference = trace_occlusion(rays, hits, ReferenceSettings(radius=radius, spp=64), workers=1)
    truth = float(reference[slot].mean())
    assert truth > 0.4
    return FinsAgainstTheReference(scene, settings, default, slot, truth, reference, hits.mask)


def test_the_floor_of_a_slot_between_fins_is_occluded(render, tmp_path):
    # Fins half the radius apart (an eighth of it thick, as high as the radius): from a slot's
    # floor and walls the fins on either side stand within r. The radius scale's 8 samples, at
    # 0.75 r, mostly land on the next slot's floor and leave it light; the area estimator's
    # nearer samples see the fins, and the view-space slice (occluder = slice) lets a fin in
    # front close a side past the normal, which the walls need.
    fins = _fins_against_the_reference(render, tmp_path)
    area, slot, truth, mae = fins.default, fins.slot, fins.truth, fins.mae
    before, _ = _render(render, fins.scene, *fins.settings, "curvature_ao.scale=radius")
    fade, _ = _render(render, fins.scene, *fins.settings, *FIRST_AREA_DEFAULT)
    second, _ = _render(render, fins.scene, *fins.settings, *SECOND_AREA_DEFAULT)
    thick, _ = _render(render, fins.scene, *fins.settings, "curvature_ao.thin=0")
    # The whole image (walls, floors, tops) at 320x240: 0.225 against the second area default's
    # 0.245 (XeGTAO's stretch on every sample: it counts the fins in front of a slot as
    # farther), the first's 0.292 and the radius scale's 0.301; 0.167 without the stretch. The
    # default leaves 60 % of it off the sides whose samples all rise above the tangent plane
    # (thin_test = linked: a fin beside the slot is joined to its floor; with 90 % off, 0.196,
    # which made the orb's shadow less round: docs/curvature-ao.md, the third study).
    assert mae(area) < mae(second) - 0.015
    assert mae(area) < mae(fade) - 0.05
    assert mae(area) < mae(before) - 0.06
    assert mae(thick) < mae(area) - 0.02
    # The floor itself: 0.150 against the second default's 0.143, the radius scale's 0.105
    # (0.233 without the stretch, 0.18 with the first area default). All well short of the
    # truth, 0.47 (docs/curvature-ao.md, "Where it still loses").
    assert area[slot].mean() > second[slot].mean() + 0.005
    assert area[slot].mean() > before[slot].mean() + 0.04
    assert thick[slot].mean() > fade[slot].mean() + 0.05
    assert area[slot].mean() > 0.3 * truth


def test_preset_high_comes_nearer_the_slot_between_fins_than_the_default(render, tmp_path):
    # Fins half the radius apart, as above: the preset's third distance and third azimuth put
    # more samples between the fins, so the slots' floors and walls come closer to the
    # ray-traced reference than with the default's 8 samples.
    fins = _fins_against_the_reference(render, tmp_path)
    default, slot, mae = fins.default, fins.slot, fins.mae
    high, _ = _render(render, fins.scene, *fins.settings, *HIGH)
    # The whole image at 320x240: 0.189 against the default's 0.225 (the walls gain most); the
    # floor 0.157 against 0.150, both still far from the truth, 0.47 (docs/curvature-ao.md,
    # "Where it still loses": no slice along a wall sees the fin opposite it).
    assert mae(high) < mae(default) - 0.02
    assert high[slot].mean() > default[slot].mean() + 0.003


def test_an_orbs_contact_shadow_is_round(render, tmp_path):
    # The orb seen from straight above: the shadow on the floor round it, read on a ring just
    # outside the orb's foot, varies by less than 15 % of its mean with the angle (issue 19).
    built, scene, rays = _stress("orb-g0.05", tmp_path)
    radius = 1.0
    ao, camera = _render(render, scene, f"curvature_ao.radius={radius}")
    hits = primary_hits(rays, camera, SIZE)
    contact = built.contact
    distance = contact["orb"] + 0.35 * radius
    sym = perceptual.contact_symmetry(ao, hits.points, hits.mask, contact["centre"],
                                      contact["normal"], distance, 0.1 * radius)
    assert sym is not None and sym["mean"] > 0.05
    assert sym["spread"] < 0.15


def test_an_orbs_contact_shadow_stays_round_where_its_samples_leave_the_screen(render, tmp_path):
    # At 3x the radius the ring round the orb lies so far out that the sides pointing away
    # from the orb leave the screen (the offsets reach half the image's shorter side). Dropped
    # (offscreen = skip), they leave more weight to the slices that stay on the screen, and
    # which those are depends on the ring's angle against the screen's rectangle: the shadow
    # takes the screen's shape (spread 0.51). Moved in to the edge, every side counts at every
    # angle (0.12; the reference's 0.02 at 640x480 and 256 spp).
    built, scene, rays = _stress("orb-g0.05", tmp_path)
    radius = 3.0
    contact = built.contact
    spread = {}
    for mode in ("skip", "edge"):
        ao, camera = _render(render, scene, f"curvature_ao.radius={radius}",
                             f"curvature_ao.offscreen={mode}")
        hits = primary_hits(rays, camera, SIZE)
        sym = perceptual.contact_symmetry(ao, hits.points, hits.mask, contact["centre"],
                                          contact["normal"], contact["orb"] + 0.35 * radius,
                                          0.1 * radius)
        assert sym is not None and sym["mean"] > 0.02
        spread[mode] = sym["spread"]
    assert spread["edge"] < 0.15
    assert spread["skip"] > 0.4


def test_no_occlusion_on_a_wall_from_a_rod_beyond_the_radius(render, tmp_path):
    # The rod's axis 1.5 in front of the wall (its surface 1.4 away), radius 1: no ray of a wall
    # point meets it within r, though the samples of wall pixels next to its silhouette land
    # on it; their weight in the circle model has fallen to 0 before 2 r and their own
    # elevation's before 1.25 r.
    built, scene, rays = _stress("rod-s1.5", tmp_path)
    ao, camera = _render(render, scene, "curvature_ao.radius=1.0")
    hits = primary_hits(rays, camera, SIZE)
    wall = hits.mask & (np.abs(hits.points[..., 2]) < 1e-3)
    assert wall.sum() > 10000
    assert ao[wall].max() < 0.02
    assert ao[wall].mean() < 1e-3


def test_the_thin_occluder_heuristic_lightens_the_wall_behind_a_rod(render, tmp_path):
    # The rod's axis 1 r in front of the wall: the slice takes everything behind a sample as
    # solid, so wall pixels whose samples land on the rod got a band (MAE 0.020 over the wall
    # with thin = 0, the reference's mean there 0.005); stretching the samples' view-depth
    # distance by 1 + thin before the falloff counts the rod as farther (0.006 with thin = 1).
    # The default's joined-side test keeps it there: a wall pixel's samples do not all rise
    # (one lies on the wall, P's own plane, or beyond the rod), so the rod stays a separate part
    # and is stretched (0.0057, as the second default's).
    built, scene, rays = _stress("rod-s1", tmp_path)
    ao, camera = _render(render, scene, "curvature_ao.radius=1.0")
    thick, _ = _render(render, scene, "curvature_ao.radius=1.0", "curvature_ao.thin=0")
    second, _ = _render(render, scene, "curvature_ao.radius=1.0", *SECOND_AREA_DEFAULT)
    hits = primary_hits(rays, camera, SIZE)
    wall = hits.mask & (np.abs(hits.points[..., 2]) < 1e-3)
    reference = trace_occlusion(rays, hits, ReferenceSettings(radius=1.0, spp=64), workers=1)
    error, error_thick, error_second = (np.abs(a - reference)[wall].mean()
                                        for a in (ao, thick, second))
    assert error < 0.5 * error_thick
    assert error < 0.01
    assert error < error_second + 5e-4


# The 4x4 resolve on its own (CurvatureAO.add_resolve): chosen (A, depth) and normals uploaded,
# then its two passes, as tests/test_blur.py checks the blur.
RESOLVE_SIZE = (64, 48)
BAYER = np.array([0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5]).reshape(4, 4)


def _run_resolve(offscreen, ao, depth, normal, params=None):
    """The resolve of `ao` over the surface of `depth` (linear, rows from the top) and its
    view-space `normal` (h, w, 3): every pixel has geometry; `params` CurvatureAO's (default:
    its defaults)."""
    from kurv.effects.curvature_ao import RESOLVE_INPUT
    from kurv.effects.gbuffer import NORMAL_DEPTH, ZBUFFER, GBuffer
    from kurv.engine.render.frame_declaration import Frame
    from kurv.engine.render.graph import RenderGraph
    from kurv.engine.render.renderer import texture_to_array
    from kurv.engine.scene.camera import Camera

    rc, renderer = offscreen.rc, offscreen.renderer
    h, w = depth.shape
    graph = RenderGraph((w, h))

    def upload(pc):
        normal_texture, ao_texture = pc.framebuffer.color_attachments
        nd = np.concatenate([normal, depth[..., None]], axis=-1)[::-1]
        normal_texture.write(np.ascontiguousarray(nd, dtype=np.float32).tobytes())
        ad = np.stack([ao, depth], axis=-1)[::-1]
        ao_texture.write(np.ascontiguousarray(ad, dtype=np.float32).tobytes())
        pc.framebuffer.depth_attachment.write(np.full((h, w), 0.5, np.float32).tobytes())

    graph.add_pass("upload", writes={"normal": NORMAL_DEPTH, "main": RESOLVE_INPUT["4x4"],
                                     "zbuffer": ZBUFFER}, run=upload)
    config = default_config()
    camera = Camera()
    frame = Frame(graph, rc, renderer.effects, config, camera, None)
    effect = frame.effect(CurvatureAO)
    graph.export(effect.add_resolve(frame, params or CurvatureAO.Params(), "main",
                                    GBuffer("zbuffer", normal_target="normal")))
    rc.set_frame_uniforms(camera.view_matrix(), camera.projection(w / h), (w, h), camera.fov,
                          camera.near, camera.far, 1.0, (camera.near, camera.far))
    textures = graph.execute(rc.ctx, renderer.pool)
    return texture_to_array(textures["ao_raw"]).astype(np.float64), camera


def _pattern(shape, amplitude=0.1):
    """A 4x4-periodic pattern of mean 0, as the per-pixel azimuth turns leave on a smooth A, and
    a ramp along each axis with that period (the Bayer matrix's columns have equal sums, so
    without them the pattern would vanish in one pass and leave the other unchecked)."""
    h, w = shape
    y, x = np.mgrid[0:h, 0:w]
    return amplitude * ((BAYER[y % 4, x % 4] + 0.5) / 16 - 0.5
                        + (x % 4 - 1.5) / 4 + (y % 4 - 1.5) / 4)


def _two_planes():
    """Fronto-parallel planes: depth 2 on the left half, 2.6 on the right; normals +z."""
    w, h = RESOLVE_SIZE
    x = np.arange(w)[None, :].repeat(h, axis=0)
    near = x < w // 2
    depth = np.where(near, 2.0, 2.6).astype(np.float32)
    normal = np.zeros((h, w, 3), np.float32)
    normal[..., 2] = 1.0
    return depth, normal, near


def test_the_resolve_keeps_a_constant_and_removes_the_pattern(offscreen, gl):
    depth, normal, _ = _two_planes()
    out, _ = _run_resolve(offscreen, np.full(depth.shape, 0.37), depth, normal)
    np.testing.assert_allclose(out, 0.37, atol=5e-4)  # an R16F step
    # The 4x4 pattern over a constant: [1 2 2 2 1] x [1 2 2 2 1] / 64 gives every residue
    # mod 4 the same weight, so each pixel away from the edge and the border gets the mean.
    out, _ = _run_resolve(offscreen, 0.37 + _pattern(depth.shape), depth, normal)
    inner = np.ones(depth.shape, bool)
    inner[:2], inner[-2:], inner[:, :2], inner[:, -2:] = False, False, False, False
    inner[:, RESOLVE_SIZE[0] // 2 - 2: RESOLVE_SIZE[0] // 2 + 2] = False
    np.testing.assert_allclose(out[inner], 0.37, atol=5e-4)


def test_the_resolve_does_not_bleed_across_a_depth_edge(offscreen, gl):
    depth, normal, near = _two_planes()
    out, _ = _run_resolve(offscreen, np.where(near, 0.8, 0.1), depth, normal)
    np.testing.assert_allclose(out[near], 0.8, atol=5e-4)
    np.testing.assert_allclose(out[~near], 0.1, atol=5e-4)


def test_the_resolve_keeps_taps_on_a_slanted_plane(offscreen, gl):
    # A plane turned 60 degrees about the vertical (its depth changes across the image): its
    # taps lie on the centre's tangent plane, so the pattern averages out there too. (A depth-only
    # test, which treats the change of depth from pixel to pixel as an edge, leaves 0.027 of it.)
    w, h = RESOLVE_SIZE
    _, camera = _run_resolve(offscreen, *(np.zeros((h, w)), *_two_planes()[:2]))
    proj = camera.projection(w / h)
    info = (2.0 / proj[0][0], 2.0 / proj[1][1], (proj[2][0] - 1.0) / proj[0][0],
            (proj[2][1] - 1.0) / proj[1][1])
    y, x = np.mgrid[0:h, 0:w]
    u, v = (x + 0.5) / w, 1.0 - (y + 0.5) / h  # rows from the top
    ray = np.stack([u * info[0] + info[2], v * info[1] + info[3], -np.ones_like(u)], axis=-1)
    n = np.array([np.sin(np.radians(60)), 0.0, np.cos(np.radians(60))])
    depth = (-3.0 / (ray @ n)).astype(np.float32)  # n . (d ray) = -3
    assert depth.min() > 0 and depth.max() / depth.min() > 1.3
    normal = np.broadcast_to(n, (h, w, 3)).astype(np.float32)
    out, _ = _run_resolve(offscreen, 0.37 + _pattern(depth.shape), depth, normal)
    np.testing.assert_allclose(out[2:-2, 2:-2], 0.37, atol=5e-4)


def test_the_balanced_resolve_removes_the_pattern_beside_a_depth_edge(offscreen, gl):
    # Beside the edge the taps across it take no part: the plain weights then miss the phases
    # of the rejected taps and leave the pattern (up to 0.018 here, 1e-4 balanced);
    # balance = true takes the tap 4 pixels on in their place (same phase), so the pattern
    # averages out up to the edge (all but the image's 3-pixel border, where taps are clamped).
    depth, normal, near = _two_planes()
    ao = 0.37 + _pattern(depth.shape)
    plain, _ = _run_resolve(offscreen, ao, depth, normal, CurvatureAO.Params(balance=False))
    balanced, _ = _run_resolve(offscreen, ao, depth, normal, CurvatureAO.Params(balance=True))
    inner = np.zeros(depth.shape, bool)
    inner[3:-3, 3:-3] = True
    edge = inner & (np.abs(np.arange(depth.shape[1]) - RESOLVE_SIZE[0] // 2 + 0.5) < 3)[None, :]
    np.testing.assert_allclose(balanced[inner], 0.37, atol=5e-4)
    assert np.abs(plain[edge] - 0.37).max() > 0.01
    # and it keeps the constant and the edge as the plain one does
    step, _ = _run_resolve(offscreen, np.where(near, 0.8, 0.1), depth, normal,
                           CurvatureAO.Params(balance=True))
    np.testing.assert_allclose(step[near], 0.8, atol=5e-4)
    np.testing.assert_allclose(step[~near], 0.1, atol=5e-4)
