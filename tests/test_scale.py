"""Models of any size (issue 23): the bounded-memory loader gives the old loader's numbers,
instanced meshes are uploaded once and drawn as their flattened copies were, the loader's peak
memory per triangle stays bounded, and the ray-traced reference refuses what it cannot hold.

The big models are made by code (tests/scale_models.py); nothing large is in the repository.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from gl_objects import count_gl_objects
from paths import ASSETS, DATA
from scale_models import displaced_sphere, instanced_grid

from kurv.engine.errors import ParamError
from kurv.engine.reference import raytrace
from kurv.engine.reference.raytrace import Triangles
from kurv.engine.render.gpu_scene import GpuScene
from kurv.engine.scene import gltf_batches
from kurv.engine.scene.gltf_model import read_gltf
from kurv.engine.scene.loader import load_model

# Models of one batch each (one material key), whose batches the old path's formulas rebuild.
ONE_BATCH_MODELS = [
    ASSETS / "dragon/dragon.glb",
    ASSETS / "bunny/bunny.glb",
    ASSETS / "damaged-helmet/DamagedHelmet.glb",  # file normals: the winding follows them
    ASSETS / "reciprocating-saw/ReciprocatingSaw.glb",  # 100+ nodes merged into one batch
    DATA / "orientation-test/glTF/OrientationTest.gltf",  # TRS and matrix nodes, mirroring
    DATA / "triangle-without-indices/glTF/TriangleWithoutIndices.gltf",  # computed normals
]


def _old_flatten(path) -> tuple[np.ndarray, np.ndarray]:
    """Positions and normals (float32) and indices of a one-batch model, by the formulas of
    the loader before issue 23 (whole-array np.cross, np.bincount, np.unique), as reference."""
    rows, faces, offset = [], [], 0
    for item in read_gltf(path).world_primitives():
        p = item.positions
        f = item.primitive.triangles.copy()
        if item.mirrored:
            f = f[:, [0, 2, 1]]
        tri = p[f]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        if item.normals is None:
            sums = np.stack([np.bincount(f.ravel(), np.repeat(cross, 3, axis=0)[:, d], len(p))
                             for d in range(3)], axis=1)
            length = np.linalg.norm(sums, axis=1, keepdims=True)
            n = sums / np.where(length > 0, length, 1)
        else:
            n = item.normals
            against = np.einsum("ij,ij->i", cross, n[f].sum(axis=1)) < 0
            f[against] = f[against][:, [0, 2, 1]]
        rows.append(np.c_[p, n])
        faces.append(f + offset)
        offset += len(p)
    rows_all, faces_all = np.concatenate(rows), np.concatenate(faces)
    centroids = rows_all[faces_all, :3].mean(axis=1)
    lo = centroids.min(axis=0)
    extent = float(np.ptp(centroids, axis=0).max()) or 1.0
    cells = ((centroids - lo) / extent * 1023).astype(np.uint64)

    def spread(x):
        x = x & 0x3FF
        for shift, mask in ((16, 0x30000FF), (8, 0x300F00F), (4, 0x30C30C3), (2, 0x9249249)):
            x = (x | (x << shift)) & mask
        return x

    codes = spread(cells[:, 0]) | (spread(cells[:, 1]) << 1) | (spread(cells[:, 2]) << 2)
    faces_all = faces_all[np.argsort(codes, kind="stable")]
    used, first = np.unique(faces_all.ravel(), return_index=True)
    order = used[np.argsort(first)]
    remap = np.empty(len(rows_all), dtype=np.int64)
    remap[order] = np.arange(len(order))
    return rows_all[order].astype(np.float32), remap[faces_all].astype(np.uint32)


@pytest.mark.parametrize("path", ONE_BATCH_MODELS, ids=lambda p: p.stem)
def test_the_loader_gives_the_old_paths_numbers(path):
    scene = load_model(path)
    assert len(scene.batches) == 1
    rows, faces = _old_flatten(path)
    batch = scene.batches[0]
    np.testing.assert_array_equal(batch.vertices[:, :6], rows)  # positions and normals
    np.testing.assert_array_equal(batch.indices, faces)


def test_chunked_normals_and_morton_order_are_the_whole_array_results(monkeypatch, tmp_path):
    """Chunks of 1,000 triangles give the numbers of one chunk (a 20,000-triangle sphere
    without normals: area-weighted normals, Morton order)."""
    from kurv.engine.scene import mesh_arrays, mesh_order

    path = displaced_sphere(tmp_path / "s.glb", 20_000, normals=False)
    whole = load_model(path).batches[0]
    monkeypatch.setattr(mesh_arrays, "CHUNK_TRIANGLES", 1000)
    monkeypatch.setattr(mesh_order, "CHUNK_TRIANGLES", 1000)
    chunked = load_model(path).batches[0]
    np.testing.assert_array_equal(chunked.vertices, whole.vertices)
    np.testing.assert_array_equal(chunked.indices, whole.indices)


def _grid(tmp_path, nodes=200):
    """`nodes` nodes drawing two meshes (one sphere, two materials), half of them each."""
    return instanced_grid(tmp_path / f"grid{nodes}.glb", nodes, triangles=200, materials=2)


def test_a_mesh_of_many_nodes_is_uploaded_once(tmp_path, gl_context):
    scene = load_model(_grid(tmp_path))
    assert [b.instance_count for b in scene.batches] == [100, 100]
    mesh = load_model(_grid(tmp_path, 1)).batches[0]
    assert all(len(b.vertices) == len(mesh.vertices) for b in scene.batches)
    assert scene.triangle_count == 200 * len(mesh.indices)
    before = count_gl_objects(gl_context)
    gpu = GpuScene(gl_context, scene, gl_context.texture((1, 1), 4))
    uploaded = count_gl_objects(gl_context)["buffer"] - before["buffer"]
    # per batch: vertices, indices and the instance matrices, whatever the node count
    assert uploaded == 3 * len(scene.batches) and len(scene.batches) == 2  # a draw call each
    gpu.release()


def test_instanced_draws_are_the_flattened_pictures(tmp_path, render, monkeypatch):
    path = _grid(tmp_path)
    instanced = render(path, exports=("depth", "normal"), size=(160, 120))
    assert load_model(path).batches[0].instances is not None
    monkeypatch.setattr(gltf_batches, "INSTANCE_MIN_NODES", 10**9)
    flat = shutil.copy(path, tmp_path / "flat.glb")  # the renderer caches models by path
    assert load_model(flat).batches[0].instances is None
    flattened = render(flat, exports=("depth", "normal"), size=(160, 120))
    covered = flattened.arrays["depth"] > 0
    assert covered.mean() > 0.05
    assert np.array_equal(instanced.arrays["depth"] > 0, covered)
    # the vertex shader places the copies in float32 instead of the loader in float64
    np.testing.assert_allclose(instanced.arrays["depth"], flattened.arrays["depth"], rtol=1e-5)
    np.testing.assert_allclose(instanced.arrays["normal"][covered],
                               flattened.arrays["normal"][covered], atol=1e-4)
    assert np.abs(np.asarray(instanced.image, int) - np.asarray(flattened.image, int)).max() <= 1


def test_the_reference_traces_every_instance(tmp_path, monkeypatch):
    path = _grid(tmp_path)
    instanced = Triangles.from_scene(load_model(path))
    monkeypatch.setattr(gltf_batches, "INSTANCE_MIN_NODES", 10**9)
    flattened = Triangles.from_scene(load_model(path))
    assert len(instanced.faces) == len(flattened.faces)
    a = np.sort(instanced.vertices.astype(np.float64).round(4), axis=0)
    b = np.sort(flattened.vertices.astype(np.float64).round(4), axis=0)
    np.testing.assert_allclose(a, b, atol=2e-4)


def test_a_reference_past_its_memory_limit_is_refused_before_building(tmp_path, monkeypatch):
    scene = load_model(displaced_sphere(tmp_path / "s.glb", 20_000))
    needed = raytrace.reference_bytes(*scene_sizes(scene))
    monkeypatch.setattr(raytrace, "MAX_REFERENCE_BYTES", needed - 1)
    with pytest.raises(ParamError, match=r"of \d+ triangles needs about .* GiB, more than .* "
                                         r"\(MAX_REFERENCE_BYTES\)"):
        Triangles.from_scene(scene)
    monkeypatch.setattr(raytrace, "MAX_REFERENCE_BYTES", needed)
    assert len(Triangles.from_scene(scene).faces) == scene.triangle_count


def scene_sizes(scene) -> tuple[int, int]:
    return (sum(len(b.vertices) * b.instance_count for b in scene.batches),
            scene.triangle_count)


# Run in a child of its own (posix_spawn through subprocess), whose VmHWM is its own peak.
_MEASURE = textwrap.dedent("""
    import sys
    def peak():
        with open('/proc/self/status') as status:
            return int(next(l.split()[1] for l in status if l.startswith('VmHWM:'))) * 1024
    from kurv.engine.scene.loader import load_model
    before = peak()
    scene = load_model(sys.argv[1])
    print(peak() - before, scene.triangle_count)
""")
BYTES_PER_TRIANGLE = 200  # the loader's peak over its process's, a closed mesh with normals


def test_the_loaders_peak_memory_per_triangle_is_bounded(tmp_path):
    """About 1 million triangles (today 150 bytes a triangle; before issue 23, 415)."""
    path = displaced_sphere(tmp_path / "sphere.glb", 1_000_000)
    out = subprocess.run([sys.executable, "-c", _MEASURE, str(path)], capture_output=True,
                         text=True, timeout=300, check=True).stdout.split()
    growth, triangles = int(out[0]), int(out[1])
    assert triangles > 990_000
    assert growth / triangles < BYTES_PER_TRIANGLE, growth / triangles


class _OwnBatch(tuple):
    """A batch key equal only to itself: every primitive its own draw call."""

    __hash__ = object.__hash__

    def __eq__(self, other):
        return self is other


def test_merged_batches_draw_the_picture_of_one_draw_per_primitive(tmp_path, render,
                                                                    monkeypatch):
    """300 nodes of one material, flattened: one draw call, and the same picture, bit for bit,
    as 300 draw calls. (With several base colours the merged batch's colour is a vertex
    attribute, the separate batches' a uniform: another shader variant, whose interpolated
    constant may differ in the last bit of the half-float albedo.)"""
    monkeypatch.setattr(gltf_batches, "INSTANCE_MIN_NODES", 10**9)
    path = instanced_grid(tmp_path / "merged.glb", 300, triangles=200, materials=1)
    assert len(load_model(path).batches) == 1
    merged = render(path, exports=("depth", "normal", "albedo"), size=(160, 120))
    key = gltf_batches.batch_key
    monkeypatch.setattr(gltf_batches, "batch_key", lambda *a: _OwnBatch(key(*a)))
    own = shutil.copy(path, tmp_path / "own.glb")
    assert len(load_model(own).batches) == 300
    separate = render(own, exports=("depth", "normal", "albedo"), size=(160, 120))
    assert (merged.arrays["depth"] > 0).mean() > 0.05
    for name in ("depth", "normal", "albedo"):
        np.testing.assert_array_equal(merged.arrays[name], separate.arrays[name], err_msg=name)
    np.testing.assert_array_equal(np.asarray(merged.image), np.asarray(separate.image))


def test_an_instance_beyond_float32_is_refused_in_one_line(tmp_path):
    """An instanced mesh's nodes are checked as the CPU-placed ones are: a node that puts its
    copy past float32's range is one SceneError (not a picture with nothing in it)."""
    from gltf_builder import GltfBuilder

    from kurv.engine.errors import SceneError

    b = GltfBuilder()
    mesh = b.mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), indices=[0, 1, 2])
    nodes = [b.node(mesh=mesh, translation=[2.0 * i, 0.0, 0.0]) for i in range(70)]
    b.doc["nodes"][nodes[-1]]["translation"] = [1e38, 0.0, 0.0]
    b.scene(*nodes)
    with pytest.raises(SceneError, match=r"mesh 0's instances have vertices beyond float32"):
        load_model(b.write_glb(tmp_path / "far.glb"))
    b.doc["nodes"][nodes[-1]]["translation"] = [1e3, 0.0, 0.0]
    scene = load_model(b.write_glb(tmp_path / "near.glb"))
    assert [batch.instance_count for batch in scene.batches] == [70]
    assert scene.bounds[1][0] == pytest.approx(1e3 + 1)
