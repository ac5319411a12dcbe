"""The glTF node hierarchy: local transforms (TRS or matrix), the tree walked without
recursion, world matrices, and the cameras the nodes carry.

glTF nodes form disjoint trees: a node has at most one parent and the scene's nodes are roots.
A node's local matrix is its `matrix` (column-major in the file) or T * R * S from its
translation, rotation (unit quaternion x, y, z, w) and scale. World = parent's world * local,
computed parents first along the order of an explicit-stack depth-first walk. A node with two
parents, a cycle, a hierarchy deeper than MAX_NODE_DEPTH or more than MAX_NODES nodes is
refused; so are non-finite transforms, before and after composition (an overflow).
Cameras look down their node's local -z with +y up (glTF 2.0, "Cameras").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_container import Document, quote


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def numbers(doc: Document, value: Any, count: int, what: str) -> np.ndarray:
    """`value` as `count` finite float64 numbers, or a SceneError naming `what`."""
    if (not isinstance(value, list | tuple) or len(value) != count
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)):
        raise doc.error(f"{what} must be an array of {count} numbers")
    out = np.array(value, dtype=np.float64)
    if not np.isfinite(out).all():
        raise doc.error(f"{what} has NaN or infinite entries")
    return out


def quaternion_matrix(q: np.ndarray) -> np.ndarray:
    """The 3x3 rotation of unit quaternions `q` (..., 4) in glTF's (x, y, z, w) order."""
    x, y, z, w = np.moveaxis(np.asarray(q, np.float64), -1, 0)
    out = np.empty(np.shape(q)[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def trs_matrix(translation: np.ndarray, rotation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The 4x4 matrix T * R * S."""
    m = np.eye(4)
    m[:3, :3] = quaternion_matrix(rotation) * scale  # scales the columns: R @ diag(s)
    m[:3, 3] = translation
    return m


@dataclass
class NodeTransform:
    """A node's local transform: either a fixed matrix or translation, rotation, scale."""

    matrix: np.ndarray | None  # (4, 4), or None for TRS
    translation: np.ndarray
    rotation: np.ndarray  # unit quaternion (x, y, z, w)
    scale: np.ndarray

    def local(self) -> np.ndarray:
        """The local 4x4 matrix."""
        if self.matrix is not None:
            return self.matrix
        return trs_matrix(self.translation, self.rotation, self.scale)


@dataclass
class Hierarchy:
    """The nodes of the chosen scene, parents before children."""

    transforms: list[NodeTransform]  # per node of the file
    parent: np.ndarray  # (nodes,) parent index, -1 for a root
    order: list[int]  # the scene's nodes, every parent before its children
    depth: int  # the deepest level (roots are level 1)

    def world(self, transforms: list[NodeTransform] | None = None) -> np.ndarray:
        """(nodes, 4, 4) world matrices of the scene's nodes (identity for the others), from
        `transforms` (an animated pose) or the file's own."""
        transforms = transforms or self.transforms
        world = np.tile(np.eye(4), (len(self.transforms), 1, 1))
        with np.errstate(over="ignore", invalid="ignore"):  # the caller checks isfinite
            for node in self.order:
                local = transforms[node].local()
                p = self.parent[node]
                world[node] = local if p < 0 else world[p] @ local
        return world


def read_transform(doc: Document, index: int) -> NodeTransform:
    """Node `index`'s local transform, every number checked."""
    node = doc.gltf.nodes[index]
    what = f"node {index}"
    if node.matrix is not None:
        if any(v is not None for v in (node.translation, node.rotation, node.scale)):
            doc.warn(f"{what} has both a matrix and TRS (the matrix is used)")
        m = numbers(doc, node.matrix, 16, f"{what}'s matrix").reshape(4, 4).T  # column-major
        return NodeTransform(m, np.zeros(3), np.array([0.0, 0, 0, 1]), np.ones(3))
    t = np.zeros(3) if node.translation is None else numbers(doc, node.translation, 3,
                                                             f"{what}'s translation")
    r = (np.array([0.0, 0, 0, 1]) if node.rotation is None
         else numbers(doc, node.rotation, 4, f"{what}'s rotation"))
    with np.errstate(over="ignore"):
        length = float(np.linalg.norm(r))
    if not 1e-6 < length < 1e6:  # a unit quaternion, give or take an exporter's rounding
        raise doc.error(f"{what}'s rotation is not a unit quaternion (length {length:g})")
    s = np.ones(3) if node.scale is None else numbers(doc, node.scale, 3, f"{what}'s scale")
    return NodeTransform(None, t, r / length, s)


def read_hierarchy(doc: Document) -> Hierarchy:
    """The chosen scene's node tree (see the module doc for what is refused)."""
    nodes = doc.gltf.nodes
    if len(nodes) > limits.MAX_NODES:
        raise doc.error(f"the file has {len(nodes)} nodes, more than kurv reads "
                        f"(MAX_NODES = {limits.MAX_NODES})")
    parent = np.full(len(nodes), -1, dtype=np.int64)
    for index, node in enumerate(nodes):
        children = node.children or []
        if not isinstance(children, list):
            raise doc.error(f"node {index}'s children must be an array")
        for child in children:
            if not _is_int(child) or not 0 <= child < len(nodes):
                raise doc.error(f"node {index} has child {quote(child)}, which does not exist "
                                f"({len(nodes)} nodes)")
            if child == index:
                raise doc.error(f"node {index} is its own child (the hierarchy has a cycle)")
            if parent[child] >= 0:
                raise doc.error(f"node {child} has two parents ({parent[child]} and {index}); "
                                "glTF nodes form trees")
            parent[child] = index
    roots = _scene_roots(doc, parent)
    order: list[int] = []
    stack = [(root, 1) for root in reversed(roots)]
    deepest = 0
    seen = np.zeros(len(nodes), dtype=bool)
    while stack:
        node, level = stack.pop()
        if level > limits.MAX_NODE_DEPTH:
            raise doc.error(f"the node hierarchy is more than {limits.MAX_NODE_DEPTH} levels "
                            f"deep (MAX_NODE_DEPTH)")
        if seen[node]:
            raise doc.error(f"node {node} appears twice in the scene")
        seen[node] = True
        deepest = max(deepest, level)
        order.append(node)
        stack.extend((child, level + 1) for child in reversed(nodes[node].children or []))
    # With one parent each, a node that no parentless node reaches is on a cycle.
    reachable = np.zeros(len(nodes), dtype=bool)
    for start in np.flatnonzero(parent < 0):
        todo = [int(start)]
        while todo:
            n = todo.pop()
            reachable[n] = True
            todo.extend(nodes[n].children or [])
    if not reachable.all():
        raise doc.error(f"the node hierarchy has a cycle through node "
                        f"{int(np.flatnonzero(~reachable)[0])}")
    transforms = [read_transform(doc, i) for i in range(len(nodes))]
    return Hierarchy(transforms=transforms, parent=parent, order=order, depth=deepest)


def _scene_roots(doc: Document, parent: np.ndarray) -> list[int]:
    scenes = doc.gltf.scenes
    if not scenes and doc.gltf.scene is not None:
        raise doc.error(f"scene {quote(doc.gltf.scene)} does not exist (the file has no scenes)")
    if not scenes:
        return [int(i) for i in np.flatnonzero(parent < 0)]  # no scene: every root node
    index = doc.gltf.scene if doc.gltf.scene is not None else 0
    if not _is_int(index) or not 0 <= index < len(scenes):
        raise doc.error(f"scene {quote(index)} does not exist ({len(scenes)} scenes)")
    roots = scenes[index].nodes or []
    if not isinstance(roots, list):
        raise doc.error(f"scene {index}'s nodes must be an array")
    for root in roots:
        if not _is_int(root) or not 0 <= root < len(parent):
            raise doc.error(f"scene {index} lists node {quote(root)}, which does not exist")
        if parent[root] >= 0:
            raise doc.error(f"scene {index} lists node {root} as a root, but it is a child of "
                            f"node {parent[root]}")
    return list(roots)


@dataclass(frozen=True)
class CameraModel:
    """A camera of the file (glTF 2.0 "Cameras"), distances in the file's units.

    Perspective: `yfov` radians, `aspect` (None: the image's), `znear`, `zfar` (None: an
    infinite projection). Orthographic: half extents `xmag`, `ymag`, `znear`, `zfar`.
    """

    type: str  # "perspective" or "orthographic"
    name: str | None
    znear: float
    zfar: float | None
    yfov: float = 0.0
    aspect: float | None = None
    xmag: float = 0.0
    ymag: float = 0.0


def read_cameras(doc: Document) -> list[CameraModel]:
    """The file's cameras, each number checked."""
    out = []
    for index, cam in enumerate(doc.gltf.cameras):
        what = f"camera {index}"

        def number(value: Any, key: str, positive: bool = True, optional: bool = False,
                   what: str = what):
            if value is None and optional:
                return None
            if (not isinstance(value, int | float) or isinstance(value, bool)
                    or not math.isfinite(value) or (positive and not value > 0)):
                kind = "a positive number" if positive else "a finite non-zero number"
                raise doc.error(f"{what}'s {key} must be {kind}, not {quote(value)}")
            return float(value)

        if cam.type == "perspective" and cam.perspective is not None:
            p = cam.perspective
            yfov = number(p.yfov, "yfov")
            if yfov >= math.pi:
                raise doc.error(f"{what}'s yfov {yfov:g} is not below pi radians")
            znear = number(p.znear, "znear")
            zfar = number(p.zfar, "zfar", optional=True)
            if zfar is not None and zfar <= znear:
                raise doc.error(f"{what}'s zfar ({zfar:g}) must be greater than znear "
                                f"({znear:g})")
            out.append(CameraModel("perspective", cam.name, znear, zfar, yfov=yfov,
                                   aspect=number(p.aspectRatio, "aspectRatio", optional=True)))
        elif cam.type == "orthographic" and cam.orthographic is not None:
            o = cam.orthographic
            xmag = number(o.xmag, "xmag", positive=False)
            ymag = number(o.ymag, "ymag", positive=False)
            if xmag == 0 or ymag == 0:
                raise doc.error(f"{what}'s xmag and ymag must not be zero")
            znear = number(o.znear, "znear", positive=False)
            zfar = number(o.zfar, "zfar")
            if znear < 0 or zfar <= znear:
                raise doc.error(f"{what} needs 0 <= znear < zfar (has {znear:g}, {zfar:g})")
            out.append(CameraModel("orthographic", cam.name, znear, zfar, xmag=abs(xmag),
                                   ymag=abs(ymag)))
        else:
            raise doc.error(f"{what} has type {quote(cam.type)} without its matching "
                            "perspective or orthographic object")
    return out
