"""The geometric normal (shaders/lib/geometric_normal.glsl) where a file's vertex normals are
zero: the facet normal, on the front side of the triangle's winding, so that a double-sided
quad without usable normals renders as the same quad with its true normals, seen from its front
and from its back, in the G-buffer and in the transparent pass."""

from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import GltfBuilder

import kurv

QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
CAMERA = 'eye = [1.0, 0.6, 3.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 45.0\nnear = 0.1\nfar = 10.0\n'


def _scene(folder, name: str, normals, facing_away: bool, mode: str):
    """A scene file of one double-sided 2 x 2 quad at z = 0 (the camera on its +z side),
    wound towards +z or away from it, with these vertex normals."""
    b = GltfBuilder()
    tris = [[0, 2, 1], [0, 3, 2]] if facing_away else [[0, 1, 2], [0, 2, 3]]
    prim = {"attributes": {"POSITION": b.accessor(QUAD),
                           "NORMAL": b.accessor(np.tile(np.float32(normals), (4, 1)))},
            "indices": b.accessor(np.array(tris, np.uint32).reshape(-1, 1), "u4"),
            "material": b.add("materials", {"alphaMode": mode, "doubleSided": True,
                                            "pbrMetallicRoughness": {
                                                "baseColorFactor": [0.8, 0.6, 0.4, 1.0]}})}
    b.add("meshes", {"primitives": [prim]})
    b.scene(b.node(mesh=0))
    b.write_gltf(folder / f"{name}.gltf")
    path = folder / f"{name}.toml"
    path.write_text(f'model = "{name}.gltf"\n[camera]\n{CAMERA}')
    return path


@pytest.mark.parametrize("facing_away", [False, True], ids=["front", "back"])
def test_zero_normals_render_as_the_true_normals(gl, tmp_path, facing_away):
    true_normal = [0.0, 0.0, -1.0] if facing_away else [0.0, 0.0, 1.0]  # along the winding
    out = {}
    for name, normals in (("true", true_normal), ("zero", [0.0, 0.0, 0.0])):
        with kurv.open(_scene(tmp_path, name, normals, facing_away, "OPAQUE"), ctx=gl,
                       size=(64, 48), effect="none", report=lambda line: None) as session:
            out[name] = session.shot("normal", "depth").arrays
        with kurv.open(_scene(tmp_path, name + "_blend", normals, facing_away, "BLEND"),
                       ctx=gl, size=(64, 48), effect="none",
                       report=lambda line: None) as session:
            out[name + "_blend"] = session.shot().image.array.astype(int)
    covered = out["true"]["depth"] > 0
    assert covered.mean() > 0.2
    normal = out["zero"]["normal"][covered]
    np.testing.assert_allclose(normal, out["true"]["normal"][covered], atol=2e-3)
    # the quad's view-space normal faces the eye (the camera is on its +z side)
    assert np.all(normal[:, 2] > 0.5)
    # lit alike in the transparent pass (8-bit sRGB, one step for the facet normal's rounding)
    assert np.abs(out["zero_blend"] - out["true_blend"]).max() <= 1
    assert np.abs(out["true_blend"] - out["true_blend"][0, 0]).max() > 10  # the quad is seen
