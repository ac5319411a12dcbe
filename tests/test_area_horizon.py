"""Curvature AO's area estimator (``scale = area``, shaders/lib/area_horizon.glsl) against closed
forms and against the ray-traced reference of small scenes built here: the inside of a sphere,
a plane, the floor of a slot between fins, an orb's contact shadow, a rod beyond the radius in
front of a wall; and the presets that keep the earlier estimators."""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.effects.curvature_ao import MAX_OFFSET, CurvatureAO
from kurv.engine.params import Override
from kurv.engine.reference import perceptual
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.reference.reference_ao import ReferenceSettings, trace_occlusion
from kurv.engine.scene import stress
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile

SIZE = (320, 240)
INTERLEAVES = ("off", "2x2", "4x4")


def _render(render, scene, *settings, size=SIZE):
    overrides = [Override.parse(s) for s in ("curvature_ao.scale=area", *settings)]
    if not isinstance(scene, SceneFile):
        scene = SceneFile.load(scene, default_config())
    result = render(scene, exports=("ao_raw",), size=size, effect="curvature_ao",
                    overrides=overrides)
    return result.arrays["ao_raw"].astype(np.float64), result.camera


def _inner(ao, size=SIZE):
    """Pixels whose samples all stay on screen (and the resolve's taps with them)."""
    margin = int(MAX_OFFSET * min(size)) + 4
    return ao[margin:-margin, margin:-margin]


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
    assert CurvatureAO.Params().scale == "area"


@pytest.mark.parametrize("preset", ["radius", "paper"])
def test_the_area_knobs_leave_the_presets_untouched(render, preset):
    # The presets keep the earlier estimators bit for bit (checked against the build before
    # issue 19 on four scenes, docs/curvature-ao.md): none of the area estimator's parameters
    # reaches their shaders.
    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    settings = [f"curvature_ao.{k}={v}" for k, v in CurvatureAO.presets[preset].items()]
    knobs = ["curvature_ao.azimuths=3", "curvature_ao.distances=3", "curvature_ao.reach=1.2",
             "curvature_ao.levels=2", "curvature_ao.interleave=off", "curvature_ao.circle=mean",
             "curvature_ao.direct=false", "curvature_ao.cut=2", "curvature_ao.falloff=0.5"]
    plain = render(scene, exports=("ao_raw",), effect="curvature_ao",
                   overrides=[Override.parse(o) for o in settings])
    turned = render(scene, exports=("ao_raw",), effect="curvature_ao",
                    overrides=[Override.parse(o) for o in settings + knobs])
    assert plain.arrays["ao_raw"].max() > 0.05
    np.testing.assert_array_equal(plain.arrays["ao_raw"], turned.arrays["ao_raw"])


@pytest.mark.parametrize("interleave", INTERLEAVES)
@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_inside_of_a_sphere_is_exact(render, interleave, radius):
    # Every circle through the point and a point of the sphere tangent to it there is a great
    # circle: sin h = r / (2ρ) from every sample, whichever pyramid block it reads (its points
    # lie on the sphere), and every sample's own elevation lies below that horizon.
    ao, _ = _render(render, SCENES / "sphere_inside.toml", f"curvature_ao.radius={radius}",
                    f"curvature_ao.interleave={interleave}")
    inner = _inner(ao)
    exact = (radius / 2) ** 2
    assert abs(inner.mean() - exact) < 0.002
    assert np.mean(np.abs(inner - exact) <= 0.01) >= 0.99


@pytest.mark.parametrize("interleave", INTERLEAVES)
@pytest.mark.parametrize("scene", ["plane.toml", "sphere_outside.toml"])
def test_plane_and_convex_sphere_are_open(render, interleave, scene):
    # The pyramid holds points of the surface, not averages: a plane stays a plane.
    ao, _ = _render(render, SCENES / scene, "curvature_ao.radius=1",
                    f"curvature_ao.interleave={interleave}")
    assert ao.max() < 1e-4


def test_the_floor_of_a_slot_between_fins_is_occluded(render, tmp_path):
    # Fins half the radius apart (an eighth of it thick, as high as the radius): from a slot's
    # floor the fins on either side stand within r. The radius scale's 8 samples, at 0.75 r,
    # mostly land on the next slot's floor and leave it light; the area estimator's nearer
    # samples and their own elevations see the fins.
    built, scene, rays = _stress("fins-p0.5", tmp_path)
    radius = 1.0
    area, camera = _render(render, scene, f"curvature_ao.radius={radius}")
    before, _ = _render(render, scene, f"curvature_ao.radius={radius}",
                        "curvature_ao.scale=radius")
    hits = primary_hits(rays, camera, SIZE)
    slot = (hits.mask & (hits.normals[..., 1] > 0.999) & (hits.points[..., 1] < 1e-3)
            & (np.abs(hits.points[..., 2]) < 2.0))  # the slots' floors, away from the ends
    assert slot.sum() > 200
    reference = trace_occlusion(rays, hits, ReferenceSettings(radius=radius, spp=64), workers=1)
    truth = reference[slot].mean()
    assert truth > 0.4
    assert area[slot].mean() > before[slot].mean() + 0.05
    # Still well short of the truth (0.18 against 0.47 at 320x240; docs/curvature-ao.md, "The
    # area estimator": a side counts only up to its highest sample, and the fins' own faces,
    # which close the hemisphere from above, are seen by few of the sides).
    assert area[slot].mean() > 0.33 * truth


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
