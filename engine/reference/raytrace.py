"""Ray casting against a scene's world-space triangles with Embree (embreex), on the CPU.

`Triangles` merges every batch of a `Scene` (the triangles the rasteriser draws) into one list;
`RayScene` holds one Embree BVH over it (built in the constructor) and answers closest-hit and
any-hit queries for numpy arrays of rays, from any number of threads at once. `primary_hits`
casts one ray through the centre of every pixel of a camera's image, on the rasteriser's pixel
grid (row 0 at the top, the same view and projection matrices, clipped to the same near and far
planes), and returns the visible point, its geometric (per-triangle) normal turned towards the
camera, and its linear view depth.

embreex's ``run`` has no ray start distance: callers offset origins themselves (see
`surface_offset`), and its ``dists`` argument is each ray's maximum distance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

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
        """All batches of `scene` (the rasteriser's draw batches) merged into one list."""
        vertices, faces, offset = [], [], 0
        for batch in scene.batches:
            vertices.append(batch.vertices[:, :3])
            faces.append(batch.indices.astype(np.int64) + offset)
            offset += len(batch.vertices)
        return cls(np.ascontiguousarray(np.concatenate(vertices), dtype=np.float32),
                   np.ascontiguousarray(np.concatenate(faces), dtype=np.int32))

    def corner_bytes(self) -> bytes:
        """The corners' positions, triangle by triangle, as bytes (for content hashes)."""
        return np.ascontiguousarray(self.vertices[self.faces]).tobytes()


class RayScene:
    """An Embree scene over world-space triangles.

    Args:
        vertices: (n, 3) positions, world units (stored as float32, Embree's precision).
        faces: (m, 3) vertex indices.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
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


def surface_offset(scene: RayScene) -> float:
    """How far secondary rays start above the surface, world units.

    Embree intersects in float32: a hit point is only known to a few ulps of its coordinates,
    so rays start 1e-5 of the scene's extent along the normal, about 100 ulps, far below any
    AO radius.
    """
    return 1e-5 * scene.extent()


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

    Returns:
        (origins (h, w, 3), unit directions (h, w, 3), lengths (h, w)), float64, world units.
    """
    w, h = size
    inv = np.linalg.inv(np.array(camera.projection(w / h)) @ np.array(camera.view_matrix()))
    x = (np.arange(w) + 0.5) / w * 2 - 1
    y = 1 - (np.arange(h) + 0.5) / h * 2  # row 0 is the top of the image
    ndc = np.stack(np.broadcast_arrays(x[None, :], y[:, None]), axis=-1)

    def unproject(z: float) -> np.ndarray:
        clip = np.concatenate([ndc, np.full((h, w, 1), z), np.ones((h, w, 1))], axis=-1)
        world = clip @ inv.T
        return world[..., :3] / world[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    length = np.linalg.norm(far - near, axis=-1)
    return near, (far - near) / length[..., None], length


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
