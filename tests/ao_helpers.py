"""Helpers for the AO effect tests: rendering with parameters, camera geometry per pixel."""

from __future__ import annotations

import numpy as np
import tomli_w
from paths import SCENES

from kurv.effects import default_config, registry
from kurv.effects.base import AOEffect
from kurv.engine.params import Override, specs
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile

# The inside of the unit sphere seen from its centre, wide enough that large kernels and balls of
# influence stay in view around the axis.
WIDE_FROM_CENTRE = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov=120.0, near=0.05,
                          far=4.0)
# plane.toml's plane 70 degrees from the view direction: depth changes 2.7 times faster than
# sideways, so points tested against texel-centre depths would self-occlude it.
GRAZING_PLANE = Camera(eye=(0.0, -4.0, 1.46), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0),
                       fov=45.0, near=0.1, far=20.0)


def render_ao(render, scene, effect, exports=("ao_raw",), camera=None, size=None, **params):
    """Render `scene` with AO `effect` and its parameters set through ``--set`` overrides."""
    overrides = [Override.parse(f"{effect}.{name}={_text(value)}")
                 for name, value in params.items()]
    return render(scene, exports=exports, effect=effect, overrides=overrides, camera=camera,
                  size=size)


def _text(value) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def view_rays(camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """View-space rays through the pixel centres, z = -1, shape (h, w, 3), row 0 at the top."""
    w, h = size
    tan = np.tan(np.radians(camera.fov) / 2)
    xs = (np.arange(w) + 0.5) / w * 2 - 1
    ys = 1 - (np.arange(h) + 0.5) / h * 2
    x, y = np.meshgrid(xs * tan * w / h, ys * tan)
    return np.stack([x, y, -np.ones_like(x)], axis=-1)


def frustum_margin(camera: Camera, size: tuple[int, int]) -> np.ndarray:
    """Per pixel, the sine of the angle between its ray and the nearest side of the frustum."""
    w, h = size
    tan = np.tan(np.radians(camera.fov) / 2)
    tan_x = tan * w / h
    rays = view_rays(camera, size)
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    inward = np.array([[-1, 0, -tan_x], [1, 0, -tan_x], [0, -1, -tan], [0, 1, -tan]])
    inward = inward / np.linalg.norm(inward, axis=1, keepdims=True)
    return np.min(rays @ inward.T, axis=-1)


def max_open_surface_occlusion(render, effect, scene, camera=None, **params) -> float:
    """The largest raw A on a surface that nothing occludes, away from its silhouettes.

    Returns the maximum over the pixels facing the camera (see `facing`); fails when there are
    too few of them for the check to mean anything.
    """
    result = render_ao(render, scene, effect, ("ao_raw", "depth", "normal"), camera=camera,
                       blur=False, **params)
    away_from_silhouette = facing(result)
    assert away_from_silhouette.sum() > 10000
    return float(result.arrays["ao_raw"][away_from_silhouette].max())


def facing(result, min_cos: float = 0.3) -> np.ndarray:
    """Geometry pixels whose normal is within acos(min_cos) of the view vector (no silhouettes)."""
    rays = view_rays(result.camera, result.image.shape[1::-1])
    rays /= np.linalg.norm(rays, axis=-1, keepdims=True)
    n = result.arrays["normal"]
    cos = -np.sum(n * rays, axis=-1) / np.maximum(np.linalg.norm(n, axis=-1), 1e-6)
    return (result.arrays["depth"] > 0) & (cos > min_cos)


def pixels_of(camera: Camera, size: tuple[int, int], points) -> np.ndarray:
    """(row, column) indices of the pixels that world `points` (n, 3) fall in."""
    w, h = size
    view = np.array(camera.view_matrix().to_list()).T  # glm is column-major
    proj = np.array(camera.projection(w / h).to_list()).T
    pts = np.c_[np.asarray(points, float), np.ones(len(points))]
    clip = pts @ (proj @ view).T
    ndc = clip[:, :2] / clip[:, 3:]
    col = np.floor((ndc[:, 0] + 1) / 2 * w).astype(int)
    row = np.floor((1 - ndc[:, 1]) / 2 * h).astype(int)
    return np.stack([row, col], axis=1)


def tile_means(values: np.ndarray, pixels: np.ndarray, tile: int = 4) -> np.ndarray:
    """Mean of `values` over the noise-tile-sized block around each (row, column)."""
    half = tile // 2
    return np.array([values[r - half:r + half, c - half:c + half].mean() for r, c in pixels])


def check_params_reach(effect: str, tmp_path) -> None:
    """Every declared parameter of `effect` can be set by a scene file and by ``--set``."""
    cls = registry()[effect]
    changed = {}
    for s in specs(cls.Params):
        if s.kind is bool:
            changed[s.name] = not s.default
        elif s.kind is int:
            changed[s.name] = s.default + 1 if s.hi is None or s.default < s.hi else s.default - 1
        elif s.choices:
            changed[s.name] = next(c for c in s.choices if c != s.default)
        else:  # half, else the top of the range (the radius's default 0: 1 world unit)
            half = s.default * 0.5
            changed[s.name] = (half if half != s.default and (s.lo is None or half >= s.lo)
                               else s.hi if s.hi is not None else s.default + 1.0)
    table = {"model": str(SCENES / "assets/analytic/plane.glb"), "params": {effect: changed}}
    if issubclass(cls, AOEffect):
        table["effect"] = effect
    path = tmp_path / f"{effect}.toml"
    path.write_text(tomli_w.dumps(table))
    from_file = SceneFile.load(path, default_config()).config.of(effect)
    from_cli = cls.Params()
    for name, value in changed.items():
        from_cli = Override.parse(f"{effect}.{name}={_text(value)}").apply(from_cli)
    for name, value in changed.items():
        assert getattr(from_file, name) == value, name
        assert getattr(from_cli, name) == value, name


def floating_sphere_scene(folder) -> None:
    """Write step.glb and step.toml into `folder`: a unit sphere at the origin 2 units in front of
    the plane z = -2 (analytic.plane), seen from z = 4 at 320x240: a depth step at the sphere's
    silhouette."""
    import trimesh

    from kurv.engine.scene import analytic

    back = analytic.plane()
    back.apply_translation((0.0, 0.0, -2.0))
    scene = trimesh.Scene()
    scene.add_geometry(analytic.sphere(inside=False), geom_name="sphere")
    scene.add_geometry(back, geom_name="plane")
    (folder / "step.glb").write_bytes(scene.export(file_type="glb", include_normals=True))
    (folder / "step.toml").write_text(
        'model = "step.glb"\nsize = [320, 240]\n\n[camera]\n'
        "eye = [0.0, 0.0, 4.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 40.0\nnear = 0.5\nfar = 20.0\n")
