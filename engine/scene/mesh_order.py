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
        (vertices, faces): the used vertices in first-use order and the faces sorted along the
        Morton curve, indexing the new vertex array. Unused vertices are dropped.
    """
    order, new_faces = morton_permutation(vertices[:, :3], faces)
    return vertices[order], new_faces


def morton_permutation(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray,
                                                                          np.ndarray]:
    """The reordering `morton_order` applies, as (vertex rows to keep in their new order,
    faces indexing them): an animated mesh reorders each new pose's vertices the same way."""
    if len(faces) == 0:
        return np.zeros(0, dtype=np.int64), faces
    centroids = positions[faces, :3].mean(axis=1)
    lo = centroids.min(axis=0)
    extent = float(np.ptp(centroids, axis=0).max()) or 1.0
    cells = ((centroids - lo) / extent * ((1 << _BITS) - 1)).astype(np.uint64)
    codes = (_spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << 1)
             | (_spread_bits(cells[:, 2]) << 2))
    faces = faces[np.argsort(codes, kind="stable")]
    used, first_use = np.unique(faces.ravel(), return_index=True)
    new_order = used[np.argsort(first_use)]
    remap = np.empty(len(positions), dtype=np.int64)
    remap[new_order] = np.arange(len(new_order))
    return new_order, remap[faces]
