"""GTAO (effects/gtao.py) on the analytic scenes, against the closed forms of the cosine-weighted
occlusion the ray-traced reference measures, and its denoiser against XeGTAO's filter.

The closed-form checks turn XeGTAO's heuristics off (`EXACT`: no radius multiplier, a hard cut
at the radius instead of the falloff ramp, final power 1) and take many steps, so what is left is
the estimator: the visible-arc integral over slices and the horizon search.

Seen from its centre, the inside of a sphere of radius ρ has its normal along every view ray, so
every slice holds the normal, and the horizon on both sides is the chord of length r, at
elevation asin(r / (2ρ)) above the tangent plane: the cosine-weighted visible arc is
1 - (r / (2ρ))², A = (r / (2ρ))², where HBAO's uniform horizon integral gives r / (2ρ).
"""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w
import trimesh
from ao_helpers import (
    GRAZING_PLANE,
    WIDE_FROM_CENTRE,
    frustum_margin,
    max_open_surface_occlusion,
    render_ao,
    view_rays,
)
from paths import SCENES

from kurv.effects import default_config, registry
from kurv.effects.gtao import R2, hilbert_index, noise_tile
from kurv.engine.params import Override, from_dict, specs
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile

EXPORTS = ("ao_raw", "ao", "depth", "normal")
EXACT = {"falloff": 0.0, "radius_multiplier": 1.0, "power": 1.0}
# tests/test_reference_ao.py's view of the box corner's floor next to the wall x = 0
FLOOR_BY_THE_WALL = Camera(eye=(1.8, 1.6, 2.0), target=(0.4, 0.0, 2.0), fov=60.0, near=0.1,
                           far=20.0)


def world_points(result) -> tuple[np.ndarray, np.ndarray]:
    """World positions and normals of the pixels, from the exported depth and normal."""
    size = result.image.shape[1::-1]
    view_points = view_rays(result.camera, size) * result.arrays["depth"][..., None]
    inverse = np.linalg.inv(np.array(result.camera.view_matrix().to_list()).T)
    points = view_points @ inverse[:3, :3].T + inverse[:3, 3]
    return points, result.arrays["normal"] @ inverse[:3, :3].T


@pytest.mark.parametrize("mode", ["horizon", "bitmask"])
@pytest.mark.parametrize("normals", ["gbuffer", "depth"])
@pytest.mark.parametrize("preset", ["low", "high", "ultra"])
def test_a_plane_is_open(render, mode, normals, preset):
    values = registry()["gtao"].presets[preset]
    assert max_open_surface_occlusion(render, "gtao", "plane.toml", radius=0.5, mode=mode,
                                      normals=normals, **values) < 0.005


@pytest.mark.parametrize("mode", ["horizon", "bitmask"])
def test_a_plane_at_a_grazing_angle_is_open(render, mode):
    # Samples on texel centres lie off the slice; their elevation is measured against the
    # tangent plane, so the plane stays open where XeGTAO's view-vector cosine would not.
    assert max_open_surface_occlusion(render, "gtao", "plane.toml", GRAZING_PLANE, radius=0.5,
                                      mode=mode) < 0.005


def test_one_slice_leaves_slopes_open(render):
    # XeGTAO divides by the slice count; its single slice would darken a 70 degree slope by up
    # to 66 %: the open-hemisphere normalisation keeps it at 0.
    assert max_open_surface_occlusion(render, "gtao", "plane.toml", GRAZING_PLANE, radius=0.5,
                                      slices=1, steps=2, power=1.0) < 0.005


def _ball_in_view(radius):
    # Pixels whose whole ball of influence is on the screen (seen from the sphere's centre it
    # subtends asin(r / rho)); elsewhere slices leave the screen before the horizon.
    return frustum_margin(WIDE_FROM_CENTRE, (320, 240)) > radius


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_inside_of_a_sphere_is_the_cosine_weighted_occlusion(render, radius):
    cosine, uniform = (radius / 2) ** 2, radius / 2  # rho = 1
    inside = _ball_in_view(radius)
    assert inside.sum() > 5000
    result = render_ao(render, "sphere_inside.toml", "gtao", EXPORTS, camera=WIDE_FROM_CENTRE,
                       radius=radius, steps=32, **EXACT)
    a = result.arrays["ao_raw"][inside]
    # The farthest of 32 samples below r lies on average 1.5 % short of it.
    assert np.abs(a - cosine).max() < 0.01
    assert np.abs(a - uniform).min() > 0.1  # not HBAO's uniform r / (2 rho)


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_thick_bitmask_inside_of_a_sphere(render, radius):
    # Slabs deeper than the ball fill everything below the horizon, as the height field does;
    # the sector grid's shift makes the sector count unbiased.
    inside = _ball_in_view(radius)
    result = render_ao(render, "sphere_inside.toml", "gtao", EXPORTS, camera=WIDE_FROM_CENTRE,
                       radius=radius, steps=32, mode="bitmask", thickness=10.0, **EXACT)
    a = result.arrays["ao_raw"][inside]
    assert abs(a.mean() - (radius / 2) ** 2) < 0.005
    assert np.abs(a - (radius / 2) ** 2).max() < 0.015


def half_space_wall(d, radius):
    """Cosine-weighted occlusion of a floor point at distance d from a wall standing beyond r
    (tests/test_reference_ao.py): (acos a - a sqrt(1 - a²)) / π, a = d / r."""
    a = np.clip(np.asarray(d) / radius, 0.0, 1.0)
    return (np.arccos(a) - a * np.sqrt(1 - a * a)) / np.pi


@pytest.mark.parametrize("radius", [0.5, 1.0])
@pytest.mark.parametrize("mode, near_wall, beyond", [("horizon", 0.035, 0.02),
                                                     ("bitmask", 0.035, 0.03)])
def test_box_corner_floor_is_the_half_space_occlusion(render, radius, mode, near_wall, beyond):
    result = render_ao(render, "box_corner.toml", "gtao", EXPORTS, camera=FLOOR_BY_THE_WALL,
                       radius=radius, slices=16, steps=32, mode=mode, thickness=100.0, **EXACT)
    points, normals = world_points(result)
    z = points[..., 2]
    # the floor, away from the other wall (z = 0) and the far edge (z = 4) by more than r
    floor = ((result.arrays["depth"] > 0) & (normals[..., 1] > 0.999) & (z > radius + 0.02)
             & (z < 4 - radius))
    d = points[..., 0][floor]
    error = result.arrays["ao_raw"][floor] - half_space_wall(d, radius)
    assert np.count_nonzero(d < 0.9 * radius) > 1000
    assert abs(error.mean()) < 0.005
    # Everything below a horizon counts: slices running nearly along the wall find its points
    # within r although their lowest directions meet it farther away, so near the wall the
    # height field counts a little more than the radius-limited occlusion.
    assert np.abs(error).max() < near_wall
    assert np.abs(error[d > 0.3 * radius]).max() < beyond


def write_plate_scene(folder, gap: float, height: float):
    """A floor y = 0 and a plate of no thickness standing off it: z = 0, |x| <= 3,
    gap <= y <= gap + height, facing a camera above the floor in front of it (+z)."""

    def quad(vertices, normal):
        mesh = trimesh.Trimesh(np.array(vertices, float), [[0, 1, 2], [0, 2, 3]], process=False)
        mesh.vertex_normals = np.tile(normal, (4, 1))
        return mesh

    top = gap + height
    scene = trimesh.Scene()
    scene.add_geometry(quad([[-4, 0, -4], [-4, 0, 4], [4, 0, 4], [4, 0, -4]], [0, 1, 0]),
                       geom_name="floor")
    scene.add_geometry(quad([[-3, gap, 0], [3, gap, 0], [3, top, 0], [-3, top, 0]], [0, 0, 1]),
                       geom_name="plate")
    (folder / "plate.glb").write_bytes(scene.export(file_type="glb", include_normals=True))
    camera = {"eye": [0.0, 2.0, 3.0], "target": [0.0, 0.2, 0.3], "fov": 50.0, "near": 0.1,
              "far": 20.0}
    path = folder / "plate.toml"
    path.write_text(tomli_w.dumps({"model": "plate.glb", "size": [320, 240], "camera": camera}))
    return path


def occlusion_behind(z, radius, low, high, n=40_000):
    """Cosine-weighted fraction of the hemisphere of the floor point (0, 0, z) whose rays meet
    the plane z = 0 within `radius` between heights `low` and `high` (and |x| <= 3).

    Malley's method on a Fibonacci lattice of the unit disk: directions
    (ρ cos φ, sqrt(1 - ρ²), ρ sin φ) with ρ² uniform are cosine-distributed about +y.
    """
    i = np.arange(n) + 0.5
    rho, phi = np.sqrt(i / n), i * np.pi * (3 - np.sqrt(5))
    w = np.stack([rho * np.cos(phi), np.sqrt(1 - rho**2), rho * np.sin(phi)], axis=-1)
    towards = w[:, 2] < 0
    t = np.where(towards, z / np.maximum(-w[:, 2], 1e-12), np.inf)
    y, x = t * w[:, 1], t * w[:, 0]
    return np.mean(towards & (t <= radius) & (y >= low) & (y <= high) & (np.abs(x) <= 3))


def test_bitmask_lets_the_light_under_a_thin_plate_through(render, tmp_path):
    gap, height, radius = 0.3, 0.5, 1.0
    scene = SceneFile.load(write_plate_scene(tmp_path, gap, height), default_config())
    params = dict(radius=radius, slices=9, steps=32, **EXACT)
    plain = render_ao(render, scene, "gtao", EXPORTS, **params)
    thin = render_ao(render, scene, "gtao", EXPORTS, mode="bitmask", thickness=0.05, **params)
    points, normals = world_points(plain)
    floor = ((plain.arrays["depth"] > 0) & (normals[..., 1] > 0.999)
             & (np.abs(points[..., 0]) < 1.5))
    for z in (0.1, 0.2, 0.3):
        near = floor & (np.abs(points[..., 2] - z) < 0.02)
        assert near.sum() > 200
        plate = occlusion_behind(z, radius, gap, gap + height)  # the truth
        wall = occlusion_behind(z, radius, 0.0, gap + height)  # the depth buffer's height field
        assert wall - plate > 0.14
        # GTAO takes everything below the plate's top for solid, the gap under it too ...
        assert abs(plain.arrays["ao_raw"][near].mean() - wall) < 0.03
        # ... the bitmask marks only the sectors of the plate's slabs: light under it gets in.
        assert abs(thin.arrays["ao_raw"][near].mean() - plate) < 0.06


def depth_edges(depth: np.ndarray) -> np.ndarray:
    """XeGTAO_CalculateEdges on an exported depth image (row 0 at the top): per pixel the
    weights to the left, right, top and bottom neighbour (clamped at the borders)."""
    p = np.pad(depth, 1, mode="edge")
    d = depth
    e = np.stack([p[1:-1, :-2], p[1:-1, 2:], p[:-2, 1:-1], p[2:, 1:-1]], axis=-1) - d[..., None]
    slope_lr = (e[..., 1] - e[..., 0]) * 0.5
    slope_tb = (e[..., 3] - e[..., 2]) * 0.5
    adjusted = e + np.stack([slope_lr, -slope_lr, slope_tb, -slope_tb], axis=-1)
    e = np.minimum(np.abs(e), np.abs(adjusted))
    with np.errstate(divide="ignore", invalid="ignore"):
        edges = np.clip(1.25 - e / (d[..., None] * 0.011), 0.0, 1.0)
    return np.where(d[..., None] > 0, edges, 0.0)


def xegtao_denoise(ao: np.ndarray, edges: np.ndarray, beta: float) -> np.ndarray:
    """One pass of XeGTAO_Denoise written out in numpy (row 0 at the top)."""
    pe = np.pad(edges, ((1, 1), (1, 1), (0, 0)), mode="edge")
    pa = np.pad(ao, 1, mode="edge")
    left, right, top, bottom = pe[1:-1, :-2], pe[1:-1, 2:], pe[:-2, 1:-1], pe[2:, 1:-1]
    c = edges * np.stack([left[..., 1], right[..., 0], top[..., 3], bottom[..., 2]], axis=-1)
    c = np.clip(c + (np.clip(1.5 - c.sum(-1), 0, 1) / 1.5 * 0.5)[..., None], 0, 1)
    diagonal = 0.425
    w_tl = diagonal * (c[..., 0] * left[..., 2] + c[..., 2] * top[..., 0])
    w_tr = diagonal * (c[..., 2] * top[..., 1] + c[..., 1] * right[..., 2])
    w_bl = diagonal * (c[..., 3] * bottom[..., 0] + c[..., 0] * left[..., 3])
    w_br = diagonal * (c[..., 1] * right[..., 3] + c[..., 3] * bottom[..., 1])
    taps = [(beta, pa[1:-1, 1:-1]), (c[..., 0], pa[1:-1, :-2]), (c[..., 1], pa[1:-1, 2:]),
            (c[..., 2], pa[:-2, 1:-1]), (c[..., 3], pa[2:, 1:-1]), (w_tl, pa[:-2, :-2]),
            (w_tr, pa[:-2, 2:]), (w_bl, pa[2:, :-2]), (w_br, pa[2:, 2:])]
    total = sum(w * a for w, a in taps)
    weight = sum(np.broadcast_to(w, ao.shape) for w, _ in taps)
    return np.clip(total / weight, 0, 1)


@pytest.mark.parametrize("passes", [1, 2, 3])
def test_denoiser_is_xegtaos_filter(render, passes):
    result = render_ao(render, "box_corner.toml", "gtao", EXPORTS, blur=True,
                       denoise_passes=passes)
    depth = result.arrays["depth"]
    edges = np.round(depth_edges(depth) * 255) / 255  # stored as RGBA8
    ao = result.arrays["ao_raw"]
    for i in range(passes):
        beta = 1.2 if i == passes - 1 else 1.2 / 5
        ao = np.where(depth > 0, xegtao_denoise(ao, edges, beta), 0.0).astype(np.float16)
    np.testing.assert_allclose(result.arrays["ao"], ao, atol=2e-3)
    assert not np.array_equal(result.arrays["ao"], result.arrays["ao_raw"])


def test_denoiser_removes_most_of_the_noise(render):
    # The default preset's noise on the floor by the wall: the scatter of A about its mean at
    # each distance from the wall (the closed form's level there, less the estimator's bias).
    radius = 1.0
    scatter = {}
    for blur in (False, True):
        result = render_ao(render, "box_corner.toml", "gtao", EXPORTS, camera=FLOOR_BY_THE_WALL,
                           radius=radius, blur=blur)
        points, normals = world_points(result)
        z = points[..., 2]
        floor = ((result.arrays["depth"] > 0) & (normals[..., 1] > 0.999)
                 & (z > radius + 0.1) & (z < 4 - radius - 0.1))
        d, a = points[..., 0][floor], result.arrays["ao"][floor]
        bins = np.floor(d / (0.02 * radius)).astype(int)
        means = np.bincount(bins, a) / np.maximum(np.bincount(bins), 1)
        scatter[blur] = np.sqrt(np.mean((a - means[bins]) ** 2))
    assert scatter[False] > 0.01
    assert scatter[True] < 0.5 * scatter[False]


def test_presets_are_xegtaos_quality_levels():
    cls = registry()["gtao"]
    levels = {"low": (1, 2), "medium": (2, 2), "high": (3, 3), "ultra": (9, 3)}
    assert {name: (v["slices"], v["steps"]) for name, v in cls.presets.items()} == levels
    default = cls.Params()
    assert (default.slices, default.steps) == levels["high"]
    for values in cls.presets.values():
        from_dict(cls.Params, values)  # valid


def test_noise_is_the_r2_sequence_along_a_hilbert_curve():
    y, x = np.mgrid[0:64, 0:64]
    index = hilbert_index(x, y)
    assert np.array_equal(np.sort(index.ravel()), np.arange(64 * 64))
    order = np.argsort(index.ravel())
    steps = np.abs(np.diff(x.ravel()[order])) + np.abs(np.diff(y.ravel()[order]))
    assert np.all(steps == 1)  # consecutive indices are neighbouring pixels
    tile = noise_tile()
    assert tile.shape == (64, 64, 3)
    i = index[5, 7]
    np.testing.assert_allclose(tile[5, 7], np.mod(0.5 + i * np.array(R2), 1.0), atol=1e-6)


def test_variants_are_cached(render, offscreen):
    shaders = offscreen.rc.shaders
    render_ao(render, "box_corner.toml", "gtao")
    count = shaders.cached
    render_ao(render, "box_corner.toml", "gtao", radius=0.3, falloff=0.2, thickness=0.4)
    assert shaders.cached == count  # uniforms only
    render_ao(render, "box_corner.toml", "gtao", mode="bitmask", slices=5, steps=7)
    assert shaders.cached == count + 1
    render_ao(render, "box_corner.toml", "gtao", mode="bitmask", slices=5, steps=7, thickness=1.0)
    assert shaders.cached == count + 1


def test_every_parameter_reaches_scene_files_and_set(tmp_path):
    # as ao_helpers.check_params_reach, with the string choices and a default of 0
    cls = registry()["gtao"]
    changed = {}
    for s in specs(cls.Params):
        if s.choices:
            changed[s.name] = next(c for c in s.choices if c != s.default)
        elif s.kind is bool:
            changed[s.name] = not s.default
        elif s.kind is int:
            changed[s.name] = s.default + 1 if s.default < s.hi else s.default - 1
        else:
            half = s.default * 0.5  # the radius's default 0 (the frame's) becomes 1 world unit
            changed[s.name] = (half if half != s.default and half >= s.lo
                               else s.hi if s.hi is not None else s.default + 1.0)
    table = {"model": str(SCENES / "assets/analytic/plane.glb"), "effect": "gtao",
             "params": {"gtao": changed}}
    path = tmp_path / "gtao.toml"
    path.write_text(tomli_w.dumps(table))
    from_file = SceneFile.load(path, default_config()).config.of("gtao")
    from_cli = cls.Params()
    for name, value in changed.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        from_cli = Override.parse(f"gtao.{name}={text}").apply(from_cli)
    for name, value in changed.items():
        assert getattr(from_file, name) == value, name
        assert getattr(from_cli, name) == value, name
