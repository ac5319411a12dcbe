"""kurv's glTF reader on small files the tests build: accessors, primitive modes, hierarchy,
morph targets, skins, animation sampling and cameras, each checked against numpy."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from scipy.interpolate import CubicHermiteSpline
from scipy.spatial.transform import Rotation, Slerp

from kurv.engine.errors import SceneError
from kurv.engine.scene.gltf_accessors import Accessors
from kurv.engine.scene.gltf_container import read_document
from kurv.engine.scene.gltf_model import read_gltf

TRIANGLE = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def one_triangle(b: GltfBuilder | None = None) -> GltfBuilder:
    b = b or GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE)))
    return b


def positions(model, pose=None) -> np.ndarray:
    return np.concatenate([w.positions for w in model.world_primitives(pose)])


# --- accessors --------------------------------------------------------------------------------

@pytest.mark.parametrize(("dtype", "divisor", "lowest"), [
    ("i1", 127, -1.0), ("u1", 255, 0.0), ("i2", 32767, -1.0), ("u2", 65535, 0.0),
])
def test_normalized_integers_map_to_unit_range(tmp_path, dtype, divisor, lowest):
    info = np.iinfo(dtype)
    raw = np.array([[info.min, 0, info.max, 1]], dtype)
    b = one_triangle()
    index = b.accessor(raw, dtype, "VEC4", normalized=True)
    plain = b.accessor(raw, dtype, "VEC4")
    doc = read_document(b.write_gltf(tmp_path / "n.gltf"))
    acc = Accessors(doc)
    expected = np.maximum(raw.astype(float) / divisor, -1.0)
    np.testing.assert_allclose(acc.floats(index, "x"), expected)
    assert acc.floats(index, "x")[0, 0] == lowest  # -128 / 127 clamps to -1
    np.testing.assert_array_equal(acc.floats(plain, "x"), raw.astype(float))


def test_every_component_and_accessor_type_with_matrix_column_padding(tmp_path):
    b = one_triangle()
    doc_acc = {}
    rng = np.random.default_rng(3)
    for dtype in ("i1", "u1", "i2", "u2", "u4", "f4"):
        for kind, n in (("SCALAR", 1), ("VEC2", 2), ("VEC3", 3), ("VEC4", 4)):
            values = rng.integers(0, 100, (5, n)).astype(dtype)
            doc_acc[(dtype, kind)] = (b.accessor(values, dtype, kind), values)
    # MAT2 of bytes: each 2-byte column padded to 4; MAT3 of shorts: 6-byte columns to 8.
    mat2 = np.array([[1, 2, 3, 4], [5, 6, 7, 8]], np.uint8)
    padded2 = np.zeros((2, 8), np.uint8)
    padded2[:, [0, 1, 4, 5]] = mat2
    m2 = b.add("accessors", {"bufferView": b.view(padded2.tobytes()), "componentType": 5121,
                             "count": 2, "type": "MAT2"})
    mat3 = np.arange(9, dtype=np.int16).reshape(1, 9) - 4
    padded3 = np.zeros((1, 12), np.int16)
    padded3[:, [0, 1, 2, 4, 5, 6, 8, 9, 10]] = mat3
    m3 = b.add("accessors", {"bufferView": b.view(padded3.tobytes()), "componentType": 5122,
                             "count": 1, "type": "MAT3"})
    mat4 = rng.random((3, 16)).astype(np.float32)
    m4 = b.accessor(mat4, "f4", "MAT4")
    acc = Accessors(read_document(b.write_gltf(tmp_path / "types.gltf")))
    for (_, _), (index, values) in doc_acc.items():
        np.testing.assert_array_equal(acc.raw(index, "x"), values)
    np.testing.assert_array_equal(acc.raw(m2, "x"), mat2)
    np.testing.assert_array_equal(acc.raw(m3, "x"), mat3)
    np.testing.assert_array_equal(acc.raw(m4, "x"), mat4)


def test_a_strided_interleaved_view(tmp_path):
    b = one_triangle()
    pos = np.arange(12, dtype=np.float32).reshape(4, 3)
    nrm = -np.arange(12, dtype=np.float32).reshape(4, 3)
    interleaved = np.concatenate([pos, nrm], axis=1)  # 24-byte stride
    view = b.view(interleaved.tobytes(), stride=24)
    p = b.add("accessors", {"bufferView": view, "componentType": 5126, "count": 4,
                            "type": "VEC3"})
    n = b.add("accessors", {"bufferView": view, "byteOffset": 12, "componentType": 5126,
                            "count": 4, "type": "VEC3"})
    acc = Accessors(read_document(b.write_gltf(tmp_path / "s.gltf")))
    np.testing.assert_array_equal(acc.raw(p, "x"), pos)
    np.testing.assert_array_equal(acc.raw(n, "x"), nrm)


def test_a_sparse_accessor_replaces_elements_of_its_base_or_of_zeros(tmp_path):
    b = GltfBuilder()
    base = np.arange(18, dtype=np.float32).reshape(6, 3)
    where = np.array([1, 4], np.uint16)
    values = np.array([[10, 20, 30], [40, 50, 60]], np.float32)
    sparse = {"count": 2, "indices": {"bufferView": b.view(where.tobytes()),
                                      "componentType": 5123},
              "values": {"bufferView": b.view(values.tobytes())}}
    base_index = b.accessor(base)
    base_view = b.doc["accessors"][base_index]["bufferView"]
    with_base = b.add("accessors", {"bufferView": base_view, "componentType": 5126, "count": 6,
                                    "type": "VEC3", "sparse": sparse})
    zeros = b.add("accessors", {"componentType": 5126, "count": 6, "type": "VEC3",
                                "sparse": sparse})
    b.doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": with_base},
                                        "indices": b.accessor(np.array([[0], [1], [4]]),
                                                              "u4")}]}]
    b.scene(b.node(mesh=0))
    path = b.write_gltf(tmp_path / "sparse.gltf")
    acc = Accessors(read_document(path))
    expected = base.copy()
    expected[where] = values
    np.testing.assert_array_equal(acc.raw(with_base, "x"), expected)
    expected_zeros = np.zeros((6, 3))
    expected_zeros[where] = values
    np.testing.assert_array_equal(acc.raw(zeros, "x"), expected_zeros)
    # and the drawn triangle uses the substituted vertices
    np.testing.assert_array_equal(positions(read_gltf(path)), expected)


# --- primitive modes --------------------------------------------------------------------------

def test_strips_and_fans_make_the_spec_triangles_and_lines_are_skipped(tmp_path):
    b = GltfBuilder()
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0]]
    strip = b.mesh(pts, mode=5)
    fan = b.mesh(pts, mode=6)
    lines = b.mesh(pts, mode=1)
    points = b.mesh(pts, mode=0)
    b.scene(b.node(mesh=strip), b.node(mesh=fan), b.node(mesh=lines), b.node(mesh=points))
    model = read_gltf(b.write_gltf(tmp_path / "modes.gltf"))
    got = [w.primitive.triangles.tolist() for w in model.world_primitives()]
    assert got == [[[0, 1, 2], [1, 3, 2], [2, 3, 4]], [[1, 2, 0], [2, 3, 0], [3, 4, 0]]]
    assert model.warnings == ["skipping LINES primitives (kurv draws triangles only)",
                              "skipping POINTS primitives (kurv draws triangles only)"]
    # every strip triangle keeps the first one's winding (+z)
    for tri in got[0]:
        a, c, d = np.array(pts, float)[tri]
        assert np.cross(c - a, d - a)[2] > 0


def test_a_model_whose_primitives_make_no_triangle_is_refused(tmp_path):
    from kurv.engine.scene.loader import load_model

    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE, indices=[0, 1])), b.node(mesh=b.mesh(TRIANGLE,
                                                                              mode=1)))
    with pytest.raises(SceneError, match="contains no triangles"):
        load_model(b.write_gltf(tmp_path / "none.gltf"))


def test_indices_past_the_vertices_are_refused(tmp_path):
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE, indices=[0, 1, 4294967295])))
    with pytest.raises(SceneError, match="index 4294967295, past its 3 vertices"):
        read_gltf(b.write_gltf(tmp_path / "i.gltf"))


# --- hierarchy --------------------------------------------------------------------------------

def _trs(t=(0, 0, 0), r=(0, 0, 0, 1), s=(1, 1, 1)) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(r).as_matrix() * np.asarray(s)
    m[:3, 3] = t
    return m


def test_nested_trs_and_matrix_nodes_and_instancing(tmp_path):
    b = GltfBuilder()
    mesh = b.mesh(TRIANGLE)
    q = Rotation.from_euler("z", 30, degrees=True).as_quat().tolist()
    m = _trs((1, 2, 3), Rotation.from_euler("x", 50, degrees=True).as_quat(), (2, 1, 0.5))
    leaf = b.node(mesh=mesh, scale=[1, 3, 1])
    mid = b.node(matrix=m.T.ravel().tolist(), children=[leaf])  # column-major in the file
    top = b.node(translation=[5, 0, 0], rotation=q, children=[mid])
    other = b.node(mesh=mesh, translation=[0, 0, -7])
    b.scene(top, other)
    model = read_gltf(b.write_gltf(tmp_path / "h.gltf"))
    world = _trs((5, 0, 0), q) @ m @ _trs(s=(1, 3, 1))
    tri = np.array(TRIANGLE, float)
    expected = np.concatenate([tri @ world[:3, :3].T + world[:3, 3], tri + [0, 0, -7]])
    np.testing.assert_allclose(positions(model), expected, atol=1e-12)
    assert [i.node for i in model.instances] == [top + 0, mid, leaf][2:] + [other]


@pytest.mark.parametrize(("nodes", "roots", "message"), [
    ([{"children": [1]}, {"children": [0]}], None, "cycle through node 0"),
    ([{"children": [0]}], [0], "is its own child"),
    ([{"children": [2]}, {"children": [2]}, {}], [0, 1], "node 2 has two parents"),
    ([{"children": [1]}, {}], [1], "lists node 1 as a root, but it is a child of node 0"),
    ([{"children": [5]}], [0], "has child 5, which does not exist"),
    ([{"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1e400]}], [0], None),
    ([{"scale": [1, "2", 1]}], [0], "scale must be an array of 3 numbers"),
    ([{"rotation": [0, 0, 0, 0]}], [0], "not a unit quaternion"),
])
def test_bad_hierarchies_are_one_line(tmp_path, nodes, roots, message):
    b = GltfBuilder()
    b.doc["nodes"] = nodes
    if roots is not None:
        b.scene(*roots)
    path = tmp_path / "bad.gltf"
    path.write_text(json.dumps(b.doc).replace("Infinity", "1e400"))
    with pytest.raises(SceneError) as err:
        read_gltf(path)
    assert str(err.value).startswith(str(path)) and "\n" not in str(err.value)
    assert message is None or message in str(err.value), str(err.value)


def test_a_deep_chain_is_refused_quickly_without_recursion(tmp_path):
    from kurv.engine.scene import gltf_limits

    n = 10_000
    b = GltfBuilder()
    b.doc["nodes"] = [{"children": [i + 1]} for i in range(n - 1)] + [{}]
    b.scene(0)
    with pytest.raises(SceneError, match=f"more than {gltf_limits.MAX_NODE_DEPTH} levels deep"):
        read_gltf(b.write_gltf(tmp_path / "deep.gltf"))


def test_a_transform_that_overflows_is_refused(tmp_path):
    b = GltfBuilder()
    mesh = b.mesh(TRIANGLE)
    inner = b.node(mesh=mesh, scale=[1e200, 1e200, 1e200])
    b.scene(b.node(scale=[1e200, 1e200, 1e200], children=[inner]))
    with pytest.raises(SceneError, match="overflows"):
        read_gltf(b.write_gltf(tmp_path / "big.gltf"))


# --- morph targets and skins ------------------------------------------------------------------

def _morph_file(tmp_path, node_weights=None):
    b = GltfBuilder()
    d0 = np.array([[0, 0, 1], [0, 0, 0], [0, 0, 0]], np.float32)
    d1 = np.array([[0, 0, 0], [0, 2, 0], [1, 0, 0]], np.float32)
    prim = {"attributes": {"POSITION": b.accessor(TRIANGLE)},
            "targets": [{"POSITION": b.accessor(d0)}, {"POSITION": b.accessor(d1)}]}
    b.add("meshes", {"primitives": [prim], "weights": [0.5, 0.25]})
    node = {"mesh": 0, "translation": [0, 0, 3]}
    if node_weights is not None:
        node["weights"] = node_weights
    b.scene(b.node(**node))
    return b, np.array(TRIANGLE, float), d0, d1


def test_morph_targets_with_the_meshs_default_weights(tmp_path):
    b, base, d0, d1 = _morph_file(tmp_path)
    model = read_gltf(b.write_gltf(tmp_path / "m.gltf"))
    np.testing.assert_allclose(positions(model), base + 0.5 * d0 + 0.25 * d1 + [0, 0, 3])
    b, *_ = _morph_file(tmp_path, node_weights=[1.0, 0.0])  # a node's weights win
    model = read_gltf(b.write_gltf(tmp_path / "n.gltf"))
    np.testing.assert_allclose(positions(model), base + d0 + [0, 0, 3])


def _two_bone_strip(tmp_path):
    """A strip along x from 0 to 2 with two joints at x = 0 and x = 1, the second a child of
    the first; weights blend linearly from joint 0 at x <= 0.5 to joint 1 at x >= 1.5. The
    animation turns joint 1 about z from 0 at t = 0 to 90 degrees at t = 2 (LINEAR)."""
    b = GltfBuilder()
    xs = np.linspace(0, 2, 9)
    verts = np.array([[x, y, 0] for x in xs for y in (0.0, 0.2)], np.float32)
    tris = [[2 * i, 2 * i + 2, 2 * i + 1] for i in range(8)] + \
           [[2 * i + 1, 2 * i + 2, 2 * i + 3] for i in range(8)]
    w1 = np.clip(verts[:, 0] - 0.5, 0, 1)
    weights = np.stack([1 - w1, w1, 0 * w1, 0 * w1], axis=1).astype(np.float32)
    joints = np.tile(np.array([0, 1, 0, 0], np.uint8), (len(verts), 1))
    prim = {"attributes": {"POSITION": b.accessor(verts),
                           "JOINTS_0": b.accessor(joints, "u1", "VEC4"),
                           "WEIGHTS_0": b.accessor(weights)},
            "indices": b.accessor(np.array(tris, np.uint32).reshape(-1, 1), "u4")}
    b.add("meshes", {"primitives": [prim]})
    ibm = np.stack([np.eye(4), _trs((-1, 0, 0))]).transpose(0, 2, 1).reshape(2, 16)
    b.add("skins", {"joints": [1, 2], "inverseBindMatrices": b.accessor(ibm.astype(np.float32),
                                                                         type_="MAT4")})
    root = b.node(mesh=0, skin=0, translation=[100, 0, 0])  # ignored for a skinned mesh
    j0 = b.node(children=[2], translation=[0, 0, 0])
    b.node(translation=[1, 0, 0])
    b.scene(root, j0)
    quats = Rotation.from_euler("z", [[0], [90]], degrees=True).as_quat().astype(np.float32)
    b.add("animations", {"channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
                         "samplers": [{"input": b.accessor(np.array([[0], [2]], np.float32)),
                                       "output": b.accessor(quats)}]})
    return b, verts.astype(float), weights.astype(float)


def test_a_skinned_two_bone_strip_posed_at_a_known_time(tmp_path):
    b, verts, weights = _two_bone_strip(tmp_path)
    model = read_gltf(b.write_gltf(tmp_path / "skin.gltf"))
    # At t = 1 joint 1 has turned 45 degrees about z at (1, 0, 0).
    j0 = np.eye(4)
    j1 = _trs((1, 0, 0), Rotation.from_euler("z", 45, degrees=True).as_quat()) @ _trs((-1, 0, 0))
    homog = np.c_[verts, np.ones(len(verts))]
    expected = (weights[:, :1] * (homog @ j0.T) + weights[:, 1:2] * (homog @ j1.T))[:, :3]
    np.testing.assert_allclose(positions(model, model.pose(0, 1.0)), expected, atol=1e-6)
    # The rest pose is the bind pose, and the skinned mesh's node transform is ignored.
    np.testing.assert_allclose(positions(model), verts, atol=1e-6)
    tip = positions(model, model.pose(0, 2.0))[-1]  # (2, 0.2) turned 90 degrees about (1, 0)
    np.testing.assert_allclose(tip, [0.8, 1.0, 0], atol=1e-6)


# --- animation sampling -----------------------------------------------------------------------

def _animated(tmp_path, path, interpolation, times, values, name="clip"):
    b = one_triangle()
    sampler = {"input": b.accessor(np.asarray(times, np.float32).reshape(-1, 1)),
               "output": b.accessor(np.asarray(values, np.float32)),
               "interpolation": interpolation}
    b.add("animations", {"name": name, "samplers": [sampler],
                         "channels": [{"sampler": 0, "target": {"node": 0, "path": path}}]})
    return read_gltf(b.write_gltf(tmp_path / f"{interpolation}.gltf"))


def _translation(model, t):
    return model.pose("clip", t).world[0][:3, 3]


def test_step_and_linear_translation(tmp_path):
    times, values = [1, 2, 4], [[0, 0, 0], [2, 0, 0], [2, 6, 0]]
    step = _animated(tmp_path, "translation", "STEP", times, values)
    linear = _animated(tmp_path, "translation", "LINEAR", times, values)
    for t, s, lin in [(0, 0, 0), (1.5, 0, 1), (2, 2, 2), (3, 2, 2), (9, 2, 2)]:
        assert _translation(step, t)[0] == s and _translation(linear, t)[0] == pytest.approx(lin)
    np.testing.assert_allclose(_translation(linear, 3.5), [2, 4.5, 0])
    np.testing.assert_allclose(_translation(step, 3.99), [2, 0, 0])
    assert linear.animations[0].duration == 4.0


def test_linear_rotation_is_a_slerp(tmp_path):
    keys = Rotation.from_euler("xyz", [[0, 0, 0], [40, 100, -30]], degrees=True)
    model = _animated(tmp_path, "rotation", "LINEAR", [0, 1], keys.as_quat())
    expected = Slerp([0, 1], keys)([0.3]).as_matrix()[0]
    np.testing.assert_allclose(model.pose(0, 0.3).world[0][:3, :3], expected, atol=1e-6)


def test_cubicspline_uses_its_tangents(tmp_path):
    # Keys at t = 0 and 2 with values 0 and 1; out-tangent 3 at the first, in-tangent -1 at
    # the second (units per second). Stored per key as (in-tangent, value, out-tangent).
    values = [[9, 0, 0], [0, 0, 0], [3, 0, 0], [-1, 0, 0], [1, 0, 0], [9, 0, 0]]
    model = _animated(tmp_path, "translation", "CUBICSPLINE", [0, 2], values)
    spline = CubicHermiteSpline([0, 2], [0, 1], [3, -1])
    for t in (0.0, 0.3, 1.0, 1.7, 2.0):
        assert _translation(model, t)[0] == pytest.approx(float(spline(t)), abs=1e-9)
    assert _translation(model, 5.0)[0] == 1.0  # after the last key: its value


def test_morph_weights_animation_cubic(tmp_path):
    b, base, d0, d1 = _morph_file(tmp_path)
    # two targets: per key (in-tangents[2], values[2], out-tangents[2])
    out = np.array([0, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0], np.float32).reshape(-1, 1)
    b.add("animations", {"samplers": [{"input": b.accessor(np.array([[0], [1]], np.float32)),
                                       "output": b.accessor(out),
                                       "interpolation": "CUBICSPLINE"}],
                         "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]})
    model = read_gltf(b.write_gltf(tmp_path / "mw.gltf"))
    w = CubicHermiteSpline([0, 1], [0, 1], [1, 0])(0.5)  # target 0: 0 -> 1, tangents 1, 0
    w1 = CubicHermiteSpline([0, 1], [0, 1], [0, 0])(0.5)  # target 1: 0 -> 1, flat
    np.testing.assert_allclose(positions(model, model.pose(0, 0.5)),
                               base + w * d0 + w1 * d1 + [0, 0, 3], atol=1e-7)


def test_an_unknown_clip_names_the_clips(tmp_path):
    model = _animated(tmp_path, "translation", "LINEAR", [0, 1], [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(SceneError, match="no animation 'walk' .the file has 0 'clip'"):
        model.pose("walk", 0)


# --- cameras ----------------------------------------------------------------------------------

def test_an_orthographic_and_a_perspective_camera_from_the_file(tmp_path):
    b = one_triangle()
    b.add("cameras", {"type": "orthographic", "name": "top",
                      "orthographic": {"xmag": 2.0, "ymag": 1.5, "znear": 0.1, "zfar": 50}})
    b.add("cameras", {"type": "perspective",
                      "perspective": {"yfov": 0.7, "znear": 0.05, "aspectRatio": 1.5}})
    q = Rotation.from_euler("x", -90, degrees=True).as_quat().tolist()
    top = b.node(camera=0, translation=[0, 10, 0], rotation=q)
    side = b.node(camera=1, translation=[0, 0, 5])
    b.doc["scenes"][0]["nodes"] += [top, side]
    model = read_gltf(b.write_gltf(tmp_path / "cams.gltf"))
    (ortho, m0, n0), (persp, m1, n1) = model.camera_views()
    assert (ortho.type, ortho.name, ortho.xmag, ortho.ymag, ortho.znear, ortho.zfar) == (
        "orthographic", "top", 2.0, 1.5, 0.1, 50.0)
    np.testing.assert_allclose(m0[:3, 3], [0, 10, 0])
    np.testing.assert_allclose(m0[:3, :3] @ [0, 0, -1], [0, -1, 0], atol=1e-12)  # looks down
    assert (persp.type, persp.yfov, persp.aspect, persp.zfar) == ("perspective", 0.7, 1.5, None)
    assert (n0, n1) == (top, side)


@pytest.mark.parametrize(("camera", "message"), [
    ({"type": "perspective", "perspective": {"yfov": 0, "znear": 1}}, "yfov must be a positive"),
    ({"type": "perspective", "perspective": {"yfov": 1, "znear": 1, "zfar": 0.5}},
     r"zfar \(0.5\) must be greater than znear"),
    ({"type": "orthographic", "orthographic": {"xmag": 0, "ymag": 1, "znear": 0, "zfar": 1}},
     "must not be zero"),
    ({"type": "fisheye"}, "type 'fisheye'"),
])
def test_bad_cameras(tmp_path, camera, message):
    b = one_triangle()
    b.add("cameras", camera)
    with pytest.raises(SceneError, match=message):
        read_gltf(b.write_gltf(tmp_path / "c.gltf"))


# --- the container, extensions and limits -----------------------------------------------------

def test_glb_and_gltf_read_the_same(tmp_path):
    b, verts, _ = _two_bone_strip(tmp_path)
    glb = read_gltf(b.write_glb(tmp_path / "s.glb"))
    ext = read_gltf(b.write_gltf(tmp_path / "s.gltf", external=True))
    np.testing.assert_array_equal(positions(glb, glb.pose(0, 0.7)),
                                  positions(ext, ext.pose(0, 0.7)))


def _glb(json_chunk: bytes, chunks: list[tuple[bytes, bytes]], length=None) -> bytes:
    body = struct.pack("<I4s", len(json_chunk), b"JSON") + json_chunk
    for kind, data in chunks:
        body += struct.pack("<I4s", len(data), kind) + data
    return struct.pack("<4sII", b"glTF", 2, length or 12 + len(body)) + body


@pytest.mark.parametrize(("data", "message"), [
    (_glb(b'{"asset":{"version":"2.0"}}', [(b"BIN\0", b"")])[:-3] + b"\0" * 3, None),
    (_glb(b'{"asset":{"version":"2.0"}}', [(b"BIN\0", b"1234"), (b"BIN\0", b"")]),
     "more than one BIN chunk"),
    (_glb(b'{"asset":{"version":"2.0"}}', [])[:-2], "truncated"),
    (_glb(b'{"asset":{"version":"2.0"}}', [], length=200), "truncated: the header says 200"),
    (_glb(b'{"asset":{"version":"2.0"}}', [(b"BIN\0", b"12")])[:-1] + b"\0\0\0\0\0\0",
     "says"),
    (b"glTF" + struct.pack("<II", 2, 24) + struct.pack("<II", 99, 0x4E4F534A) + b"\0" * 4,
     "runs past the end"),
    (b"glTF" + struct.pack("<II", 1, 20) + b"\0" * 8, "version 1"),
])
def test_glb_chunk_checks(tmp_path, data, message):
    path = tmp_path / "x.glb"
    path.write_bytes(data)
    if message is None:  # a zero-length BIN chunk is fine
        read_document(path)
        return
    with pytest.raises(SceneError, match=message):
        read_document(path)


def test_required_extensions_are_refused_and_used_ones_warned_once(tmp_path):
    b = one_triangle()
    b.doc["extensionsUsed"] = ["KHR_materials_sheen", "EXT_lights_image_based",
                               "KHR_materials_sheen"]
    model = read_gltf(b.write_gltf(tmp_path / "used.gltf"))
    assert model.warnings == ["ignoring the glTF extension KHR_materials_sheen (not implemented)",
                              "ignoring the glTF extension EXT_lights_image_based (not "
                              "implemented)"]
    b.doc["extensionsRequired"] = ["KHR_mesh_quantization", "EXT_made_up\n\x1b[31m"]
    with pytest.raises(SceneError) as err:
        read_gltf(b.write_gltf(tmp_path / "req.gltf"))
    assert "requires the glTF extension 'EXT_made_up\\n\\x1b[31m', which kurv does not" in str(
        err.value)


def test_json_depth_is_measured_outside_strings():
    from kurv.engine.scene.gltf_container import json_depth

    assert json_depth(b'{"a": "[[[{{\\"]]]\\\\", "b": [[1], {"c": [2]}]}') == 4
    assert json_depth(b"[]") == 1 and json_depth(b"3") == 0


@pytest.mark.parametrize(("make", "limit", "value", "message"), [
    (lambda b: b.doc.update(extras={"x": json.loads("[" * 100 + "]" * 100)}),
     None, None, "nests 102 levels deep"),
    (lambda b: b.doc.update(nodes=[{}] * 50), "MAX_NODES", 20, "has 50 nodes"),
    (lambda b: b.doc["accessors"].append({"componentType": 5126, "count": 100_000_000,
                                          "type": "VEC3"}) or b.doc["meshes"][0][
        "primitives"][0]["attributes"].update(POSITION=len(b.doc["accessors"]) - 1),
     "MAX_ACCESSOR_ELEMENTS", 1 << 24, "100000000 elements, more than kurv reads"),
    (lambda b: b.doc["accessors"].append({"componentType": 5126, "count": 100_000_000,
                                          "type": "VEC3"}) or b.doc["meshes"][0][
        "primitives"][0]["attributes"].update(POSITION=len(b.doc["accessors"]) - 1),
     None, None, "holds 1200000000 bytes, more than kurv decodes"),
    (lambda b: b.doc["nodes"].extend([{"mesh": 0}] * 9) or b.doc["scenes"][0]["nodes"].extend(
        range(1, 10)), "MAX_TRIANGLES", 5, "more than 5 triangles"),
    (lambda b: b.doc["nodes"].extend([{"mesh": 0}] * 9) or b.doc["scenes"][0]["nodes"].extend(
        range(1, 10)), "MAX_PRIMITIVES", 5, "more than 5 primitives"),
    (lambda b: b.doc["buffers"][0].update(uri="data:;base64," + "A" * 2000),
     "MAX_DATA_URI_BYTES", 1000, "data: URI of about 1500 bytes"),
])
def test_limits_are_checked_before_the_work(tmp_path, monkeypatch, make, limit, value, message):
    from kurv.engine.scene import gltf_limits

    if limit:
        monkeypatch.setattr(gltf_limits, limit, value)
    b = one_triangle()
    doc = b._document("data:;base64,AAAA")
    b.bin.clear()
    b.doc = doc
    make(b)
    path = tmp_path / "limit.gltf"
    path.write_text(json.dumps(b.doc))
    with pytest.raises(SceneError, match=message):
        read_gltf(path)


def test_uris_stay_inside_the_models_folder(tmp_path):
    (tmp_path / "secret.bin").write_bytes(b"\0" * 36)
    inner = tmp_path / "inner"
    inner.mkdir()
    for uri, message in [("../secret.bin", "leads outside"), ("/etc/passwd", "absolute path"),
                         ("http://example.com/x.bin", "external reference"),
                         ("file:///etc/passwd", "external reference"),
                         ("%2e%2e/secret.bin", "leads outside"), ("nope.bin", "does not exist")]:
        b = one_triangle()
        doc = b._document(uri)
        (inner / "u.gltf").write_text(json.dumps(doc))
        with pytest.raises(SceneError, match=message):
            list(read_gltf(inner / "u.gltf").world_primitives())


def test_wrong_shapes_are_one_line(tmp_path):
    for doc in [{"asset": {"version": "2.0"}, "nodes": 5},
                {"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": [1]}]}]},
                {"asset": {"version": "2.0"}, "accessors": [{"sparse": 3}]},
                {"asset": {"version": "1.0"}}, {"asset": {"version": "2.0"}, "scene": 3},
                {"asset": {"version": "2.0"}, "extensionsRequired": "KHR_x"}]:
        path = tmp_path / "w.gltf"
        path.write_text(json.dumps(doc))
        with pytest.raises(SceneError) as err:
            read_gltf(path)
        assert "\n" not in str(err.value), doc


def test_a_16_mib_file_of_nodes_is_refused_in_seconds(tmp_path):
    import time

    doc = {"asset": {"version": "2.0"}, "nodes": [{"children": []}] * 1_100_000}
    path = tmp_path / "many.gltf"
    path.write_text(json.dumps(doc, separators=(",", ":")))
    assert path.stat().st_size > 16e6
    start = time.perf_counter()
    with pytest.raises(SceneError, match="MAX_JSON_OBJECTS"):
        read_gltf(path)
    assert time.perf_counter() - start < 3


def test_the_files_cameras_as_kurv_cameras(tmp_path):
    from kurv.engine.scene.gltf_batches import file_cameras
    from kurv.engine.scene.loader import load_model

    b = one_triangle()
    b.add("cameras", {"type": "perspective", "name": "side",
                      "perspective": {"yfov": 0.6, "znear": 0.05, "zfar": 40}})
    b.add("cameras", {"type": "orthographic",
                      "orthographic": {"xmag": 1, "ymag": 1, "znear": 0, "zfar": 9}})
    b.add("cameras", {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}})
    # camera 0 at (4, 0, 0) turned +90 degrees about y: local -z looks along world -x
    q = Rotation.from_euler("y", 90, degrees=True).as_quat().tolist()
    nodes = [b.node(camera=0, translation=[4, 0, 0], rotation=q), b.node(camera=1),
             b.node(camera=2, translation=[0.25, 0.25, 5])]
    b.doc["scenes"][0]["nodes"] += nodes
    side, ortho, infinite = file_cameras(load_model(b.write_gltf(tmp_path / "c.gltf")))
    cam = side.camera
    assert (side.name, side.node, cam.fov, cam.near, cam.far) == ("side", 1, pytest.approx(
        np.degrees(0.6)), 0.05, 40.0)
    np.testing.assert_allclose(cam.eye, [4, 0, 0], atol=1e-12)
    direction = np.subtract(cam.target, cam.eye)
    np.testing.assert_allclose(direction / np.linalg.norm(direction), [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(cam.up, [0, 1, 0], atol=1e-12)
    assert ortho.camera is None and "orthographic" in ortho.unsupported
    assert ortho.model.ymag == 1.0
    # no zfar: far reaches past the farthest corner of the bounds
    corner = np.linalg.norm(np.array([1, 1, 0]) - [0.25, 0.25, 5])
    assert infinite.camera.far == pytest.approx(corner * 1.05)


def _png_bytes(width=4, height=4) -> bytes:
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.new("RGB", (width, height), (10, 20, 30)).save(out, format="PNG")
    return out.getvalue()


def _with_size(png: bytes, width: int, height: int) -> bytes:
    """The PNG with its IHDR claiming another size (CRC fixed): the header lies."""
    import zlib

    ihdr = bytearray(png[8:33])  # length, "IHDR", 13 bytes of data, CRC
    ihdr[8:16] = struct.pack(">II", width, height)
    ihdr[21:25] = struct.pack(">I", zlib.crc32(bytes(ihdr[4:21])))
    return png[:8] + bytes(ihdr) + png[33:]


def test_images_are_checked_before_they_are_decoded(tmp_path, monkeypatch):
    import time

    from kurv.engine.scene import gltf_limits
    from kurv.engine.scene.gltf_images import ImageDecoder

    b = one_triangle()
    png = _png_bytes()
    for data in (png, _with_size(png, 20000, 10), _with_size(png, 9000, 9000), png[:45],
                 b"\x89PNG\r\n\x1a\n" + b"\0" * 40):
        b.add("images", {"bufferView": b.view(data), "mimeType": "image/png"})
    decoder = ImageDecoder(read_document(b.write_gltf(tmp_path / "img.gltf")))
    assert decoder.rgba(0).size == (4, 4) and decoder.rgba(0).mode == "RGBA"
    start = time.perf_counter()
    with pytest.raises(SceneError, match="20000x10 pixels; kurv reads images up to 16384"):
        decoder.rgba(1)
    with pytest.raises(SceneError, match="9000x9000 pixels, 324000000 bytes decoded"):
        decoder.rgba(2)
    assert time.perf_counter() - start < 0.5  # refused from the header alone
    for index in (3, 4):
        with pytest.raises(SceneError, match=f"image {index} (cannot be decoded|is not a PNG)"):
            decoder.rgba(index)
    monkeypatch.setattr(gltf_limits, "MAX_TOTAL_IMAGE_BYTES", 100)
    b.add("images", {"bufferView": b.view(png), "mimeType": "image/png"})  # image 5
    decoder = ImageDecoder(read_document(b.write_gltf(tmp_path / "img2.gltf")))
    decoder.rgba(0)  # 64 bytes decoded
    with pytest.raises(SceneError, match="image 5 brings the decoded images past "
                                         "MAX_TOTAL_IMAGE_BYTES = 100"):
        decoder.rgba(5)


def test_a_missing_image_kurv_never_reads_is_a_warning(tmp_path):
    from kurv.engine.scene.loader import load_model

    b = GltfBuilder()
    b.add("images", {"uri": "missing_orm.png"})
    b.add("textures", {"source": 0})
    b.add("materials", {"pbrMetallicRoughness": {"metallicRoughnessTexture": {"index": 0}}})
    b.doc["meshes"] = [{"primitives": [{"attributes": {"POSITION": b.accessor(TRIANGLE)},
                                        "material": 0}]}]
    b.scene(b.node(mesh=0))
    scene = load_model(b.write_gltf(tmp_path / "orm.gltf"))
    assert scene.warnings == ["image 0 'missing_orm.png' is missing (kurv does not use it)"]
    assert scene.triangle_count == 1


def test_an_obj_with_uvs_and_no_material_library_is_default_grey(tmp_path):
    from kurv.engine.scene.loader import load_model

    obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    (tmp_path / "plain.obj").write_text(obj)
    batch = load_model(tmp_path / "plain.obj").batches[0]
    assert batch.texture is None
    np.testing.assert_allclose(batch.vertices[:, 8:12], [[0.8, 0.8, 0.8, 1.0]] * 3)
    # with a material library its diffuse colour is kept
    (tmp_path / "red.mtl").write_text("newmtl red\nKd 1.0 0.0 0.0\n")
    (tmp_path / "red.obj").write_text("mtllib red.mtl\nusemtl red\n" + obj)
    batch = load_model(tmp_path / "red.obj").batches[0]
    np.testing.assert_allclose(batch.vertices[0, 8:11], [1.0, 0.0, 0.0], atol=1e-6)
