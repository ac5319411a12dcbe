"""The glTF gaps the Khronos asset generator's models showed (issue 24, item 11), each on a
file the test builds: blended-only models count as covering pixels, mirrored repeat matches a
mirrored texture, point and line models are refused naming their mode, a primitive without
POSITION is named, ``asset.minVersion`` is checked, restart-valued indices warn naming their
accessor, and KHR_materials_pbrSpecularGlossiness is read as its diffuse colour.
"""

from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from refusal import refused
from test_gltf_render import CAMERA, draw, quad

from kurv.engine.scene.gltf_model import read_gltf
from kurv.tools.cli import main

TRIANGLE = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
NEAREST = {"magFilter": 9728, "minFilter": 9728}
MIPMAPPED = {"magFilter": 9729, "minFilter": 9987}  # LINEAR, LINEAR_MIPMAP_LINEAR


@pytest.mark.gl
def test_a_model_of_blended_surfaces_alone_covers_pixels(tmp_path, capsys, gl_context):
    b = GltfBuilder()
    quad(b, {"pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.2, 0.2, 0.5]},
             "alphaMode": "BLEND"}, uv=None)
    path = b.write_gltf(tmp_path / "glass.gltf")
    scene = tmp_path / "glass.toml"
    scene.write_text(f'model = "{path.name}"\nsize = [48, 48]\n[camera]\n'
                     f'eye = {list(CAMERA["eye"])}\ntarget = {list(CAMERA["target"])}\n')
    out = tmp_path / "glass.png"
    assert main(["render", str(scene), "-o", str(out)]) == 0
    captured = capsys.readouterr()
    assert captured.err == ""  # was: "the model covers no pixel"
    from PIL import Image

    picture = np.asarray(Image.open(out)).astype(int)
    assert picture[24, 24, 0] - picture[24, 24, 2] > 40  # the red glass is drawn


@pytest.mark.gl
@pytest.mark.parametrize("filters", [NEAREST, MIPMAPPED], ids=["nearest", "mipmapped"])
def test_mirrored_repeat_matches_the_mirrored_texture(render, tmp_path, filters):
    # Mirrored repeat over u, v in [-3, 3] equals plain repeat of the texture mirrored into a
    # 2 x 2 tile over half the uv: every pixel the same, with nearest filtering and with
    # trilinear mipmaps (the fold in the shader that this replaced put speckles of other mip
    # levels along the fold lines, Texture_Sampler_02 and _04 of glTF-Asset-Generator).
    rng = np.random.default_rng(1)
    texture = (rng.random((32, 32, 3)) * 255).astype(np.uint8)  # minified: mip levels 1-2
    tile = np.concatenate([np.concatenate([texture, texture[:, ::-1]], 1),
                           np.concatenate([texture[::-1], texture[::-1, ::-1]], 1)], 0)
    uv = np.array([[-3, 3], [3, 3], [3, -3], [-3, -3]], np.float32)
    mirrored, repeated = GltfBuilder(), GltfBuilder()
    material = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    quad(mirrored, material, uv=uv, image=texture,
         sampler={**filters, "wrapS": 33648, "wrapT": 33648})
    quad(repeated, material, uv=uv / 2, image=tile, sampler={**filters, "wrapS": 10497,
                                                              "wrapT": 10497})
    a = draw(render, tmp_path, mirrored, name="m.gltf").arrays["albedo"]
    b = draw(render, tmp_path, repeated, name="r.gltf").arrays["albedo"]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("mode", "name"), [(0, "POINTS"), (1, "LINES"), (2, "LINE_LOOP"),
                                            (3, "LINE_STRIP")])
def test_a_model_of_points_or_lines_is_refused_naming_the_mode(tmp_path, capsys, mode, name):
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE, mode=mode)))
    path = b.write_gltf(tmp_path / "lines.gltf")
    refused(main(["render", str(path), "-o", str(tmp_path / "x.png")]),
            capsys.readouterr().err, path,
            f"the model contains no triangles: its primitives are {name}, which kurv does not "
            "draw (it draws triangles)")


def test_a_primitive_without_position_is_named(tmp_path, capsys):
    b = GltfBuilder()
    normals = b.accessor(np.array([[0, 0, 1]] * 3, np.float32))
    b.add("meshes", {"primitives": [{"attributes": {"NORMAL": normals}}]})
    b.scene(b.node(mesh=0))
    path = b.write_gltf(tmp_path / "nopos.gltf")
    refused(main(["render", str(path), "-o", str(tmp_path / "x.png")]),
            capsys.readouterr().err, path,
            "the model contains no triangles: 1 triangle primitive without a POSITION attribute")


@pytest.mark.parametrize("version", ["2.1", "3.0"])
def test_a_min_version_above_2_0_is_refused(tmp_path, capsys, version):
    b = GltfBuilder()
    b.doc["asset"]["minVersion"] = version
    path = one_triangle_file(b, tmp_path)
    refused(main(["render", str(path), "-o", str(tmp_path / "x.png")]),
            capsys.readouterr().err, path,
            f"the file needs a glTF '{version}' reader (asset.minVersion); kurv reads glTF 2.0")


def test_a_min_version_of_2_0_reads(tmp_path):
    b = GltfBuilder()
    b.doc["asset"]["minVersion"] = "2.0"
    assert read_gltf(one_triangle_file(b, tmp_path)).warnings == []


def one_triangle_file(b: GltfBuilder, tmp_path):
    b.scene(b.node(mesh=b.mesh(TRIANGLE)))
    return b.write_gltf(tmp_path / "t.gltf")


def test_restart_valued_indices_warn_naming_the_accessor(tmp_path):
    # 256 vertices, unsigned-byte indices: 255 is a vertex glTF forbids an index to name.
    b = GltfBuilder()
    positions = np.c_[np.arange(256), np.arange(256) % 2, np.zeros(256)].astype(np.float32)
    indices = np.array([[0, 1, 255], [0, 255, 2]], np.uint8).reshape(-1, 1)
    prim = {"attributes": {"POSITION": b.accessor(positions)},
            "indices": b.accessor(indices, "u1")}
    b.add("meshes", {"primitives": [prim]})
    b.scene(b.node(mesh=0))
    model = read_gltf(b.write_gltf(tmp_path / "restart.gltf"))
    assert model.warnings == ["mesh 0 primitive 0: indices accessor 1 holds the "
                              "primitive-restart value 255 2 times, which glTF forbids (read "
                              "as an ordinary index)"]
    triangles = model.world_primitives()[0].primitive.triangles
    assert triangles.tolist() == [[0, 1, 255], [0, 255, 2]]


@pytest.mark.gl
def test_specular_glossiness_is_read_as_its_diffuse_colour(render, tmp_path):
    ext = "KHR_materials_pbrSpecularGlossiness"
    b = GltfBuilder()
    quad(b, {"extensions": {ext: {"diffuseFactor": [0.2, 0.6, 0.4, 1.0],
                                  "specularFactor": [1, 1, 1], "glossinessFactor": 0.9}}},
         uv=None)
    b.doc["extensionsUsed"] = b.doc["extensionsRequired"] = [ext]
    result = draw(render, tmp_path, b)
    np.testing.assert_allclose(result.arrays["albedo"][24, 24], [0.2, 0.6, 0.4], atol=1 / 255)
    assert result.arrays["depth"][24, 24] > 0


@pytest.mark.gl
def test_specular_glossiness_takes_its_diffuse_texture(render, tmp_path):
    ext = "KHR_materials_pbrSpecularGlossiness"
    image = np.array([[[255, 0, 0], [0, 0, 255]]])
    b = GltfBuilder()
    quad(b, {"extensions": {ext: {"diffuseTexture": {"index": 0}}}}, image=image,
         sampler=NEAREST)
    b.doc["extensionsUsed"] = b.doc["extensionsRequired"] = [ext]
    albedo = draw(render, tmp_path, b).arrays["albedo"]
    np.testing.assert_allclose(albedo[24, 12], [1, 0, 0], atol=1 / 255)
    np.testing.assert_allclose(albedo[24, 36], [0, 0, 1], atol=1 / 255)


def test_a_mirror_tile_is_the_image_beside_its_mirror_and_fits_the_driver():
    from PIL import Image

    from kurv.engine.render.gpu_scene import mirror_tile

    image = Image.fromarray(np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3))
    a = np.asarray(image)
    both = np.asarray(mirror_tile(image, (True, True), limit=16))
    expected = np.concatenate([np.concatenate([a, a[:, ::-1]], axis=1),
                               np.concatenate([a[::-1], a[::-1, ::-1]], axis=1)], axis=0)
    np.testing.assert_array_equal(both, expected)
    u_only = np.asarray(mirror_tile(image, (True, False), limit=16))
    np.testing.assert_array_equal(u_only, np.concatenate([a, a[:, ::-1]], axis=1))
    # A side whose tile would pass GL_MAX_TEXTURE_SIZE is halved first: 3 -> 2 a side, tile 4.
    assert mirror_tile(image, (True, False), limit=4).size == (4, 2)
