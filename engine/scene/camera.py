"""The perspective look-at camera (pyglm) and framing a scene's bounds.

World units are the model's units; +y is up unless the scene says otherwise (glTF convention).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pyglm import glm

from kurv.engine.params import param

# The fitted camera's default view: a three-quarter view, 45 degrees round from the front (+z)
# towards +x and 25 degrees above the horizon (docs/scene-format.md, "[camera]").
THREE_QUARTER = (45.0, 25.0)  # azimuth, elevation in degrees
MAX_ELEVATION = 89.0  # |elevation| of an orbit: at 90 the view runs along up (no image)


def orbit_direction(azimuth: float, elevation: float,
                    up: tuple = (0.0, 1.0, 0.0)) -> tuple[float, float, float]:
    """The unit vector from a target towards an eye at `azimuth` and `elevation` (degrees).

    Elevation is the angle above the plane perpendicular to `up`; azimuth turns about `up`,
    0 being the front, 90 the right. For up = +y (glTF's), the front is +z and the right +x:
    (cos el sin az, sin el, cos el cos az). For another up, the front is +z made perpendicular
    to up (or -y when up is along z, as in CAD files) and the right is up x front.
    """
    u = np.asarray(up, dtype=np.float64)
    u = u / np.linalg.norm(u)
    front = np.array([0.0, 0.0, 1.0])
    if abs(front @ u) > 0.99:
        front = np.array([0.0, -1.0, 0.0])
    front = front - (front @ u) * u
    front /= np.linalg.norm(front)
    right = np.cross(u, front)
    az, el = math.radians(azimuth), math.radians(elevation)
    d = math.cos(el) * (math.cos(az) * front + math.sin(az) * right) + math.sin(el) * u
    return tuple(float(round(v, 12)) for v in d)  # type: ignore[return-value]

MIN_RELATIVE_DISTANCE = 1e-6  # eye to target, relative to their coordinates (float32: 1.2e-7)
MIN_DEPTH_SEPARATION = 1e-6  # far - near, relative to far


@dataclass(frozen=True)
class Camera:
    """A perspective camera looking from `eye` at `target`.

    Its fields are declared parameters, so a scene file's ``[camera]`` table is read and checked
    by the same code as an effect's parameters.
    """

    eye: tuple = param((0.0, 0.0, 3.0), doc="Camera position", unit="world units")
    target: tuple = param((0.0, 0.0, 0.0), doc="Point looked at", unit="world units")
    up: tuple = param((0.0, 1.0, 0.0), doc="Up direction (need not be unit length)")
    fov: float = param(45.0, 1.0, 170.0, unit="degrees", doc="Vertical field of view")
    near: float = param(0.01, 1e-6, None, unit="world units", doc="Near clip distance")
    far: float = param(100.0, 1e-5, None, unit="world units", doc="Far clip distance")

    def validate(self, where: str = "camera") -> None:
        """Raise ValueError for a camera that cannot make an image (described in words).

        Beyond the obvious (eye equal to target, up along the view, far not beyond near), the
        camera must survive float32, which the GL matrices are in: its values finite, eye and
        target apart by more than float32 can lose (`MIN_RELATIVE_DISTANCE` of their
        magnitude), near and far apart by more than `MIN_DEPTH_SEPARATION` of far, and both
        matrices finite in float32 (eye or target near 1e38 overflow).
        """
        values = np.array([*self.eye, *self.target, *self.up, self.fov, self.near, self.far],
                          dtype=np.float64)
        if not np.isfinite(values).all():
            raise ValueError(f"{where}: eye, target, up, fov, near and far must be finite numbers")
        eye, target = np.asarray(self.eye, np.float64), np.asarray(self.target, np.float64)
        with np.errstate(over="ignore", invalid="ignore"):
            forward = target - eye
            distance = float(np.linalg.norm(forward))
            magnitude = float(np.max(np.abs([eye, target])))
        if not np.isfinite(distance):
            raise ValueError(f"{where}: eye and target are too far apart (coordinates up to "
                             f"{magnitude:g} world units overflow)")
        if distance <= max(MIN_RELATIVE_DISTANCE * magnitude, 1e-30):
            raise ValueError(f"{where}: eye and target are the same point (or too close for "
                             "their magnitude)")
        up = np.asarray(self.up, np.float64)
        up_length = float(np.linalg.norm(up))
        if up_length == 0 or not np.isfinite(up_length) or np.linalg.norm(
                np.cross(forward / distance, up / up_length)) < 1e-6:
            raise ValueError(f"{where}: up is parallel to the viewing direction (or zero)")
        if self.far <= self.near:
            raise ValueError(
                f"{where}: far ({self.far:g}) must be greater than near ({self.near:g})"
            )
        if (self.far - self.near) < MIN_DEPTH_SEPARATION * self.far:
            raise ValueError(f"{where}: near ({self.near:g}) and far ({self.far:g}) are too close "
                             "to tell depths apart")
        if not 0 < self.fov < 180:
            raise ValueError(f"{where}: fov ({self.fov:g}) must be between 0 and 180 degrees")
        with np.errstate(over="ignore", invalid="ignore"):
            matrices = np.array([np.array(self.view_matrix()), np.array(self.projection(1.0))])
        if not np.isfinite(matrices).all():
            raise ValueError(f"{where}: the view does not fit in float32 (coordinates up to "
                             f"{magnitude:g} world units)")

    def view_matrix(self) -> glm.mat4:
        """World to view transform (right-handed, looking down -z)."""
        return glm.lookAt(glm.vec3(*self.eye), glm.vec3(*self.target), glm.vec3(*self.up))

    def projection(self, aspect: float) -> glm.mat4:
        """View to clip transform for `aspect` = width / height."""
        return glm.perspective(glm.radians(self.fov), aspect, self.near, self.far)

    # The float64 versions below are what the ray-traced reference uses: pyglm's matrices are
    # float32, and inverting projection x view in float32 puts rays 0.009 px off the pixel
    # centres on a camera with far / near = 17,000 (Sponza). Same conventions as glm's lookAt
    # and perspective (right-handed, looking down -z, clip depth -1..1), row-major for numpy.

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The view's orthonormal axes in world space, float64: (right, up, forward)."""
        forward = np.subtract(self.target, self.eye, dtype=np.float64)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, np.asarray(self.up, dtype=np.float64))
        right /= np.linalg.norm(right)
        return right, np.cross(right, forward), forward

    def view_matrix64(self) -> np.ndarray:
        """`view_matrix()` in float64 as a (4, 4) numpy array (row-major: M @ column)."""
        right, up, forward = self.basis()
        eye = np.asarray(self.eye, dtype=np.float64)
        out = np.eye(4)
        out[0, :3], out[1, :3], out[2, :3] = right, up, -forward
        out[:3, 3] = -out[:3, :3] @ eye
        return out

    def projection64(self, aspect: float) -> np.ndarray:
        """`projection(aspect)` in float64 as a (4, 4) numpy array (row-major: M @ column)."""
        tan_half = math.tan(math.radians(self.fov) / 2)
        near, far = float(self.near), float(self.far)
        out = np.zeros((4, 4))
        out[0, 0] = 1 / (aspect * tan_half)
        out[1, 1] = 1 / tan_half
        out[2, 2] = -(far + near) / (far - near)
        out[2, 3] = -2 * far * near / (far - near)
        out[3, 2] = -1.0
        return out

    def sees_box(self, bounds: np.ndarray, aspect: float) -> bool:
        """Whether any of the box `bounds` ((2, 3) min and max corner) may be in view: False
        only when all eight corners lie beyond one plane of the view frustum."""
        lo, hi = np.asarray(bounds, dtype=np.float64)
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        with np.errstate(all="ignore"):
            clip = corners @ (self.projection64(aspect) @ self.view_matrix64()).T
        w = clip[:, 3]
        beyond = [clip[:, i] > w for i in range(3)] + [clip[:, i] < -w for i in range(3)]
        return not any(side.all() for side in beyond)

    @property
    def distance(self) -> float:
        """Distance from eye to target, in world units."""
        return float(np.linalg.norm(np.subtract(self.target, self.eye)))

    @classmethod
    def fit(
        cls,
        points: np.ndarray,
        aspect: float,
        fov: float = 45.0,
        direction: tuple | None = None,
        up: tuple = (0.0, 1.0, 0.0),
        margin: float = 1.08,
        min_distance: float = 0.0,
    ) -> Camera:
        """A camera that frames a set of points tightly (all vertices, or a box's corners).

        Args:
            points: (n, 3) world-space points that must be in view, world units.
            aspect: image width / height.
            fov: vertical field of view, degrees.
            direction: from the box centre towards the eye (need not be unit length); default
                the three-quarter view `THREE_QUARTER` about `up`.
            up: up direction.
            margin: how much larger than tight the framing is (1 = corners touch the border).
            min_distance: the eye is at least this far from the centre (world units; a
                turntable keeps one distance for every view).
        """
        points = np.asarray(points, dtype=np.float64)
        if not np.isfinite(points).all():
            raise ValueError("the model's positions are not finite (its transforms overflow)")
        if direction is None:
            direction = orbit_direction(*THREE_QUARTER, tuple(_unit(up, "camera.up")))
        back, up_unit = _unit(direction, "camera.direction"), _unit(up, "camera.up")
        right = np.cross(up_unit, back)
        if np.linalg.norm(right) < 1e-6:
            raise ValueError("camera.up must not be parallel to camera.direction")
        right /= np.linalg.norm(right)
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = (lo + hi) / 2
        true_up = np.cross(back, right)
        tan_v = math.tan(math.radians(fov) / 2)
        tan_h = tan_v * aspect
        rel = points - centre
        # A point at (x, y) across and z towards the eye is inside the frustum of an eye at
        # distance D when |x| <= (D - z) tan_h and |y| <= (D - z) tan_v.
        x, y, z = rel @ right, rel @ true_up, rel @ back
        dist = float(np.max(np.maximum(np.abs(x) / tan_h, np.abs(y) / tan_v) + z)) * margin
        radius = float(np.max(np.linalg.norm(rel, axis=1))) or 1.0
        dist = max(dist, 1e-3 * radius, min_distance)
        eye = centre + back * dist
        near = max(dist - radius * 1.2, dist * 1e-3, 1e-6)
        far = dist + radius * 1.5
        return cls(
            eye=tuple(float(v) for v in eye),
            target=tuple(float(v) for v in centre),
            up=tuple(float(v) for v in up),
            fov=float(fov),
            near=float(near),
            far=float(far),
        )


def rotate_about(vector: Any, axis: Any, degrees: float) -> np.ndarray:
    """`vector` turned by `degrees` about `axis` (right-handed, Rodrigues' formula)."""
    v = np.asarray(vector, dtype=np.float64)
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    a = math.radians(degrees)
    return v * math.cos(a) + np.cross(k, v) * math.sin(a) + k * (k @ v) * (1 - math.cos(a))


def turntable_cameras(start: Camera, views: int, points: np.ndarray | None = None,
                      aspect: float = 1.0) -> list[Camera]:
    """`views` cameras one turn around `start`'s target about its up axis, 360 / `views`
    degrees apart; view 0 is `start`'s direction.

    With `points` (the model's, for a fitted camera) every view is framed as `fit` frames it,
    all at the largest of their distances, so that no view crops the model and the model does
    not change size as it turns. Without, the eye keeps its distance, near and far.
    """
    target = np.asarray(start.target, dtype=np.float64)
    offset = np.asarray(start.eye, dtype=np.float64) - target
    directions = [rotate_about(offset, start.up, 360.0 * i / views) for i in range(views)]
    if points is None:
        return [dataclasses.replace(start, eye=tuple(float(v) for v in target + d))
                for d in directions]
    fits = [_fit_from(points, aspect, start, d) for d in directions]
    far_out = max(f.distance for f in fits)
    return [_fit_from(points, aspect, start, d, far_out) for d in directions]


def _fit_from(points: np.ndarray, aspect: float, like: Camera, direction: np.ndarray,
            min_distance: float = 0.0) -> Camera:
    """`Camera.fit` from `direction` with `like`'s fov and up."""
    return Camera.fit(points, aspect, fov=like.fov, direction=tuple(direction), up=like.up,
                      min_distance=min_distance)


def _unit(vector, name: str) -> np.ndarray:
    """`vector` scaled to unit length (without overflow), or ValueError naming it."""
    v = np.asarray(vector, dtype=np.float64)
    largest = float(np.max(np.abs(v))) if v.size and np.isfinite(v).all() else 0.0
    if not largest > 1e-150:
        raise ValueError(f"{name} must be a finite, non-zero vector")
    v = v / largest
    return v / np.linalg.norm(v)
