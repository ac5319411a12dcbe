"""glTF animations: channels that drive a node's translation, rotation, scale or morph weights,
sampled at a time t (seconds) with STEP, LINEAR or CUBICSPLINE interpolation.

Between keyframes t_k <= t < t_k+1, with s = (t - t_k) / (t_k+1 - t_k) (glTF 2.0, Appendix C):
  * STEP: the value of key k.
  * LINEAR: (1 - s) v_k + s v_k+1; rotations by spherical linear interpolation along the shorter
    arc (q_k+1 is negated when q_k . q_k+1 < 0).
  * CUBICSPLINE: each key stores (in-tangent a, value v, out-tangent b); with td = t_k+1 - t_k,
    p(s) = (2s^3 - 3s^2 + 1) v_k + (s^3 - 2s^2 + s) td b_k + (-2s^3 + 3s^2) v_k+1
           + (s^3 - s^2) td a_k+1; rotations are normalised afterwards.
Before the first key the first value holds, after the last the last value.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kurv.engine.scene.gltf_accessors import Accessors
from kurv.engine.scene.gltf_container import Document, quote

PATHS = {"translation": 3, "rotation": 4, "scale": 3, "weights": 1}
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")


@dataclass
class Channel:
    """One animated property: `values` (keys, n) or, for CUBICSPLINE, (keys, 3, n) holding
    (in-tangent, value, out-tangent) per key."""

    node: int
    path: str
    times: np.ndarray  # (keys,) seconds, increasing
    values: np.ndarray
    interpolation: str

    def sample(self, t: float) -> np.ndarray:
        """The property's value at time `t` seconds."""
        times, values = self.times, self.values
        cubic = self.interpolation == "CUBICSPLINE"
        point = (lambda k: values[k, 1]) if cubic else (lambda k: values[k])
        if t <= times[0] or len(times) == 1:
            return point(0).copy()
        if t >= times[-1]:
            return point(len(times) - 1).copy()
        k = int(np.searchsorted(times, t, side="right")) - 1
        td = float(times[k + 1] - times[k])
        s = (t - times[k]) / td if td > 0 else 0.0
        if self.interpolation == "STEP":
            return values[k].copy()
        if cubic:
            s2, s3 = s * s, s * s * s
            out = ((2 * s3 - 3 * s2 + 1) * values[k, 1] + (s3 - 2 * s2 + s) * td * values[k, 2]
                   + (-2 * s3 + 3 * s2) * values[k + 1, 1] + (s3 - s2) * td * values[k + 1, 0])
            if self.path == "rotation":
                out = out / (np.linalg.norm(out) or 1.0)
            return out
        if self.path == "rotation":
            return slerp(values[k], values[k + 1], s)
        return (1 - s) * values[k] + s * values[k + 1]


def slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Spherical linear interpolation of unit quaternions, along the shorter arc."""
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    dot = float(np.dot(a, b))
    if dot < 0:  # q and -q are the same rotation: take the nearer one
        b, dot = -b, -dot
    if dot > 0.9995:  # nearly equal: lerp avoids dividing by sin(theta) ~ 0
        out = a + s * (b - a)
        return out / np.linalg.norm(out)
    theta = np.arccos(min(dot, 1.0))
    return (np.sin((1 - s) * theta) * a + np.sin(s * theta) * b) / np.sin(theta)


@dataclass
class Animation:
    """A named clip: its channels and its length (the last keyframe time, seconds)."""

    name: str | None
    channels: list[Channel]

    @property
    def duration(self) -> float:
        """The clip's length: its latest keyframe time, seconds."""
        return max((float(c.times[-1]) for c in self.channels), default=0.0)


def read_animations(doc: Document, accessors: Accessors, targets: list[int]) -> list[Animation]:
    """The file's animations. `targets[n]` is the number of morph targets of node n's mesh
    (0 without one), which a weights channel must animate."""
    out = []
    nodes = len(doc.gltf.nodes)
    for a_index, anim in enumerate(doc.gltf.animations):
        what = f"animation {a_index}"
        samplers = anim.samplers or []
        channels = []
        for c_index, channel in enumerate(anim.channels or []):
            where = f"{what} channel {c_index}"
            target = getattr(channel, "target", None)
            path = getattr(target, "path", None)
            node = getattr(target, "node", None)
            if not isinstance(path, str) or path not in PATHS:
                if isinstance(path, str):  # e.g. KHR_animation_pointer's "pointer"
                    doc.warn(f"ignoring animation channels with path {quote(path)}")
                    continue
                raise doc.error(f"{where} has no valid target path")
            if node is None:
                continue  # a channel without a node targets something an extension defines
            if not isinstance(node, int) or isinstance(node, bool) or not 0 <= node < nodes:
                raise doc.error(f"{where} targets node {quote(node)}, which does not exist")
            s_index = channel.sampler
            if (not isinstance(s_index, int) or isinstance(s_index, bool)
                    or not 0 <= s_index < len(samplers)):
                raise doc.error(f"{where} uses sampler {quote(s_index)}, which does not exist")
            if path != "weights" and doc.gltf.nodes[node].matrix is not None:
                doc.warn(f"ignoring animation of node {node}, which has a matrix (glTF "
                         "animates only TRS nodes)")
                continue
            if path == "weights" and targets[node] == 0:
                doc.warn(f"ignoring a weights animation of node {node}, whose mesh has no "
                         "morph targets")
                continue
            channels.append(_read_channel(doc, accessors, samplers[s_index], node, path,
                                          targets[node], f"{where}'s sampler"))
        out.append(Animation(anim.name if isinstance(anim.name, str) else None, channels))
    return out


def _read_channel(doc: Document, accessors: Accessors, sampler: Any, node: int, path: str,
                  morph_targets: int, what: str) -> Channel:
    interpolation = sampler.interpolation or "LINEAR"
    if interpolation not in INTERPOLATIONS:
        raise doc.error(f"{what} has interpolation {quote(interpolation)} (glTF allows "
                        f"{', '.join(INTERPOLATIONS)})")
    times = accessors.floats(sampler.input, f"{what} input", ("SCALAR",))[:, 0]
    if not np.isfinite(times).all():
        raise doc.error(f"{what}'s keyframe times have NaN or infinite entries")
    if len(times) > 1 and np.any(np.diff(times) <= 0):
        raise doc.error(f"{what}'s keyframe times must strictly increase")
    width = morph_targets if path == "weights" else PATHS[path]
    types = ("SCALAR",) if path == "weights" else ("VEC4",) if path == "rotation" else ("VEC3",)
    values = accessors.floats(sampler.output, f"{what} output", types)
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    expected = len(times) * per_key * (width if path == "weights" else 1)
    if values.size // values.shape[1] != expected:
        raise doc.error(f"{what} has {len(values)} output values for {len(times)} keyframes "
                        f"(expected {expected})")
    if not np.isfinite(values).all():
        raise doc.error(f"{what}'s output has NaN or infinite entries")
    values = values.reshape(len(times), per_key, width) if per_key == 3 else values.reshape(
        len(times), width)
    if path == "rotation":
        lengths = np.linalg.norm(values, axis=-1, keepdims=True)
        if not (lengths > 1e-6).all() and per_key == 1:
            raise doc.error(f"{what} has a rotation key that is not a unit quaternion")
        if per_key == 1:
            values = values / lengths
    return Channel(node=node, path=path, times=times, values=values, interpolation=interpolation)
