"""Per-triangle arithmetic of the model loaders, in bounded memory: face cross products, area-
weighted vertex normals and winding that agrees with the file's normals.

A mesh of 30 million triangles would need 2 GB for each (m, 3, 3) float64 array of its corners
(`positions[faces]`), and the loaders used to make three of them. Here the triangles are taken
`CHUNK_TRIANGLES` at a time, each chunk in float64 with the same operations as before, so the
results are the same numbers to the last bit (the vertex sums accumulate corner after corner, in
face order, whatever the chunking: `np.add.at` is an in-order running sum, as `np.bincount` is)
while the temporaries stay at a few tens of MB.

`cross` is the cross product written out (a1 b2 - a2 b1, ...), which is what `np.cross` computes,
without its per-call overhead of axis handling: on the 200-triangle primitives of a scene of
thousands of nodes that overhead was most of the loader's time.
"""

from __future__ import annotations

import numpy as np

CHUNK_TRIANGLES = 1 << 18  # 262,144 triangles: 19 MB of float64 corners a chunk


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (n, 3) arrays (the same arithmetic as `np.cross`)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.result_type(a, b))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def chunks(count: int, size: int = CHUNK_TRIANGLES):
    """(start, stop) ranges covering `count` items, `size` at a time."""
    for start in range(0, count, size):
        yield start, min(start + size, count)


def face_cross(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) float64 unnormalised face normals (e1 x e2: length twice the area) of a chunk."""
    p0, p1, p2 = (positions[faces[:, k]].astype(np.float64, copy=False) for k in range(3))
    return cross(p1 - p0, p2 - p0)


def area_weighted_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals as the sum of adjacent face normals weighted by area, unit length,
    (n, 3) float64.

    The cross product of two edges has length 2 * area, so summing the raw cross products is
    the area weighting.
    """
    total = np.zeros((len(positions), 3))
    for start, stop in chunks(len(faces)):
        f = faces[start:stop]
        c = face_cross(positions, f)
        ids = f.ravel()
        for d in range(3):
            np.add.at(total[:, d], ids, np.repeat(c[:, d], 3))
    length = np.linalg.norm(total, axis=1, keepdims=True)
    return total / np.where(length > 0, length, 1)


def wind_along_normals(positions: np.ndarray, faces: np.ndarray,
                       normals: np.ndarray) -> np.ndarray:
    """`faces` with the triangles whose winding points against the sum of their corners'
    normals turned over (in place; returned). Two-sided shading flips normals on back faces,
    so the winding must agree with the file's normals."""
    for start, stop in chunks(len(faces)):
        f = faces[start:stop]
        c = face_cross(positions, f)
        n = (normals[f[:, 0]].astype(np.float64, copy=False)
             + normals[f[:, 1]] + normals[f[:, 2]])
        against = np.einsum("ij,ij->i", c, n) < 0
        f[against] = f[against][:, [0, 2, 1]]
    return faces
