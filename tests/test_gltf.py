"""Model loading: node transforms, instancing, primitives, materials, normals, batching."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from paths import ASSETS, DATA
from PIL import Image
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from kurv.engine.scene.loader import load_model

_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def _read_accessor(doc: dict, folder: Path, index: int) -> np.ndarray:
    """An accessor's float32 data, read straight from the .bin (independently of trimesh)."""
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    data = (folder / doc["buffers"][view["buffer"]]["uri"]).read_bytes()
    n = _COMPONENTS[acc["type"]]
    stride = view.get("byteStride", 4 * n)
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    raw = np.frombuffer(data, np.uint8, count=stride * (acc["count"] - 1) + 4 * n, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, (acc["count"], 4 * n), (stride, 1))
    return np.ascontiguousarray(rows).view(np.float32).reshape(acc["count"], n)


def _local_matrix(node: dict) -> np.ndarray:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=float).reshape(4, 4).T  # column-major
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(node.get("rotation", [0, 0, 0, 1])).as_matrix()
    m[:3, :3] *= np.array(node.get("scale", [1, 1, 1]))
    m[:3, 3] = node.get("translation", [0, 0, 0])
    return m


def _expected_world_positions(path: Path) -> np.ndarray:
    doc = json.loads(path.read_text())
    out = []

    def visit(index, parent):
        node = doc["nodes"][index]
        world = parent @ _local_matrix(node)
        if "mesh" in node:
            for prim in doc["meshes"][node["mesh"]]["primitives"]:
                p = _read_accessor(doc, path.parent, prim["attributes"]["POSITION"])
                out.append(p @ world[:3, :3].T + world[:3, 3])
        for child in node.get("children", []):
            visit(child, world)

    for root in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        visit(root, np.eye(4))
    return np.concatenate(out)


def _positions(scene) -> np.ndarray:
    """Every drawn corner, world units (an instanced batch once per instance)."""
    return np.concatenate([b.world_positions(i)[b.indices.ravel()] for b in scene.batches
                           for i in range(b.instance_count)])


@pytest.mark.parametrize("path", [
    DATA / "orientation-test/glTF/OrientationTest.gltf",  # TRS and matrix nodes, nested
    DATA / "simple-meshes/glTF/SimpleMeshes.gltf",  # one mesh used by two nodes
    ASSETS / "cesium-milk-truck/CesiumMilkTruck.gltf",  # several primitives, instanced wheels
], ids=lambda p: p.stem)
def test_every_node_is_placed_with_its_world_transform(path):
    scene = load_model(path)
    expected = _expected_world_positions(path)
    got = _positions(scene)
    # Same point sets: every expected vertex is drawn, and nothing else is.
    assert cKDTree(got).query(expected)[0].max() < 1e-4
    assert cKDTree(expected).query(got)[0].max() < 1e-4


def test_instancing_and_primitives_are_all_drawn():
    simple = load_model(DATA / "simple-meshes/glTF/SimpleMeshes.gltf")
    assert simple.node_count == 2 and simple.mesh_count == 1 and simple.triangle_count == 2
    np.testing.assert_allclose(simple.bounds, [[0, 0, 0], [2, 1, 0]])
    truck = load_model(ASSETS / "cesium-milk-truck/CesiumMilkTruck.gltf")
    assert truck.node_count == 5
    assert len(truck.batches) == 2  # everything textured in one draw, the rest in another
    textured = [b for b in truck.batches if b.texture is not None]
    plain = [b for b in truck.batches if b.texture is None][0]
    assert textured and np.ptp(textured[0].vertices[:, 6:8], axis=0).min() > 0.1  # real uvs
    # The untextured primitives keep their base-colour factors (dark glass, grey chrome).
    colours = np.unique(np.round(plain.vertices[:, 8:11], 3), axis=0)
    assert len(colours) >= 2 and colours.max() < 0.2


def test_a_big_assembly_draws_in_few_calls():
    saw = load_model(ASSETS / "reciprocating-saw/ReciprocatingSaw.glb")
    assert saw.node_count >= 100 and saw.mesh_count >= 60
    assert len(saw.batches) <= 4


def test_missing_normals_are_computed_area_weighted(tmp_path):
    tri = load_model(DATA / "triangle-without-indices/glTF/TriangleWithoutIndices.gltf")
    np.testing.assert_allclose(tri.batches[0].vertices[:, 3:6], [[0, 0, 1]] * 3, atol=1e-6)
    # Vertex 0 is shared by a large face in the plane z = 0 and a small one in x = 0.
    v = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 1], [0, 1, 0]], float)
    f = [[0, 1, 2], [0, 4, 3]]
    path = tmp_path / "two.obj"
    trimesh.Trimesh(v, f, process=False).export(path, include_normals=False)
    mesh = load_model(path).batches[0]
    row = np.where(np.all(np.isclose(mesh.vertices[:, :3], 0), axis=1))[0][0]
    big, small = np.array([0, 0, 1.0]) * 8, np.array([1.0, 0, 0]) * 0.5  # area-weighted
    expected = (big + small) / np.linalg.norm(big + small)
    np.testing.assert_allclose(mesh.vertices[row, 3:6], expected, atol=1e-6)


def test_file_normals_are_kept_and_winding_follows_them(tmp_path):
    # A triangle wound clockwise seen from +z whose file normal says +z.
    mesh = trimesh.Trimesh([[0, 0, 0], [0, 1, 0], [1, 0, 0]], [[0, 1, 2]], process=False)
    mesh.vertex_normals = [[0, 0, 1]] * 3
    path = tmp_path / "cw.glb"
    path.write_bytes(trimesh.Scene(mesh).export(file_type="glb", include_normals=True))
    batch = load_model(path).batches[0]
    np.testing.assert_allclose(batch.vertices[:, 3:6], [[0, 0, 1]] * 3, atol=1e-6)
    a, b, c = batch.vertices[batch.indices[0], :3]
    assert np.cross(b - a, c - a)[2] > 0  # rewound to agree with the normal


def test_mirroring_transforms_keep_faces_outward(tmp_path):
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(box, transform=np.diag([-1.0, 1.0, 1.0, 1.0]))
    path = tmp_path / "mirror.glb"
    path.write_bytes(scene.export(file_type="glb"))
    batch = load_model(path).batches[0]
    tri = batch.vertices[batch.indices, :3]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centres = tri.mean(axis=1)
    assert np.all(np.einsum("ij,ij->i", cross, centres) > 0)  # every face points outward


def test_textures_are_kept_for_gltf_and_obj(tmp_path):
    helmet = load_model(ASSETS / "damaged-helmet/DamagedHelmet.glb")
    assert helmet.batches[0].texture is not None and helmet.batches[0].texture.size[0] >= 1024
    # An OBJ with uvs, a material file and its texture, as exporters write them.
    (tmp_path / "quad.obj").write_text(
        "mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl red\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
    (tmp_path / "quad.mtl").write_text("newmtl red\nKd 1 1 1\nmap_Kd red.png\n")
    Image.new("RGB", (4, 4), (255, 0, 0)).save(tmp_path / "red.png")
    quad = load_model(tmp_path / "quad.obj")
    assert quad.triangle_count == 2
    assert quad.batches[0].texture is not None
    assert np.asarray(quad.batches[0].texture.convert("RGB"))[0, 0].tolist() == [255, 0, 0]
    np.testing.assert_allclose(np.ptp(quad.batches[0].vertices[:, 6:8], axis=0), [1, 1])


def test_morton_order_keeps_the_same_triangles():
    from kurv.engine.scene.mesh_order import morton_order

    rng = np.random.default_rng(1)
    mesh = trimesh.creation.icosphere(3)
    faces = rng.permutation(np.asarray(mesh.faces))
    vertices = np.c_[mesh.vertices, rng.random((len(mesh.vertices), 2))]
    vertices = np.r_[vertices, [[9, 9, 9, 0, 0]]]  # an unused vertex is dropped
    v, f = morton_order(vertices, faces)
    assert len(v) == len(mesh.vertices) and f.max() == len(v) - 1
    before = {tuple(map(tuple, np.round(vertices[t], 9))) for t in faces}
    after = {tuple(map(tuple, np.round(v[t], 9))) for t in f}
    assert before == after  # same triangles, same winding, same vertex data
    assert f.dtype == np.uint32  # the index buffer's type
    jumps = np.abs(np.diff(f[:, 0].astype(np.int64))).mean()
    assert jumps < np.abs(np.diff(faces[:, 0])).mean() / 5  # and far more local
