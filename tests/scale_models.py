"""Large test models made by code, written as .glb (nothing large goes into the repository).

* `displaced_sphere(path, triangles)`: a latitude-longitude sphere of about `triangles`
  triangles with smooth bumps on it (r = 1 + 0.08 sin(7 theta) sin(5 phi) + 0.03 sin(23 theta)
  cos(19 phi)), one mesh, one node: the shape of a big scan. Its vertex normals, when written,
  are area-weighted face normals.
* `instanced_grid(path, nodes)`: a square grid of `nodes` nodes that all draw one small
  displaced sphere, coloured by `materials` materials in turn: the shape of a game scene with
  thousands of nodes.

The arrays are built in float32 and uint32 and streamed into the file, so that a 30-million-
triangle sphere (about 720 MB on disk) needs about 2 GB while it is made. Used by the tests
(tests/test_scale.py) and by benchmarks/scaling.py (as tests.scale_models).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


def sphere_grid(triangles: int) -> tuple[int, int]:
    """(rings, segments) of a latitude-longitude sphere with about `triangles` triangles:
    2 x segments x (rings - 1), segments = 2 x rings."""
    rings = max(3, int(round(np.sqrt(triangles / 4))))
    return rings, 2 * rings


def sphere_arrays(triangles: int, bumps: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, 3) float32, indices (m, 3) uint32) of the displaced sphere."""
    rings, segments = sphere_grid(triangles)
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]  # polar angle of the inner rings
    phi = np.arange(segments) * (2 * np.pi / segments)
    t, p = np.meshgrid(theta, phi, indexing="ij")  # (rings - 1, segments)
    r = np.ones_like(t)
    if bumps:
        r += 0.08 * np.sin(7 * t) * np.sin(5 * p) + 0.03 * np.sin(23 * t) * np.cos(19 * p)
    ring = np.stack([r * np.sin(t) * np.cos(p), r * np.cos(t), r * np.sin(t) * np.sin(p)],
                    axis=-1).reshape(-1, 3)
    positions = np.concatenate([[[0.0, 1.0, 0.0]], ring, [[0.0, -1.0, 0.0]]]).astype(np.float32)
    del ring, r, t, p
    n = segments
    last = len(positions) - 1
    j = np.arange(n, dtype=np.uint32)
    nxt = (j + 1) % n
    parts = [np.stack([np.zeros(n, np.uint32), 1 + nxt, 1 + j], axis=1)]  # north cap
    for i in range(rings - 2):  # the bands between ring i and ring i + 1, two triangles a quad
        a, b = 1 + i * n + j, 1 + i * n + nxt
        c, d = a + n, b + n
        parts.append(np.stack([a, b, c, b, d, c], axis=1).reshape(-1, 3))
    base = 1 + (rings - 2) * n
    parts.append(np.stack([base + j, base + nxt, np.full(n, last, np.uint32)], axis=1))
    return positions, np.concatenate(parts).astype(np.uint32)


def area_weighted_normals(positions: np.ndarray, indices: np.ndarray,
                          chunk: int = 1 << 20) -> np.ndarray:
    """Unit vertex normals: the sum of the adjacent faces' (unnormalised) cross products."""
    total = np.zeros((len(positions), 3))
    for start in range(0, len(indices), chunk):
        f = indices[start:start + chunk].astype(np.int64)
        p = positions[f].astype(np.float64)
        cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        for d in range(3):
            total[:, d] += np.bincount(f.ravel(), np.repeat(cross[:, d], 3), len(positions))
    length = np.linalg.norm(total, axis=1, keepdims=True)
    return (total / np.where(length > 0, length, 1)).astype(np.float32)


def _write_glb(path: Path, doc: dict, arrays: list[np.ndarray]) -> Path:
    """Write `doc` and `arrays` (the buffer's views, in order, each 4-byte aligned) as .glb."""
    views, offset = [], 0
    for a in arrays:
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": a.nbytes})
        offset += a.nbytes + (-a.nbytes % 4)
    doc = {"asset": {"version": "2.0"}, **doc, "bufferViews": views,
           "buffers": [{"byteLength": offset}]}
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    path = Path(path)
    with path.open("wb") as f:
        f.write(struct.pack("<III", GLB_MAGIC, 2, 12 + 8 + len(text) + 8 + offset))
        f.write(struct.pack("<II", len(text), JSON_CHUNK) + text)
        f.write(struct.pack("<II", offset, BIN_CHUNK))
        for a in arrays:
            f.write(np.ascontiguousarray(a).tobytes())
            f.write(b"\0" * (-a.nbytes % 4))
    return path


def _accessor(view: int, array: np.ndarray, kind: str, component: int, bounds: bool = False):
    accessor = {"bufferView": view, "componentType": component, "count": len(array),
                "type": kind}
    if bounds:
        accessor["min"] = [float(v) for v in array.min(axis=0)]
        accessor["max"] = [float(v) for v in array.max(axis=0)]
    return accessor


def _mesh_accessors(positions: np.ndarray, indices: np.ndarray, normals: np.ndarray | None,
                    first_view: int) -> tuple[list[dict], dict, list[np.ndarray]]:
    accessors = [_accessor(first_view, positions, "VEC3", 5126, bounds=True),
                 _accessor(first_view + 1, indices.reshape(-1), "SCALAR", 5125)]
    attributes = {"POSITION": 0}
    arrays = [positions, indices.reshape(-1)]
    if normals is not None:
        accessors.append(_accessor(first_view + 2, normals, "VEC3", 5126))
        attributes["NORMAL"] = 2
        arrays.append(normals)
    return accessors, attributes, arrays


def displaced_sphere(path: str | Path, triangles: int, normals: bool = True) -> Path:
    """Write the displaced sphere of about `triangles` triangles (see the module doc)."""
    positions, indices = sphere_arrays(triangles)
    n = area_weighted_normals(positions, indices) if normals else None
    accessors, attributes, arrays = _mesh_accessors(positions, indices, n, 0)
    doc = {"scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": attributes, "indices": 1}]}],
           "accessors": accessors}
    return _write_glb(Path(path), doc, arrays)


def instanced_grid(path: str | Path, nodes: int, triangles: int = 200, materials: int = 4,
                   spacing: float = 2.5) -> Path:
    """Write `nodes` instances of one small sphere (about `triangles` triangles) on a square
    grid in the xz plane, `spacing` apart, each turned and scaled a little; node i uses
    material i % `materials` (each its own base colour)."""
    positions, indices = sphere_arrays(triangles)
    accessors, attributes, arrays = _mesh_accessors(
        positions, indices, area_weighted_normals(positions, indices), 0)
    side = int(np.ceil(np.sqrt(nodes)))
    colours = [[0.3 + 0.6 * ((k * 37) % 11) / 10, 0.3 + 0.6 * ((k * 53) % 7) / 6,
                0.3 + 0.6 * ((k * 19) % 5) / 4, 1.0] for k in range(materials)]
    meshes = [{"primitives": [{"attributes": attributes, "indices": 1, "material": k}]}
              for k in range(materials)]
    node_list = []
    for i in range(nodes):
        angle = 0.7 * i
        node_list.append({"mesh": i % materials,
                          "translation": [spacing * (i % side), 0.0, spacing * (i // side)],
                          "rotation": [0.0, float(np.sin(angle / 2)), 0.0,
                                       float(np.cos(angle / 2))],
                          "scale": [1.0 + 0.1 * (i % 3)] * 3})
    doc = {"scene": 0, "scenes": [{"nodes": list(range(nodes))}], "nodes": node_list,
           "meshes": meshes, "accessors": accessors,
           "materials": [{"pbrMetallicRoughness": {"baseColorFactor": c}} for c in colours]}
    return _write_glb(Path(path), doc, arrays)
