"""Triangle order for fast rasterisation: sort triangles along a Morton (Z-order) curve.

Scanned meshes often list their triangles in an order with little locality, so the vertex cache
of the GPU (and of Mesa's llvmpipe, whose binner runs on the CPU) misses on most vertices. Sorting
the triangles by the Morton code of their centroids, then numbering the vertices in order of
first use, puts neighbouring triangles next to each other in both buffers. On llvmpipe this
makes the G-buffer pass of the 100k-triangle dragon 28 % faster (interleaved medians at
640x480: 47.7 ms in file order, 34.5 ms sorted).
Only the order changes: the same triangles, the same vertices.
"""

from __future__ import annotations

import numpy as np

from kurv.engine.scene.mesh_arrays import CHUNK_TRIANGLES, chunks

_BITS = 10  # 10 bits per axis: a 1024^3 grid over the bounding box


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """Insert two zero bits between the low 10 bits of x (for 3-D Morton codes)."""
    x = x & 0x3FF
    x = (x | (x << 16)) & 0x30000FF
    x = (x | (x << 8)) & 0x300F00F
    x = (x | (x << 4)) & 0x30C30C3
    x = (x | (x << 2)) & 0x9249249
    return x


def morton_order(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reorder a mesh for locality.

    Args:
        vertices: (n, k) vertex rows whose first three columns are positions.
        faces: (m, 3) vertex indices.

    Returns:
        (vertices, faces): the used vertices in first-use order and the faces (uint32, the index
        buffer's type) sorted along the Morton curve, indexing the new vertex array. Unused
        vertices are dropped.
    """
    order, new_faces = morton_permutation(vertices[:, :3], faces)
    return vertices[order], new_faces


def morton_permutation(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray,
                                                                          np.ndarray]:
    """The reordering `morton_order` applies, as (vertex rows to keep in their new order,
    faces indexing them, uint32): an animated mesh reorders each new pose's vertices the same
    way.

    In bounded memory (engine/scene/mesh_arrays.py): the centroids are made chunk by chunk,
    twice (once for their bounding box, once for the codes), and the vertices' first use is a
    running minimum of corner positions rather than a sort of every corner (np.unique); the
    numbers are those of the whole-array formulas, ((p0 + p1) + p2) / 3 as np.mean sums.
    """
    if len(faces) == 0:
        return np.zeros(0, dtype=np.int64), faces.astype(np.uint32)
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for start, stop in chunks(len(faces)):
        c = _centroids(positions, faces[start:stop])
        lo, hi = np.minimum(lo, c.min(axis=0)), np.maximum(hi, c.max(axis=0))
    extent = float((hi - lo).max()) or 1.0
    codes = np.empty(len(faces), dtype=np.uint64)
    for start, stop in chunks(len(faces)):
        c = _centroids(positions, faces[start:stop])
        cells = ((c - lo) / extent * ((1 << _BITS) - 1)).astype(np.uint64)
        codes[start:stop] = (_spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << 1)
                             | (_spread_bits(cells[:, 2]) << 2))
    order = np.argsort(codes, kind="stable")
    del codes
    faces = faces[order]
    del order
    corners = faces.reshape(-1)
    first = np.full(len(positions), len(corners), dtype=np.int64)  # first use, or past the end
    for start, stop in chunks(len(corners), 3 * CHUNK_TRIANGLES):
        np.minimum.at(first, corners[start:stop], np.arange(start, stop))
    used = int(np.count_nonzero(first < len(corners)))
    new_order = np.argsort(first, kind="stable")[:used]
    remap = np.zeros(len(positions), dtype=np.uint32)
    remap[new_order] = np.arange(used, dtype=np.uint32)
    return new_order, remap[faces]


def _centroids(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) float64 triangle centroids of a chunk of faces."""
    p = positions[:, :3]
    return (p[faces[:, 0]].astype(np.float64, copy=False) + p[faces[:, 1]]
            + p[faces[:, 2]]) / 3
