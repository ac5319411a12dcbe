"""What every AO effect must do, whatever its method: surfaces nothing occludes are open.

Parametrised over the registry, so an effect added to effects/ is checked without a new test.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
from ao_helpers import GRAZING_PLANE, max_open_surface_occlusion, render_ao
from gltf_builder import GltfBuilder
from PIL import Image

from kurv.effects import ao_effect_names, pipeline, registry
from kurv.engine.config import FrameConfig
from kurv.engine.params import specs
from kurv.engine.scene.scene_file import SceneFile

AO_EFFECTS = ao_effect_names()


def _unbiased(effect: str) -> dict:
    """Parameters that turn off an effect's bias against self-occlusion, if it has one."""
    names = {s.name for s in specs(registry()[effect].Params)}
    return {"bias": 0.0} if "bias" in names else {}


@pytest.mark.parametrize("effect", AO_EFFECTS)
@pytest.mark.parametrize("scene", ["plane.toml", "sphere_outside.toml"])
@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_flat_and_convex_surfaces_are_open(render, effect, scene, radius):
    assert max_open_surface_occlusion(render, effect, scene, radius=radius,
                                      **_unbiased(effect)) < 0.02


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_a_plane_seen_at_a_grazing_angle_is_open(render, effect):
    assert max_open_surface_occlusion(render, effect, "plane.toml", GRAZING_PLANE, radius=0.5,
                                      **_unbiased(effect)) < 0.02


def _normal_mapped_quad(tmp_path) -> SceneFile:
    """A flat 2 x 2 quad facing the camera whose normal texture is a 4 x 4 grid of steep bumps
    (tangent-space normals tilted up to 60 degrees, as NormalTangentTest's discs): the surface
    is flat, only its shading normal is not."""
    b = GltfBuilder()
    n = 64
    u = (np.arange(n) + 0.5) / n
    uu, vv = np.meshgrid(u, u)
    slope = np.tan(np.radians(60.0))
    gx = np.cos(8 * np.pi * uu) * np.sin(8 * np.pi * vv) * slope  # d(height)/du, scaled
    gy = np.sin(8 * np.pi * uu) * np.cos(8 * np.pi * vv) * slope
    tn = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
    tn /= np.linalg.norm(tn, axis=-1, keepdims=True)
    png = io.BytesIO()
    Image.fromarray(np.round((tn * 0.5 + 0.5) * 255).astype(np.uint8)).save(png, format="PNG")
    b.add("images", {"bufferView": b.view(png.getvalue()), "mimeType": "image/png"})
    b.add("textures", {"source": 0})
    material = b.add("materials", {"normalTexture": {"index": 0}})
    positions = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    normals = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    prim = {"attributes": {"POSITION": b.accessor(positions), "NORMAL": b.accessor(normals),
                           "TEXCOORD_0": b.accessor(uv)},
            "indices": b.accessor(np.array([[0], [1], [2], [0], [2], [3]], np.uint32), "u4"),
            "material": material}
    b.add("meshes", {"primitives": [prim]})
    b.scene(b.node(mesh=0))
    path = b.write_gltf(tmp_path / "bumps.gltf")
    config = FrameConfig.defaults(pipeline()).with_settings({"size": [96, 96]})
    return SceneFile(path=None, model=path, config=config, camera=dict(
        eye=(0.0, 0.0, 2.2), target=(0.0, 0.0, 0.0), fov=45.0, near=0.1, far=10.0),
        animation=None)


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_a_normal_mapped_flat_surface_is_open(render, tmp_path, effect):
    # Issue 19.4: the AO reads the geometric normal, as the ray-traced reference does; the
    # normal map still lights the surface (the lit image differs from the unmapped quad's).
    scene = _normal_mapped_quad(tmp_path)
    result = render_ao(render, scene, effect, exports=("ao_raw", "depth"), radius=0.25,
                       **_unbiased(effect))
    inside = result.arrays["depth"] > 0
    assert inside.mean() > 0.5
    assert result.arrays["ao_raw"][inside].max() < 0.02
    if effect != "none":  # what the test would see otherwise: the mapped normal tilts the
        # tangent plane (the kernel, the horizon) into the flat surface, which then occludes
        mapped = render_ao(render, scene, effect, exports=("ao_raw",), radius=0.25,
                           normal_map=True, **_unbiased(effect))
        assert mapped.arrays["ao_raw"][inside].mean() > 0.15


@pytest.mark.parametrize("view", ["ao", "normal", "depth", "composite"])
def test_a_normal_mapped_model_renders_in_every_view(render, tmp_path, view):
    # Views without the lit image write no shading normal: the normal map's uniforms are
    # optimised out of that G-buffer variant.
    result = render(_normal_mapped_quad(tmp_path), exports=("ao_raw",), view=view)
    assert result.image.shape == (96, 96, 3) and result.image.any()
