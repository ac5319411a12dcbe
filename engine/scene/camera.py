"""The perspective look-at camera (pyglm) and framing a scene's bounds.

World units are the model's units; +y is up unless the scene says otherwise (glTF convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyglm import glm

from kurv.engine.params import param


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
        """Raise ValueError for a camera that cannot make an image (described in words)."""
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) < 1e-12:
            raise ValueError(f"{where}: eye and target are the same point")
        if np.linalg.norm(np.cross(forward, self.up)) < 1e-9 * np.linalg.norm(forward):
            raise ValueError(f"{where}: up is parallel to the viewing direction (or zero)")
        if self.far <= self.near:
            raise ValueError(
                f"{where}: far ({self.far:g}) must be greater than near ({self.near:g})"
            )

    def view_matrix(self) -> glm.mat4:
        """World to view transform (right-handed, looking down -z)."""
        return glm.lookAt(glm.vec3(*self.eye), glm.vec3(*self.target), glm.vec3(*self.up))

    def projection(self, aspect: float) -> glm.mat4:
        """View to clip transform for `aspect` = width / height."""
        return glm.perspective(glm.radians(self.fov), aspect, self.near, self.far)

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
        direction: tuple = (0.35, 0.3, 1.0),
        up: tuple = (0.0, 1.0, 0.0),
        margin: float = 1.08,
    ) -> Camera:
        """A camera that frames a set of points tightly (all vertices, or a box's corners).

        Args:
            points: (n, 3) world-space points that must be in view, world units.
            aspect: image width / height.
            fov: vertical field of view, degrees.
            direction: from the box centre towards the eye (need not be unit length).
            up: up direction.
            margin: how much larger than tight the framing is (1 = corners touch the border).
        """
        points = np.asarray(points, dtype=np.float64)
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre = (lo + hi) / 2
        back = np.asarray(direction, dtype=np.float64)
        back /= np.linalg.norm(back)
        right = np.cross(up, back)
        right /= np.linalg.norm(right)
        true_up = np.cross(back, right)
        tan_v = math.tan(math.radians(fov) / 2)
        tan_h = tan_v * aspect
        rel = points - centre
        # A point at (x, y) across and z towards the eye is inside the frustum of an eye at
        # distance D when |x| <= (D - z) tan_h and |y| <= (D - z) tan_v.
        x, y, z = rel @ right, rel @ true_up, rel @ back
        dist = float(np.max(np.maximum(np.abs(x) / tan_h, np.abs(y) / tan_v) + z)) * margin
        radius = float(np.max(np.linalg.norm(rel, axis=1))) or 1.0
        dist = max(dist, 1e-3 * radius)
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
