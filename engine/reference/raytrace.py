"""Ray casting against a scene's world-space triangles with Embree (embreex), on the CPU.

`Triangles` merges every batch of a `Scene` (the triangles the rasteriser draws) into one list;
`RayScene` holds one Embree BVH over it (built in the constructor) and answers closest-hit and
any-hit queries for numpy arrays of rays, from any number of threads at once. `primary_hits`
casts one ray through the centre of every pixel of a camera's image, on the rasteriser's pixel
grid (row 0 at the top, the same view and projection matrices, clipped to the same near and far
planes), and returns the visible point, its geometric (per-triangle) normal turned towards the
camera, and its linear view depth.

embreex's ``run`` has no ray start distance and no intersection filter (so a ray cannot skip the
triangle it starts on, as Cycles does): callers offset origins themselves (see
`surface_offsets`), and its ``dists`` argument is each ray's maximum distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

from kurv.engine.errors import ParamError
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.model import Scene


@dataclass(frozen=True, eq=False)
class Triangles:
    """A triangle list in world space: what is traced, and what the reference cache hashes.

    Attributes:
        vertices: (n, 3) float32 positions, world units (Embree's precision).
        faces: (m, 3) int32 vertex indices.
    """

    vertices: np.ndarray
    faces: np.ndarray

    @classmethod
    def from_scene(cls, scene: Scene) -> Triangles:
        """All batches of `scene` (the rasteriser's draw batches) merged into one list, an
        instanced batch once per instance (its float32 corners placed as the vertex shader
        places them); filled in place, without int64 or per-batch temporaries."""
        parts = [(b.world_positions(i), b.indices) for b in scene.batches
                 for i in range(b.instance_count)]
        n = sum(len(p) for p, _ in parts)
        check_reference_memory(n, sum(len(f) for _, f in parts))
        vertices = np.empty((n, 3), dtype=np.float32)
        faces = np.empty((sum(len(f) for _, f in parts), 3), dtype=np.int32)
        vertex_at = face_at = 0
        for positions, indices in parts:
            vertices[vertex_at:vertex_at + len(positions)] = positions
            np.add(indices, vertex_at, out=faces[face_at:face_at + len(indices)],
                   casting="unsafe")
            vertex_at += len(positions)
            face_at += len(indices)
        return cls(vertices, faces)

    def corner_chunks(self, triangles: int = 1 << 20):
        """The corners' positions, triangle by triangle, as bytes, `triangles` at a time (the
        pieces of `corner_bytes`, for content hashes of any size in bounded memory)."""
        for start in range(0, len(self.faces), triangles):
            yield np.ascontiguousarray(self.vertices[self.faces[start:start + triangles]]
                                       ).tobytes()

    def corner_bytes(self) -> bytes:
        """The corners' positions, triangle by triangle, as bytes (for content hashes)."""
        return b"".join(self.corner_chunks())


# Memory of the ray-traced reference: Embree's BVH and its copy of the triangles took 73 bytes a
# triangle on a 1.3-million-triangle sphere (RSS growth of RayScene.from_scene); the build's
# transient peak and the merged list (float32 vertices, int32 faces) make it about 110.
REFERENCE_BYTES_PER_TRIANGLE = 110
REFERENCE_BYTES_PER_VERTEX = 12
# What one reference's triangles may take, at most (8 GiB: about 75 million triangles).
MAX_REFERENCE_BYTES = 8 << 30


def reference_bytes(vertices: int, triangles: int) -> int:
    """Estimated memory of tracing `triangles` triangles over `vertices` vertices, bytes."""
    return REFERENCE_BYTES_PER_TRIANGLE * triangles + REFERENCE_BYTES_PER_VERTEX * vertices


def check_reference_memory(vertices: int, triangles: int) -> None:
    """Raise ParamError, before anything is built, when the reference's triangles would take
    more than `MAX_REFERENCE_BYTES`."""
    needed = reference_bytes(vertices, triangles)
    if needed > MAX_REFERENCE_BYTES:
        raise ParamError(f"the ray-traced reference of {triangles} triangles needs about "
                         f"{needed / 2**30:.1f} GiB, more than the "
                         f"{MAX_REFERENCE_BYTES / 2**30:.0f} GiB kurv allows "
                         "(MAX_REFERENCE_BYTES)")


class RayScene:
    """An Embree scene over world-space triangles.

    Args:
        vertices: (n, 3) positions, world units (stored as float32, Embree's precision).
        faces: (m, 3) vertex indices.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        check_reference_memory(len(vertices), len(faces))
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        self.faces = np.ascontiguousarray(faces, dtype=np.int32)
        self._embree = rtcore_scene.EmbreeScene()
        TriangleMesh(self._embree, self.vertices, self.faces)
        # embreex builds the BVH on the first query: do it now, before threads share the scene.
        self._embree.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32),
                         dists=0.0, query="OCCLUDED")

    @classmethod
    def from_scene(cls, scene: Scene | Triangles) -> RayScene:
        """The scene's triangles (all batches merged) in one BVH."""
        triangles = scene if isinstance(scene, Triangles) else Triangles.from_scene(scene)
        return cls(triangles.vertices, triangles.faces)

    def closest(self, origins: np.ndarray, directions: np.ndarray, tmax: np.ndarray):
        """Closest hits: (triangle index or -1, hit distance, barycentric u, barycentric v).

        The hit point is (1 - u - v) v0 + u v1 + v v2 of the triangle's corners.
        """
        tfar = np.array(tmax, dtype=np.float32).ravel()  # a copy: embreex writes hits into it
        out = self._embree.run(_f32(origins), _f32(directions), dists=tfar, output=1)
        return out["primID"], out["tfar"], out["u"], out["v"]

    def occluded(self, origins: np.ndarray, directions: np.ndarray, tmax: float) -> np.ndarray:
        """Whether each ray hits any triangle within distance `tmax` (bool array)."""
        hit = self._embree.run(_f32(origins), _f32(directions), dists=float(tmax),
                               query="OCCLUDED")
        return hit >= 0

    def extent(self) -> float:
        """A length scale for float precision: the bounding box's diagonal plus its distance
        from the origin (world units)."""
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        return float(np.linalg.norm(hi - lo) + np.max(np.abs(np.stack([lo, hi]))))


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


OFFSET_ULPS = 8  # secondary rays start this many float32 ulps of the local coordinates up


def surface_offsets(scene: RayScene, points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """How far each secondary ray starts above its surface point, world units, (n,) float64.

    Embree intersects in float32, so what decides whether a ray re-hits the triangle it starts
    on is float32 rounding, whose size is set by the magnitude of the coordinates involved:
    the start point's (rounded to float32, then moved along the normal and rounded again, each
    up to half an ulp per coordinate) and the triangle's corners (Embree subtracts the ray
    origin from them). The offset is `OFFSET_ULPS` ulps of the largest of these magnitudes, as
    in Waechter and Binder's "A Fast and Robust Method for Avoiding Self-Intersection" (Ray
    Tracing Gems, 2019, ch. 6), but along the normal rather than per coordinate: a few 1e-7 of
    the local coordinates instead of 1e-5 of the whole scene's extent, which hid the occlusion
    of neighbouring triangles closer than that (a -0.0002 to -0.0005 bias on Sponza).

    Args:
        points: (n, 3) surface points, world units.
        triangles: (n,) index of the triangle each point lies on.
    """
    corners = np.abs(scene.vertices[scene.faces[triangles]]).max(axis=(1, 2))
    magnitude = np.maximum(np.abs(points).max(axis=1), corners).astype(np.float32)
    return OFFSET_ULPS * np.spacing(magnitude).astype(np.float64)


@dataclass
class SurfaceHits:
    """What the camera sees through each pixel centre; arrays are (h, w, ...), row 0 on top.

    Attributes:
        mask: True where a triangle is hit between the near and far planes.
        points: world-space hit points (0 where nothing is hit), world units.
        normals: world-space unit geometric normals facing the camera (0 where nothing is hit).
        depth: linear view depth d = -z_view, world units; 0 where nothing is hit.
        triangles: index of the triangle hit, -1 where nothing is hit.
    """

    mask: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    depth: np.ndarray
    triangles: np.ndarray


def camera_rays(camera: Camera, size: tuple[int, int]):
    """Rays through every pixel centre, from the near plane to the far plane.

    Built directly from the camera's float64 axes, without inverting projection x view: that
    matrix is badly conditioned when far / near is large (its inverse in float32 moved rays by
    0.009 px on Sponza). A pixel centre at normalised device coordinates (x, y) looks along
    d = x tan_h right + y tan_v up + forward, which meets the view plane at depth z after t = z
    (d has unit length along forward), so the ray runs from eye + near d to eye + far d.

    Returns:
        (origins (h, w, 3), unit directions (h, w, 3), lengths (h, w)), float64, world units.
    """
    w, h = size
    right, up, forward = camera.basis()
    tan_v = math.tan(math.radians(camera.fov) / 2)
    tan_h = tan_v * w / h
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * tan_h
    y = (1 - (np.arange(h) + 0.5) / h * 2) * tan_v  # row 0 is the top of the image
    d = x[None, :, None] * right + y[:, None, None] * up + forward  # (h, w, 3)
    norm = np.linalg.norm(d, axis=-1)
    eye = np.asarray(camera.eye, dtype=np.float64)
    origins = eye + float(camera.near) * d
    return origins, d / norm[..., None], (float(camera.far) - float(camera.near)) * norm


def primary_hits(scene: RayScene, camera: Camera, size: tuple[int, int]) -> SurfaceHits:
    """The visible surface of every pixel, as the rasteriser's G-buffer would see it."""
    w, h = size
    origins, directions, lengths = camera_rays(camera, size)
    prim, _, u, v = scene.closest(origins.reshape(-1, 3), directions.reshape(-1, 3),
                                  lengths.reshape(-1))
    mask = prim >= 0
    corners = scene.vertices[scene.faces[prim[mask]]].astype(np.float64)  # (n, 3, 3)
    bary = np.stack([1 - u[mask] - v[mask], u[mask], v[mask]], axis=1).astype(np.float64)
    points = np.einsum("nk,nkj->nj", bary, corners)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    eye = np.asarray(camera.eye, dtype=np.float64)
    towards_eye = np.einsum("nj,nj->n", normals, eye - points)
    normals[towards_eye < 0] *= -1
    forward = np.subtract(camera.target, camera.eye)
    forward = forward / np.linalg.norm(forward)

    def image(values: np.ndarray, fill: float) -> np.ndarray:
        out = np.full((h * w, *values.shape[1:]), fill, dtype=values.dtype)
        out[mask] = values
        return out.reshape(h, w, *values.shape[1:])

    return SurfaceHits(
        mask=mask.reshape(h, w),
        points=image(points, 0.0),
        normals=image(normals, 0.0),
        depth=image((points - eye) @ forward, 0.0),
        triangles=image(prim[mask].astype(np.int64), -1),
    )
