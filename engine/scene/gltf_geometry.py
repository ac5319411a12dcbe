"""glTF mesh primitives as triangle lists, and their deformation on the CPU: morph targets and
skinning.

Triangles come from TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN primitives, indexed or not
(glTF 2.0, "Meshes"): strip triangle i is (v_i, v_i+1+i%2, v_i+2-i%2), which keeps every
triangle's winding; fan triangle i is (v_i+1, v_i+2, v_0). Points and lines are skipped with
one warning. Every attribute must have POSITION's count and every index must be below it.

Morph targets add displacements: p = p_0 + sum_k w_k dp_k (normals and tangents likewise, then
renormalised). Skinning (linear blend): p_world = sum_i w_i (J_i p), with the joint matrix
J_i = world(joint_i) * inverseBindMatrix_i; the skinned mesh's own node transform is ignored,
as the spec says. Weights are renormalised to sum 1 and a vertex without weight follows its
first joint.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_accessors import Accessors
from kurv.engine.scene.gltf_container import Document, quote
from kurv.engine.scene.mesh_arrays import cross

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES",
              5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}
_FLOAT = (5126,)
_IDENTITY = np.eye(4)


@dataclass
class Primitive:
    """One glTF primitive in its mesh's space: vertex attributes and triangles."""

    positions: np.ndarray  # (n, 3)
    triangles: np.ndarray  # (m, 3) int64 vertex indices
    normals: np.ndarray | None = None  # (n, 3)
    tangents: np.ndarray | None = None  # (n, 4): xyz and the bitangent sign w
    texcoords: list[np.ndarray] = field(default_factory=list)  # TEXCOORD_0, _1, ...: (n, 2)
    colors: np.ndarray | None = None  # COLOR_0 as linear RGBA (n, 4)
    joints: np.ndarray | None = None  # (n, 4) int64 indices into the skin's joints
    weights: np.ndarray | None = None  # (n, 4), rows summing to 1
    targets: list[dict[str, np.ndarray]] = field(default_factory=list)  # POSITION/NORMAL/...
    material: int | None = None
    mode: int = TRIANGLES

    def morphed(self, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None,
                                                           np.ndarray | None]:
        """(positions, normals, tangents) with the morph targets applied at `weights`."""
        p, n, t = self.positions, self.normals, self.tangents
        if not self.targets or weights is None or not np.any(weights):
            return p, n, t
        p = p + sum(w * tg["POSITION"] for w, tg in zip(weights, self.targets, strict=True)
                    if "POSITION" in tg)
        if n is not None:
            n = n + sum(w * tg["NORMAL"] for w, tg in zip(weights, self.targets, strict=True)
                        if "NORMAL" in tg)
            n = _normalise(n)
        if t is not None:
            xyz = t[:, :3] + sum(w * tg["TANGENT"] for w, tg in zip(weights, self.targets,
                                                                     strict=True)
                                 if "TANGENT" in tg)
            t = np.c_[_normalise(xyz), t[:, 3]]
        return p, n, t


def _normalise(v: np.ndarray) -> np.ndarray:
    # Divide by the largest component first: the norm of huge (finite) vectors would overflow.
    big = np.max(np.abs(v), axis=1, keepdims=True)
    v = v / np.where(big > 0, big, 1)
    length = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.where(length > 0, length, 1)


def skin_matrices(joint_matrices: np.ndarray, joints: np.ndarray,
                  weights: np.ndarray) -> np.ndarray:
    """(n, 4, 4) per-vertex skinning matrices sum_i w_i J_joints[i]."""
    return np.einsum("vi,vijk->vjk", weights, joint_matrices[joints])


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points `p` (n, 3) through one (4, 4) matrix or per-point (n, 4, 4) matrices; `p`
    itself (not a copy) through the identity, the matrix of most scans' only node."""
    if m.ndim == 2 and np.array_equal(m, _IDENTITY):
        return p
    if m.ndim == 2:
        return p @ m[:3, :3].T + m[:3, 3]
    return np.einsum("vij,vj->vi", m[:, :3, :3], p) + m[:, :3, 3]


def transform_normals(m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Normals `n` through the inverse transpose of one or per-vertex matrices, unit length."""
    linear = m[..., :3, :3]
    # inverse transpose = cofactor matrix / det; the cofactors avoid inverting singular ones
    # (mesh_arrays.cross: np.cross's arithmetic without its per-call axis handling, which was
    # most of the time of a small primitive's placement)
    cof = np.stack([cross(linear[..., 1, :], linear[..., 2, :]),
                    cross(linear[..., 2, :], linear[..., 0, :]),
                    cross(linear[..., 0, :], linear[..., 1, :])], axis=-2)
    det = np.einsum("...i,...i->...", linear[..., 0, :], cof[..., 0, :])
    cof = cof * np.sign(det)[..., None, None]  # keep the facing for mirroring transforms
    # n' = L^-T n = cof n / det, per row vector: n @ cof^T
    if linear.ndim == 2 and np.array_equal(m, _IDENTITY):
        return _normalise(n)
    out = n @ cof.T if linear.ndim == 2 else np.einsum("vkj,vj->vk", cof, n)
    return _normalise(out)


def read_mesh(doc: Document, accessors: Accessors, index: int) -> tuple[list[Primitive],
                                                                         np.ndarray]:
    """Mesh `index`'s triangle primitives (points and lines skipped) and default weights."""
    mesh = doc.gltf.meshes[index]
    prims = mesh.primitives
    if not isinstance(prims, list) or not prims:
        raise doc.error(f"mesh {index} has no primitives")
    out = []
    targets = 0
    for p_index, prim in enumerate(prims):
        what = f"mesh {index} primitive {p_index}"
        mode = TRIANGLES if prim.mode is None else prim.mode
        if not isinstance(mode, int) or isinstance(mode, bool) or mode not in MODE_NAMES:
            raise doc.error(f"{what} has mode {quote(mode)} (glTF allows 0 to 6)")
        # the mesh's morph target count, skipped primitives included (glTF: all primitives
        # of a mesh have the same number of targets)
        targets = max(targets, len(prim.targets) if isinstance(prim.targets, list) else 0)
        if mode < TRIANGLES:
            doc.warn(f"skipping {MODE_NAMES[mode]} primitives (kurv draws triangles only)")
            continue
        primitive = read_primitive(doc, accessors, prim, mode, what)
        if primitive is not None:
            out.append(primitive)
    weights = np.zeros(targets)
    for prim in out:  # a primitive with fewer targets than the mesh: the rest are zero
        prim.targets += [{} for _ in range(targets - len(prim.targets))]
    if mesh.weights:
        from kurv.engine.scene.gltf_nodes import numbers

        if not isinstance(mesh.weights, list):
            raise doc.error(f"mesh {index}'s weights must be an array of numbers")
        weights = numbers(doc, mesh.weights, len(mesh.weights), f"mesh {index}'s weights")
        if len(weights) != targets:
            raise doc.error(f"mesh {index} has {len(weights)} default weights for {targets} "
                            "morph targets")
    return out, weights


def _attributes(prim: Any) -> dict[str, Any]:
    attributes = prim.attributes
    return dict(vars(attributes)) if attributes is not None and hasattr(attributes,
                                                                        "__dict__") else {}


def read_primitive(doc: Document, accessors: Accessors, prim: Any, mode: int,
                   what: str) -> Primitive | None:
    """One primitive's attributes and triangles; None (with a warning) without POSITION."""
    attributes = {k: v for k, v in _attributes(prim).items() if v is not None}
    if "POSITION" not in attributes:
        doc.warn(f"skipping {what}: it has no POSITION attribute")
        return None
    positions = accessors.floats(attributes["POSITION"], f"{what} POSITION", ("VEC3",))
    count = len(positions)
    bad = int(np.count_nonzero(~np.isfinite(positions).all(axis=1)))
    if bad:
        raise doc.error(f"{what} has {bad} vertices with NaN or infinite coordinates")

    def attribute(key: str, types: tuple[str, ...]) -> np.ndarray | None:
        if key not in attributes:
            return None
        data = accessors.floats(attributes[key], f"{what} {key}", types)
        if len(data) != count:
            raise doc.error(f"{what}: {key} has {len(data)} elements, POSITION has {count}")
        if not np.isfinite(data).all():
            raise doc.error(f"{what}: {key} has NaN or infinite entries")
        return data

    normals = attribute("NORMAL", ("VEC3",))
    tangents = attribute("TANGENT", ("VEC4",))
    texcoords: list[np.ndarray] = []
    while f"TEXCOORD_{len(texcoords)}" in attributes:
        uv = attribute(f"TEXCOORD_{len(texcoords)}", ("VEC2",))
        assert uv is not None
        texcoords.append(uv)
    colors = attribute("COLOR_0", ("VEC3", "VEC4"))
    if colors is not None and colors.shape[1] == 3:
        colors = np.c_[colors, np.ones(count)]
    joints = weights = None
    if "JOINTS_0" in attributes and "WEIGHTS_0" in attributes:
        joints = accessors.integers(attributes["JOINTS_0"], f"{what} JOINTS_0", ("VEC4",))
        if len(joints) != count:
            raise doc.error(f"{what}: JOINTS_0 has {len(joints)} elements, POSITION has {count}")
        weights = attribute("WEIGHTS_0", ("VEC4",))
        assert weights is not None
        if np.any(weights < 0):
            raise doc.error(f"{what}: WEIGHTS_0 has negative weights")
        total = weights.sum(axis=1, keepdims=True)
        weights = np.where(total > 0, weights / np.where(total > 0, total, 1),
                           np.array([1.0, 0, 0, 0]))
        if "JOINTS_1" in attributes:
            doc.warn("ignoring skin influences beyond 4 per vertex (JOINTS_1, WEIGHTS_1)")
    targets = _targets(doc, accessors, prim, count, what)
    triangles = _triangles(doc, accessors, prim, mode, count, what)
    material = prim.material
    if material is not None and (not isinstance(material, int) or isinstance(material, bool)
                                 or not 0 <= material < len(doc.gltf.materials)):
        raise doc.error(f"{what} uses material {quote(material)}, which does not exist")
    return Primitive(positions=positions, triangles=triangles, normals=normals,
                     tangents=tangents, texcoords=texcoords, colors=colors, joints=joints,
                     weights=weights, targets=targets, material=material, mode=mode)


def _targets(doc: Document, accessors: Accessors, prim: Any, count: int,
             what: str) -> list[dict[str, np.ndarray]]:
    raw = prim.targets or []
    if not isinstance(raw, list):
        raise doc.error(f"{what}'s targets must be an array")
    if len(raw) > limits.MAX_MORPH_TARGETS:
        raise doc.error(f"{what} has {len(raw)} morph targets, more than kurv reads "
                        f"(MAX_MORPH_TARGETS = {limits.MAX_MORPH_TARGETS})")
    out = []
    for t_index, target in enumerate(raw):
        entries = target if isinstance(target, dict) else getattr(target, "__dict__", None)
        if not isinstance(entries, dict):
            raise doc.error(f"{what} morph target {t_index} must be an object")
        decoded = {}
        for key in ("POSITION", "NORMAL", "TANGENT"):
            if entries.get(key) is not None:
                data = accessors.floats(entries[key], f"{what} morph target {t_index} {key}",
                                        ("VEC3",))
                if len(data) != count or not np.isfinite(data).all():
                    raise doc.error(f"{what} morph target {t_index}: {key} must have {count} "
                                    "finite elements")
                decoded[key] = data
        out.append(decoded)
    return out


def triangle_count(doc: Document, accessors: Accessors, prim: Any) -> tuple[int, int]:
    """(triangles, vertices) a triangle primitive will have, from its accessors' counts alone
    (nothing decoded), for the limits checked before any geometry is read."""
    attributes = _attributes(prim)
    if attributes.get("POSITION") is None:
        return 0, 0
    vertices = accessors.info(attributes["POSITION"], "POSITION")[3]
    n = vertices if prim.indices is None else accessors.info(prim.indices, "indices")[3]
    mode = TRIANGLES if prim.mode is None else prim.mode
    triangles = n // 3 if mode == TRIANGLES else max(n - 2, 0)
    return triangles, vertices


RESTART_VALUES = {5121: 0xFF, 5123: 0xFFFF, 5125: 0xFFFFFFFF}  # by index componentType


def _warn_restart_values(doc: Document, accessors: Accessors, accessor: Any,
                         index: np.ndarray, what: str) -> None:
    """One warning when indices hold their type's primitive-restart value (all bits set),
    which glTF 2.0 forbids: APIs that restart primitives there would draw the file otherwise."""
    restart = RESTART_VALUES.get(accessors.info(accessor, f"{what} indices")[0])
    hits = int(np.count_nonzero(index == restart)) if restart is not None else 0
    if hits:
        doc.warn(f"{what}: indices accessor {accessor} holds the primitive-restart value "
                 f"{restart} {hits} times, which glTF forbids (read as an ordinary index)")


def _triangles(doc: Document, accessors: Accessors, prim: Any, mode: int, count: int,
               what: str) -> np.ndarray:
    if prim.indices is None:
        index = np.arange(count, dtype=np.int64)
    else:
        index = accessors.integers(prim.indices, f"{what} indices")[:, 0]
        _warn_restart_values(doc, accessors, prim.indices, index, what)
        if len(index) and int(index.max()) >= count:
            raise doc.error(f"{what} has index {int(index.max())}, past its {count} vertices")
    n = len(index)
    if mode == TRIANGLES:
        if n % 3:
            doc.warn(f"{what} has {n} indices, not a multiple of 3 (the last "
                     f"{n % 3} are ignored)")
        return index[: n - n % 3].reshape(-1, 3)
    i = np.arange(max(n - 2, 0))
    if mode == TRIANGLE_STRIP:
        odd = i % 2
        return np.stack([index[i], index[i + 1 + odd], index[i + 2 - odd]], axis=1)
    return np.stack([index[i + 1], index[i + 2], np.full_like(i, index[0])], axis=1)  # fan
