"""The quality suite's parts: the perceptual measures on constructed images, the tune/check split,
the stress scenes' geometry and two of their references against known values (issue 19).

No GL: the measures are numpy, the references Embree.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kurv.benchmarks import quality_cases
from kurv.engine.reference import perceptual
from kurv.engine.reference.raytrace import Triangles
from kurv.engine.reference.reference_ao import ReferenceSettings, compute_reference
from kurv.engine.scene import stress
from kurv.engine.scene.camera import Camera

H, W = 240, 320
Y, X = np.mgrid[0:H, 0:W]
GEOMETRY = np.ones((H, W), bool)
SMOOTH = 0.2 + 0.1 * np.sin(X / 40.0) * np.cos(Y / 50.0)  # a reference without hard edges
DISC = (X - 160) ** 2 + (Y - 120) ** 2 < 60 ** 2  # a silhouette 60 pixels in radius


def _noisy(values: np.ndarray, spp: int, seed: int) -> np.ndarray:
    """`values` with the binomial noise of a `spp`-ray reference."""
    rng = np.random.default_rng(seed)
    return np.clip(values + rng.normal(0, np.sqrt(values * (1 - values) / spp)), 0, 1)


# -- echo ------------------------------------------------------------------------------------


@pytest.mark.parametrize("contrast", [0.1, 0.2])
def test_echo_scores_a_shifted_silhouette_step(contrast):
    """A disc's outline stamped as a step of `contrast` onto a smooth surface (the offset disc
    of a silhouette echo): contrast x length / width is 0.118 and 0.236; the measure keeps
    about half of the first and two thirds of the second (the floor and the reference's noise
    take the rest)."""
    reference = _noisy(SMOOTH, 64, 1)
    estimate = SMOOTH + contrast * DISC
    score = perceptual.echo(estimate, reference, GEOMETRY, GEOMETRY)
    ideal = contrast * 2 * np.pi * 60 / W
    assert 0.4 * ideal < score < 1.05 * ideal


@pytest.mark.parametrize("sigma", [0.02, 0.05, 0.1])
def test_echo_ignores_zero_mean_grain(sigma):
    reference = _noisy(SMOOTH, 64, 2)
    grain = np.random.default_rng(3).normal(0, sigma, SMOOTH.shape)
    assert perceptual.echo(np.clip(SMOOTH + grain, 0, 1), reference, GEOMETRY, GEOMETRY) \
        < 0.002


@pytest.mark.parametrize("offset", [0, 1, 2])
def test_echo_ignores_a_crease_the_reference_has(offset):
    """The reference has a step of 0.2 along a line and along a circle (a crease, a contact);
    the estimate has it too, up to `offset` pixels off."""
    step = 0.2 * (X > 150) + 0.15 * DISC
    reference = _noisy(np.clip(SMOOTH + step, 0, 1), 64, 4)
    moved = 0.2 * (X > 150 + offset) + 0.15 * DISC
    assert perceptual.echo(np.clip(SMOOTH + moved, 0, 1), reference, GEOMETRY,
                           GEOMETRY) < 0.002


def test_echo_counts_only_the_scored_pixels():
    reference = _noisy(SMOOTH, 64, 5)
    estimate = SMOOTH + 0.2 * DISC
    left = X < 160
    full = perceptual.echo(estimate, reference, GEOMETRY, GEOMETRY)
    half = perceptual.echo(estimate, reference, GEOMETRY, left)
    assert 0.35 * full < half < 0.65 * full
    assert perceptual.echo(estimate, reference, GEOMETRY, np.zeros_like(GEOMETRY)) is None


# -- FLIP ------------------------------------------------------------------------------------


def test_flip_of_identical_images_is_zero_and_grows_with_the_error():
    assert perceptual.flip(SMOOTH, SMOOTH, GEOMETRY) == 0.0
    small = perceptual.flip(SMOOTH + 0.02, SMOOTH, GEOMETRY)
    large = perceptual.flip(SMOOTH + 0.1, SMOOTH, GEOMETRY)
    assert 0 < small < large < 1
    assert perceptual.flip(SMOOTH, SMOOTH, np.zeros_like(GEOMETRY)) is None


# -- contact-shadow symmetry -------------------------------------------------------------------


def _floor_points(extent: float = 2.0) -> np.ndarray:
    """A (H, W, 3) grid of points on the floor y = 0, x and z in [-extent, extent]."""
    xs = np.linspace(-extent, extent, W)
    zs = np.linspace(-extent * H / W, extent * H / W, H)
    x, z = np.meshgrid(xs, zs)
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def _shadow(points: np.ndarray, lobes: int = 0, depth: float = 0.0) -> np.ndarray:
    d = np.hypot(points[..., 0], points[..., 2])
    angle = np.arctan2(points[..., 2], points[..., 0])
    return 0.4 * np.exp(-d) * (1 + depth * np.cos(lobes * angle))


def test_symmetry_of_a_round_shadow_is_zero():
    points = _floor_points()
    result = perceptual.contact_symmetry(_shadow(points), points, GEOMETRY, (0, 0, 0),
                                         (0, 1, 0), distance=1.0, width=0.1)
    assert result is not None and result["sectors"] == 48
    assert result["mean"] == pytest.approx(0.4 * np.exp(-1.0), rel=0.01)
    assert result["spread"] < 0.03


def test_symmetry_of_an_eight_lobed_flower_is_its_peak_to_peak():
    """A = 0.4 e^-d (1 + 0.3 cos 8 phi): 48 sectors, 6 per lobe, each averaging a sixth of a
    period (a factor sin(pi / 6) / (pi / 6) = 0.955), their centres at worst 30 degrees of phase
    from a lobe's peak (cos 30 = 0.866): the peak-to-peak is 0.50 to 0.57 of the mean, the
    ideal 0.6."""
    points = _floor_points()
    result = perceptual.contact_symmetry(_shadow(points, 8, 0.3), points, GEOMETRY, (0, 0, 0),
                                         (0, 1, 0), distance=1.0, width=0.1)
    assert result is not None
    assert 0.48 < result["spread"] < 0.6
    assert result["spread"] > 0.15  # far outside the target


def test_symmetry_needs_the_ring_on_screen():
    points = _floor_points(extent=0.5)  # the ring at distance 1 lies off the grid
    assert perceptual.contact_symmetry(_shadow(points), points, GEOMETRY, (0, 0, 0), (0, 1, 0),
                                       distance=1.0, width=0.1) is None


# -- the split ---------------------------------------------------------------------------------


def test_split_is_deterministic_and_both_sets_hold_stress_and_model_cases():
    first, second = quality_cases.cases(), quality_cases.cases()
    assert [(c.name, c.source.set) for c in first] == [(c.name, c.source.set) for c in second]
    for which in quality_cases.SETS:
        chosen = quality_cases.cases(which)
        assert {c.source.kind for c in chosen} == {"stress", "model"}
        assert all(c.source.set == which for c in chosen)
    assert len(quality_cases.cases("tune")) + len(quality_cases.cases("check")) == len(first)


def test_split_keeps_a_source_and_a_model_group_together():
    sets_of: dict[str, set[str]] = {}
    for c in quality_cases.cases():
        sets_of.setdefault(c.source.group, set()).add(c.source.set)
    assert all(len(s) == 1 for s in sets_of.values())  # every radius, scene and copy
    scales = {c.scale for c in quality_cases.cases() if c.source.name == "scene/default"}
    assert scales == set(quality_cases.RADIUS_SCALES)


def test_split_rule_values():
    """The rule of docs/quality.md, spelled out: models by the salted hash of their group,
    stress instances alternating within their family."""
    assert quality_cases.model_group(Path("assets/sponza/sponza_s_lod4.glb")) \
        == "sponzaslod4"
    assert quality_cases.model_set("dragon") == "check"
    assert quality_cases.model_set("sponzaslod4") == "tune"
    by_family: dict[str, list[str]] = {}
    for s in quality_cases.stress_sources():
        by_family.setdefault(stress.scene(s.stress).family, []).append(s.set)
    for family, sets in by_family.items():
        assert sets == [quality_cases.SETS[i % 2] for i in range(len(sets))], family
        assert len(set(sets)) == 2, family  # every failure class in both sets
    groups = {s.group for s in quality_cases.model_sources()}
    check = sum(quality_cases.model_set(g) == "check" for g in groups)
    assert abs(2 * check - len(groups)) <= 1  # the salt balances the repository's models


# -- the stress scenes' geometry -----------------------------------------------------------------


def _vertices(scene: stress.StressScene, prefix: str) -> np.ndarray:
    return np.concatenate([np.asarray(m.vertices) for m in scene.meshes
                           if m.metadata["name"].startswith(prefix)])


@pytest.mark.parametrize("pitch", stress.FAMILIES["fins"][1])
def test_fins_pitch_and_gap(pitch):
    scene = stress.fins(pitch)
    centres = sorted(np.asarray(m.vertices)[:, 0].mean() for m in scene.meshes
                     if m.metadata["name"].startswith("fin"))
    assert np.allclose(np.diff(centres), pitch)
    fin = _vertices(scene, "fin0")
    thickness = fin[:, 0].max() - fin[:, 0].min()
    assert thickness == pytest.approx(pitch / 4)
    assert scene.facts["gap"] == pytest.approx(pitch - thickness)
    assert fin[:, 1].min() == 0 and fin[:, 1].max() == pytest.approx(1.0)


def test_gaps_of_the_plate_orb_rings_recess_and_rod():
    for gap in stress.FAMILIES["plate"][1]:
        assert _vertices(stress.plate(gap), "plate")[:, 1].min() == pytest.approx(gap)
    for gap in stress.FAMILIES["orb"][1]:
        orb = _vertices(stress.orb(gap), "orb")
        assert orb[:, 1].min() == pytest.approx(gap, abs=1e-9)
        assert np.linalg.norm(orb - [0, 0.5 + gap, 0], axis=1) == pytest.approx(0.5)
    for proud in stress.FAMILIES["rings"][1]:
        ring = _vertices(stress.rings(proud), "ring0")
        assert np.hypot(ring[:, 0], ring[:, 2]).max() - 1.5 == pytest.approx(proud)
    for depth in stress.FAMILIES["recess"][1]:
        assert _vertices(stress.recess(depth), "lid")[:, 1].max() == pytest.approx(2.0 - depth)
    for distance in stress.FAMILIES["rod"][1]:
        rod = _vertices(stress.rod(distance), "rod")
        assert rod[:, 2].mean() == pytest.approx(distance, abs=1e-9)
        assert rod[:, 2].min() == pytest.approx(distance - 0.1)


def test_stress_scenes_have_unit_normals_agreeing_with_their_winding():
    for scene in stress.all_scenes():
        for mesh in scene.meshes:
            n = np.asarray(mesh.vertex_normals)
            assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
            v = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
            cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
            assert (np.einsum("ij,ij->i", cross, n[mesh.faces].mean(axis=1)) > 0).all(), \
                (scene.name, mesh.metadata["name"])


def test_write_scene_gives_a_scene_file_kurv_reads(tmp_path):
    from kurv.effects import default_config
    from kurv.engine.scene.scene_file import SceneFile

    path = stress.write_scene(stress.orb(0.05), tmp_path)
    loaded = SceneFile.load(path, default_config())
    assert loaded.model == tmp_path / "orb-g0.05.glb" and loaded.model.is_file()
    assert loaded.camera is not None and tuple(loaded.camera["up"]) == (0.0, 0.0, -1.0)


# -- references of two stress scenes against known values ------------------------------------------


def _reference(scene: stress.StressScene, size=(160, 120), spp=128, radius=1.0):
    vertices, faces, offset = [], [], 0
    for mesh in scene.meshes:
        vertices.append(np.asarray(mesh.vertices, np.float32))
        faces.append(np.asarray(mesh.faces) + offset)
        offset += len(mesh.vertices)
    triangles = Triangles(np.concatenate(vertices), np.concatenate(faces).astype(np.int32))
    camera = Camera(**{k: tuple(v) if isinstance(v, list) else v
                       for k, v in scene.camera.items()})
    return compute_reference(triangles, camera, size, ReferenceSettings(radius, spp))


def slot_floor_occlusion(offset: np.ndarray, gap: float, height: float,
                         radius: float, n: int = 1000) -> np.ndarray:
    """Cosine-weighted occlusion within `radius` of a point on the floor of an infinitely long
    slot `gap` wide between walls `height` tall, `offset` from its middle: by Malley's method a
    direction is (x, sqrt(1 - x^2 - y^2), y) for (x, y) uniform on the unit disk (x across the
    slot); it meets the wall x = a (a = gap / 2 - offset on the side x > 0) after t = a / |x|
    and is blocked when t <= radius and the height t cos(theta) <= height. Midpoint rule on an
    n x n grid over the disk."""
    u = (np.arange(n) + 0.5) / n * 2 - 1
    x, y = np.meshgrid(u, u)
    inside = x * x + y * y < 1
    x, cos = x[inside], np.sqrt(1 - x[inside] ** 2 - y[inside] ** 2)
    out = []
    for o in np.atleast_1d(offset):
        a = np.where(x > 0, gap / 2 - o, gap / 2 + o)
        t = a / np.maximum(np.abs(x), 1e-12)
        out.append(np.mean((t <= radius) & (t * cos <= height)))
    return np.array(out)


def test_reference_on_the_floor_of_a_slot_between_fins():
    """fins-p0.5: slots 0.375 wide between fins 1 tall; at r = 1 the slot floor's occlusion is
    the closed form above (0.76 in the middle), on average within 3 standard errors."""
    scene = stress.fins(0.5)
    ref = _reference(scene)
    points = ref.hits.points
    gap = scene.facts["gap"]
    # the floor between the fins (at x = +-0.25, +-0.75, ..., +-2.75), 1.5 from their ends
    floor = (ref.hits.mask & (np.abs(points[..., 1]) < 1e-4) & (np.abs(points[..., 0]) < 2.6)
             & (np.abs(points[..., 2]) < 1.5))
    offset = points[..., 0] - np.round(points[..., 0] / 0.5) * 0.5  # from the slot's middle
    middle = floor & (np.abs(offset) < gap / 2 - 0.02)
    assert middle.sum() > 50
    table = np.linspace(-gap / 2, gap / 2, 41)  # the closed form is smooth in the offset
    exact = np.interp(offset[middle], table, slot_floor_occlusion(table, gap, 1.0, 1.0))
    measured = ref.ao[middle]
    assert exact.min() > 0.4  # the floor of a deep slot is occluded
    se = np.sqrt(np.mean(exact * (1 - exact)) / 128 / middle.sum())
    assert abs(measured.mean() - exact.mean()) < 3 * se + 0.005


def test_reference_on_a_wall_beyond_the_radius_of_a_rod_is_open():
    """rod-s1.5: the rod's surface is 1.4 from the wall, so at r = 1 no ray from the wall reaches
    it (and at r = 3 the wall behind the rod is occluded)."""
    scene = stress.rod(1.5)
    near = _reference(scene)
    wall = near.hits.mask & (np.abs(near.hits.points[..., 2]) < 1e-4)
    assert wall.sum() > 5000
    assert near.ao[wall].max() == 0.0
    far = _reference(scene, radius=3.0)
    behind = wall & (np.abs(far.hits.points[..., 0]) < 0.2)
    assert far.ao[behind].mean() > 0.02


# -- the suite on one case (GL) -------------------------------------------------------------------


def test_suite_scores_one_stress_case(offscreen, gl, tmp_path):
    """rod-s1 at 1x: `none` scores the reference's mean as MAE (its bias is minus that), GTAO
    as used (denoised) differs from its raw image, and the row of the contact sheet has a tile
    per effect after the reference's."""
    from kurv.benchmarks import quality_suite
    from kurv.effects import registry
    from kurv.tools.variants import parse_variants

    case = next(c for c in quality_cases.cases() if c.name == "stress/rod-s1@1x")
    variants = parse_variants("gtao,none", registry())
    options = {"size": (96, 72), "spp": 32, "temporal": 0, "workers": 1}
    entry, row = quality_suite.case_scores(offscreen, case, variants, options, tmp_path)
    assert entry["set"] == "check" and entry["radius"] == 1.0 and entry["pixels"] > 1000
    none = entry["effects"]["none"]
    assert none["mae"] == pytest.approx(entry["reference_mean"], abs=1e-6)
    assert none["bias"] == pytest.approx(-entry["reference_mean"], abs=1e-6)
    assert none["used"]["mae"] == none["mae"] and none["flip"] is None
    gtao = entry["effects"]["gtao"]
    assert gtao["used"]["mae"] != gtao["mae"]  # the denoiser ran
    assert 0 < gtao["used"]["flip"] < 1 and 0 < none["used"]["flip"] < 1
    assert row.shape == (quality_suite.TILE[1], 3 * quality_suite.TILE[0], 3)


def test_suite_renders_a_variants_frame_settings_as_used_too(offscreen, gl, tmp_path):
    """Curvature AO has no blur by default, so its image as used is its raw image, also for a
    variant that sets a frame setting (ao_resolution = half), whose raw and used images both
    run at half resolution (the used one was once rendered at full resolution)."""
    from kurv.benchmarks import quality_suite
    from kurv.effects import registry
    from kurv.tools.variants import parse_variants

    case = next(c for c in quality_cases.cases() if c.name == "stress/rod-s1@1x")
    variants = parse_variants("curvature_ao,curvature_ao[ao_resolution=half]", registry())
    options = {"size": (96, 72), "spp": 32, "temporal": 0, "workers": 1}
    entry, _ = quality_suite.case_scores(offscreen, case, variants, options, tmp_path)
    full, half = (entry["effects"][v.name] for v in variants)
    assert full["mae"] != half["mae"]
    for scores in (full, half):
        assert scores["used"]["mae"] == pytest.approx(scores["mae"], abs=1e-6)


def test_suite_refuses_bad_options_in_one_line(capsys):
    from kurv.benchmarks import quality_suite

    assert quality_suite.main(["--radii", "1,-2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("kurv: --radii:")


def test_the_third_studys_gate():
    # benchmarks/quality_totals.py --gate third: at or below the baseline's mean MAE (G1), as
    # many cases at or below GTAO high (G2), an echo not above (G3), the first orb round at 1x
    # and at 3x not less round than the baseline (G4); ties pass, unlike the second study's.
    from kurv.benchmarks.quality_totals import gate, gate_third

    base = {"mae": 0.0464, "le_gtao": 30, "echo": 0.0058,
            "orbs": {"stress/orb-g0.05@1x": 0.114, "stress/orb-g0.05@3x": 0.506}}
    assert gate_third(dict(base), base) == []
    assert gate(dict(base), base) == ["G1", "G2"]
    worse = {"mae": 0.0465, "le_gtao": 29, "echo": 0.0059,
             "orbs": {"stress/orb-g0.05@1x": 0.114, "stress/orb-g0.05@3x": 0.507}}
    assert gate_third(worse, base) == ["G1", "G2", "G3", "G4"]
    square = dict(base, orbs={"stress/orb-g0.05@1x": 0.15, "stress/orb-g0.05@3x": 0.1})
    assert gate_third(square, base) == ["G4"]


def test_the_fourth_studys_gate():
    # benchmarks/quality_totals.py --gate fourth (benchmarks/results/curvature-area4-gate.md):
    # a mean MAE at most 0.97x the baseline's (H1), as many cases within 1.15x of GTAO high
    # (H2), an echo not above (H3), the first orb under 0.15 at 1x and at 3x at most the
    # baseline's or 0.15, whichever is larger (H4).
    from kurv.benchmarks.quality_totals import gate_fourth

    base = {"mae": 0.0400, "le_115_gtao": 42, "echo": 0.0050,
            "orbs": {"stress/orb-g0.05@1x": 0.114, "stress/orb-g0.05@3x": 0.118}}
    assert gate_fourth(dict(base), base) == ["H1"]  # the default is not 3 % better than itself
    better = dict(base, mae=0.0388)  # 0.97 x 0.04, the bound itself
    assert gate_fourth(better, base) == []
    assert gate_fourth(dict(better, orbs={"stress/orb-g0.05@1x": 0.1,
                                          "stress/orb-g0.05@3x": 0.149}), base) == []
    worse = {"mae": 0.0389, "le_115_gtao": 41, "echo": 0.0051,
             "orbs": {"stress/orb-g0.05@1x": 0.15, "stress/orb-g0.05@3x": 0.1}}
    assert gate_fourth(worse, base) == ["H1", "H2", "H3", "H4"]
    flat = dict(better, orbs={"stress/orb-g0.05@1x": 0.1, "stress/orb-g0.05@3x": 0.151})
    assert gate_fourth(flat, base) == ["H4"]
    assert gate_fourth(flat, dict(base, orbs={"stress/orb-g0.05@3x": 0.2})) == []


def test_the_fifth_studys_gate():
    # benchmarks/quality_totals.py --gate fifth (benchmarks/results/curvature-area5-gate.md):
    # a mean MAE at or below GTAO high's (P1), at or below GTAO high's MAE on at least half of
    # the cases (P2), an echo not above the full-resolution baseline's (P3), the first orb under
    # 0.15 at 1x and at 3x at most the baseline's or 0.15, whichever is larger (P4). The values
    # are the tuning run's (curvature-area5-half-tune.md): the default, GTAO high and
    # `curvature_ao[ao_resolution=half]`, which passes by 3·10⁻⁴ in mean MAE.
    from kurv.benchmarks.quality_totals import gate_fifth

    base = {"cases": 51, "mae": 0.043470, "le_gtao": 33, "echo": 0.008877,
            "orbs": {"stress/orb-g0.05@0.3x": 0.05, "stress/orb-g0.05@1x": 0.0663,
                     "stress/orb-g0.05@3x": 0.1102}}
    gtao = {"cases": 51, "mae": 0.046183, "le_gtao": 51, "echo": 0.0540, "orbs": {}}
    half = {"cases": 51, "mae": 0.045865, "le_gtao": 29, "echo": 0.005008,
            "orbs": {"stress/orb-g0.05@1x": 0.1214, "stress/orb-g0.05@3x": 0.1165}}
    assert gate_fifth(half, base, gtao) == []
    bounds = dict(half, mae=0.046183, le_gtao=26, echo=0.008877,  # each bound itself passes
                  orbs={"stress/orb-g0.05@1x": 0.1499, "stress/orb-g0.05@3x": 0.15})
    assert gate_fifth(bounds, base, gtao) == []
    worse = {"cases": 51, "mae": 0.046184, "le_gtao": 25, "echo": 0.008878,
             "orbs": {"stress/orb-g0.05@1x": 0.15, "stress/orb-g0.05@3x": 0.1}}
    assert gate_fifth(worse, base, gtao) == ["P1", "P2", "P3", "P4"]
    flat = dict(half, orbs={"stress/orb-g0.05@1x": 0.1, "stress/orb-g0.05@3x": 0.151})
    assert gate_fifth(flat, base, gtao) == ["P4"]  # 3x: max(0.1102, 0.15) is the bound
    assert gate_fifth(flat, dict(base, orbs={"stress/orb-g0.05@3x": 0.2}), gtao) == []
    assert gate_fifth(dict(half, orbs={}), base, gtao) == ["P4"]  # no orb case: no pass


def test_the_fifth_gate_judges_only_the_half_resolution_variants(tmp_path, capsys):
    # The fifth study's candidates carry ao_resolution=half; curvature_ao[high] (full
    # resolution) in the same run gets no verdict, the half-resolution variant one.
    import json

    from kurv.benchmarks import quality_totals

    def scores(mae, echo):
        return {"mae": mae, "bias": -mae, "used_mae": mae, "used_flip": 0.1, "used_echo": echo}

    effects = {"curvature_ao": (0.040, 0.009), "curvature_ao[high]": (0.035, 0.007),
               "curvature_ao[ao_resolution=half]": (0.041, 0.005), "gtao": (0.045, 0.05),
               "hbao": (0.06, 0.003)}
    cases = [{"case": f"stress/orb-g0.05@{s}x", "set": "tune", "kind": "stress",
              "effects": {e: scores(m * s, echo) for e, (m, echo) in effects.items()},
              "symmetry": {e: {"spread": 0.1} for e in effects}} for s in (1, 3)]
    path = tmp_path / "headline.json"
    path.write_text(json.dumps({"size": [640, 480], "cases": cases}))
    assert quality_totals.main([str(path), "--baseline", "curvature_ao", "--gate", "fifth"]) == 0
    verdicts = {row.split("|")[1].strip(" `"): row.split("|")[-2].strip()
                for row in capsys.readouterr().out.splitlines()[2:]}
    assert verdicts == {"curvature_ao": "", "curvature_ao[high]": "",
                        "curvature_ao[ao_resolution=half]": "passes P1-P4", "gtao": "",
                        "hbao": ""}


def test_totals_read_a_headline_as_the_suite_json(tmp_path):
    # benchmarks/results/ keeps headline.json (the image as used flattened to used_mae,
    # used_flip, used_echo): quality_totals scores it as it scores the suite.json it came from.
    import json

    from kurv.benchmarks.quality_suite import headline
    from kurv.benchmarks.quality_totals import load, totals

    def scores(mae, flip, echo):
        return {"mae": mae, "bias": -mae, "ssim": 0.9, "artefact": 0.01, "echo": echo,
                "temporal": None, "used": {"mae": mae, "flip": flip, "echo": echo}}

    cases = [{"case": f"stress/fins-p0.5@{s}x", "set": "check", "kind": "stress",
              "effects": {"curvature_ao": scores(0.02 * s, 0.1 * s, 0.001),
                          "gtao": scores(0.025 * s, 0.09 * s, 0.01),
                          "hbao": scores(0.03 * s, 0.12 * s, 0.0)}} for s in (1, 3)]
    document = {"size": [320, 240], "cases": cases}
    suite, brief = tmp_path / "suite.json", tmp_path / "headline.json"
    suite.write_text(json.dumps(document))
    brief.write_text(json.dumps(headline(document)))
    from_suite = totals(*load([suite])[:2], "curvature_ao")
    from_headline = totals(*load([brief])[:2], "curvature_ao")
    assert from_headline == from_suite
    assert from_suite["le_gtao"] == 2 and from_suite["le_hbao"] == 2
