"""The demo's orbit camera: yaw and pitch about a target point, a distance, pan and zoom,
and how mouse drags, the wheel and held keys move it (`NAVIGATION`).

`Orbit` converts to and from `engine.camera.Camera`, so the camera of a scene file, one fitted to
the scene (`Camera.fit`) and the one written back into a scene file by the demo's screenshot are
the camera the orbit shows. Angles are radians; lengths are world units.

The eye sits at ``target + distance * d`` with the unit direction
``d = cos(pitch) (cos(yaw) e1 + sin(yaw) e2) + sin(pitch) up``, where (e1, e2, up) is a fixed
right-handed frame around the up axis, chosen so that a positive yaw step moves the eye towards
the camera's right.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from kurv.engine.scene.camera import Camera

MAX_PITCH = math.radians(89.0)  # stay off the poles, where yaw is undefined
MIN_DISTANCE = 1e-4
ORBIT_RADIANS_PER_PIXEL = math.radians(0.3)
ORBIT_RADIANS_PER_SECOND = math.radians(90.0)
ZOOM_PER_WHEEL_STEP = 0.85
ZOOM_PER_SECOND = 0.35  # distance factor per second of holding a zoom key
PAN_VIEWPORTS_PER_SECOND = 0.5

NAVIGATION = (  # (what, how): the mouse and keys that move the camera (tools/demo/app.py)
    ("orbit", "left drag, arrow keys"),
    ("pan", "right or middle drag, Shift+left drag, Shift+arrow keys"),
    ("zoom", "wheel, +/- or PageUp/PageDown"),
    ("quit", "Esc"),
)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@dataclass
class Orbit:
    """An orbiting camera.

    Attributes:
        target: the point orbited and looked at (world units).
        distance: from the target to the eye (world units).
        yaw: angle about `up`, radians.
        pitch: elevation above the plane normal to `up`, radians.
        up: unit up axis.
        fov: vertical field of view, degrees.
    """

    target: np.ndarray
    distance: float
    yaw: float
    pitch: float
    up: np.ndarray
    fov: float = 45.0

    @classmethod
    def from_camera(cls, camera: Camera) -> Orbit:
        """The orbit whose eye, target, up and fov are the camera's."""
        up = _unit(camera.up)
        offset = np.subtract(camera.eye, camera.target)
        distance = float(np.linalg.norm(offset))
        d = offset / distance
        e1, e2 = _frame(up)
        pitch = math.asin(float(np.clip(d @ up, -1.0, 1.0)))
        yaw = math.atan2(float(d @ e2), float(d @ e1))
        return cls(np.asarray(camera.target, dtype=np.float64), distance, yaw, pitch, up,
                   float(camera.fov))

    # -- where it is ------------------------------------------------------------------------

    @property
    def direction(self) -> np.ndarray:
        """Unit vector from the target to the eye."""
        e1, e2 = _frame(self.up)
        cp = math.cos(self.pitch)
        return (cp * (math.cos(self.yaw) * e1 + math.sin(self.yaw) * e2)
                + math.sin(self.pitch) * self.up)

    @property
    def eye(self) -> np.ndarray:
        """The eye position (world units)."""
        return self.target + self.distance * self.direction

    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's unit right and up vectors in world space."""
        forward = -self.direction
        right = _unit(np.cross(forward, self.up))
        return right, np.cross(right, forward)

    def camera(self, near: float, far: float) -> Camera:
        """This view as a Camera with the given clip distances (world units)."""
        return Camera(eye=tuple(float(v) for v in self.eye),
                      target=tuple(float(v) for v in self.target),
                      up=tuple(float(v) for v in self.up),
                      fov=self.fov, near=float(near), far=float(far))

    def world_per_pixel(self, viewport_height: int) -> float:
        """World units per pixel at the target's depth, for a viewport `viewport_height` high."""
        return 2.0 * self.distance * math.tan(math.radians(self.fov) / 2) / max(viewport_height, 1)

    # -- moving -----------------------------------------------------------------------------

    def rotate(self, d_yaw: float, d_pitch: float) -> None:
        """Orbit: positive `d_yaw` moves the eye to its right, positive `d_pitch` moves it up."""
        self.yaw = math.remainder(self.yaw + d_yaw, 2 * math.pi)
        self.pitch = float(np.clip(self.pitch + d_pitch, -MAX_PITCH, MAX_PITCH))

    def pan(self, right: float, up: float) -> None:
        """Move eye and target together along the camera's right and up (world units)."""
        r, u = self.basis()
        self.target = self.target + right * r + up * u

    def zoom(self, factor: float) -> None:
        """Scale the distance to the target (factor < 1 moves closer)."""
        self.distance = max(self.distance * factor, MIN_DISTANCE)

    # -- input (NAVIGATION) -------------------------------------------------------------------

    def drag(self, dx: float, dy: float, pan: bool, viewport_height: int) -> None:
        """A mouse drag of (dx, dy) pixels: orbit, or pan so the scene follows the cursor."""
        if pan:
            scale = self.world_per_pixel(viewport_height)
            self.pan(-dx * scale, dy * scale)
        else:
            self.rotate(-dx * ORBIT_RADIANS_PER_PIXEL, dy * ORBIT_RADIANS_PER_PIXEL)

    def scroll(self, steps: float) -> None:
        """Zoom by mouse-wheel steps (positive: closer)."""
        self.zoom(ZOOM_PER_WHEEL_STEP ** steps)

    def navigate(self, held: Iterable[str], shift: bool, dt: float,
                 viewport_height: int) -> None:
        """Move for the navigation keys held (moderngl-window key names) over `dt` seconds."""
        held = set(held)
        x = ("RIGHT" in held) - ("LEFT" in held)
        y = ("UP" in held) - ("DOWN" in held)
        zoom = bool(held & {"MINUS", "PAGE_DOWN"}) - bool(held & {"EQUAL", "PAGE_UP"})
        if shift:
            pixels = PAN_VIEWPORTS_PER_SECOND * viewport_height * dt
            self.drag(-x * pixels, y * pixels, True, viewport_height)
        else:
            self.rotate(x * ORBIT_RADIANS_PER_SECOND * dt, y * ORBIT_RADIANS_PER_SECOND * dt)
        if zoom:
            self.zoom(ZOOM_PER_SECOND ** (-zoom * dt))


def _frame(up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit e1, e2 normal to `up`, with e2 = up x e1 (so (e1, e2) turns towards the right)."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(up[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = _unit(helper - (helper @ up) * up)
    return e1, np.cross(up, e1)
