"""kurv's glTF 2.0 reader: a file becomes a `GltfModel` that can be posed at a time t.

    model = read_gltf(path)                    # container, JSON, limits, hierarchy, meshes
    pose = model.pose(animation=0, time=1.5)   # node transforms and morph weights at t
    for item in model.world_primitives(pose):  # skinned, morphed, world-space triangles
        ...
    model.camera_views(pose)                   # the file's cameras with their world matrices

The pieces, all in engine/scene/: gltf_container.py (container, URIs, extensions),
gltf_accessors.py (numpy decoding), gltf_nodes.py (hierarchy, cameras), gltf_geometry.py
(primitives, morphing, skinning), gltf_keyframes.py (channels), gltf_images.py. The limits in
gltf_limits.py are checked here on counts read from the JSON before any geometry is
decoded. No GL and no effects: the renderer uploads what this returns.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kurv.engine.errors import SceneError
from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_accessors import Accessors
from kurv.engine.scene.gltf_container import Document, quote, read_document
from kurv.engine.scene.gltf_geometry import (
    Primitive,
    read_mesh,
    skin_matrices,
    transform_normals,
    transform_points,
    triangle_count,
)
from kurv.engine.scene.gltf_keyframes import Animation, read_animations
from kurv.engine.scene.gltf_nodes import (
    CameraModel,
    Hierarchy,
    numbers,
    read_cameras,
    read_hierarchy,
)

FLOAT32_MAX = float(np.finfo(np.float32).max) / 16  # headroom for the view transform
_IDENTITY = np.eye(4)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


@dataclass
class Skin:
    """A skin: its joint nodes and their inverse bind matrices."""

    joints: np.ndarray  # (k,) node indices
    inverse_bind: np.ndarray  # (k, 4, 4)

    def joint_matrices(self, world: np.ndarray) -> np.ndarray:
        """(k, 4, 4) J_i = world(joint_i) * inverseBindMatrix_i: bind pose to posed world."""
        return world[self.joints] @ self.inverse_bind


@dataclass
class MeshInstance:
    """A node that draws a mesh (a mesh used by several nodes has one instance each)."""

    node: int
    mesh: int
    skin: int | None


@dataclass
class Pose:
    """Node world matrices and morph weights at one time."""

    world: np.ndarray  # (nodes, 4, 4)
    weights: dict[int, np.ndarray]  # node -> morph weights of its mesh
    time: float = 0.0


@dataclass
class WorldPrimitive:
    """One drawn primitive, deformed and placed in world space."""

    instance: MeshInstance
    primitive: Primitive
    positions: np.ndarray  # (n, 3) world units
    normals: np.ndarray | None  # (n, 3) unit
    tangents: np.ndarray | None  # (n, 4): unit xyz and the bitangent sign
    mirrored: bool  # the transform flips handedness (the triangles' winding turns over)


@dataclass
class GltfModel:
    """What a glTF file holds, ready to be posed."""

    doc: Document
    hierarchy: Hierarchy
    meshes: list[tuple[list[Primitive], np.ndarray] | None]  # per mesh: primitives, weights
    skins: list[Skin]
    cameras: list[CameraModel]
    animations: list[Animation]
    instances: list[MeshInstance]
    camera_nodes: list[tuple[int, int]]  # (node, camera) in scene order
    node_weights: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        """The file read."""
        return self.doc.path

    @property
    def warnings(self) -> list[str]:
        """One line per distinct thing the file has that kurv ignores or skips."""
        return self.doc.warnings

    def release_geometry(self) -> None:
        """Forget the meshes' decoded geometry and the file's buffers, keeping the hierarchy,
        cameras and morph weights: for a static model whose batches now hold the geometry
        (`world_primitives` then yields nothing)."""
        self.meshes = [None if entry is None else ([], entry[1]) for entry in self.meshes]
        self.doc.release_buffers()

    def animation_index(self, clip: int | str) -> int:
        """The index of the animation named or numbered `clip`."""
        names = [a.name for a in self.animations]
        if isinstance(clip, int) and not isinstance(clip, bool) and 0 <= clip < len(
                self.animations):
            return clip
        if isinstance(clip, str) and clip in names:
            return names.index(clip)
        known = ", ".join(f"{i} {quote(n) if n else '(unnamed)'}" for i, n in enumerate(names))
        raise SceneError(f"no animation {quote(clip)} (the file has "
                         f"{known or 'no animations'})", self.path)

    def pose(self, animation: int | str | None = None, time: float = 0.0) -> Pose:
        """Node world matrices and morph weights with `animation` sampled at `time` seconds
        (the file's rest pose without an animation)."""
        with np.errstate(all="ignore"):  # a non-finite result is refused below
            return self._pose(animation, time)

    def _pose(self, animation: int | str | None, time: float) -> Pose:
        transforms = self.hierarchy.transforms
        weights = {i.node: self._rest_weights(i) for i in self.instances}
        if animation is not None and self.animations:
            clip = self.animations[self.animation_index(animation)]
            transforms = list(transforms)
            changed: dict[int, Any] = {}
            for channel in clip.channels:
                value = channel.sample(float(time))
                if channel.path == "weights":
                    if channel.node in weights:
                        weights[channel.node] = value
                    continue
                node = changed.get(channel.node)
                if node is None:
                    node = changed[channel.node] = copy.copy(transforms[channel.node])
                    transforms[channel.node] = node
                setattr(node, channel.path, value)
        world = self.hierarchy.world(transforms)
        if not np.isfinite(world).all():
            bad = int(np.flatnonzero(~np.isfinite(world).reshape(len(world), -1).all(axis=1))[0])
            raise SceneError(f"node {bad}'s world transform overflows (NaN or infinite "
                             "entries)", self.path)
        return Pose(world=world, weights=weights, time=float(time))

    def _rest_weights(self, instance: MeshInstance) -> np.ndarray:
        if instance.node in self.node_weights:
            return self.node_weights[instance.node]
        entry = self.meshes[instance.mesh]
        return entry[1] if entry is not None else np.zeros(0)

    def world_primitives(self, pose: Pose | None = None,
                         instances: list[MeshInstance] | None = None,
                         local: bool = False) -> list[WorldPrimitive]:
        """Every drawn primitive at `pose` (the rest pose by default), morphed, skinned and
        transformed to world space on the CPU; only those of `instances` when given, and in
        their mesh's own space (the identity for their node's matrix) when `local`."""
        pose = pose or self.pose()
        with np.errstate(all="ignore"):  # overflow is checked and refused
            return list(self._world_primitives(pose, instances, local))

    def _world_primitives(self, pose: Pose, instances: list[MeshInstance] | None,
                          local: bool) -> Iterator[WorldPrimitive]:
        for instance in self.instances if instances is None else instances:
            entry = self.meshes[instance.mesh]
            if entry is None:
                continue
            weights = pose.weights.get(instance.node)
            joints = (self.skins[instance.skin].joint_matrices(pose.world)
                      if instance.skin is not None else None)
            for prim in entry[0]:
                p, n, t = prim.morphed(weights)
                if local:
                    m, mirrored = _IDENTITY, False
                elif joints is not None and prim.joints is not None and prim.weights is not None:
                    m = skin_matrices(joints, prim.joints, prim.weights)
                    det = np.linalg.det(m[:, :3, :3])
                    mirrored = bool(np.median(det) < 0)
                else:
                    m = pose.world[instance.node]
                    mirrored = bool(np.linalg.det(m[:3, :3]) < 0)
                positions = transform_points(m, p)
                # The GPU draws float32: a finite float64 past its range would become inf.
                if not np.isfinite(positions).all() or np.abs(positions).max() > FLOAT32_MAX:
                    raise SceneError(f"node {instance.node}'s transformed vertices overflow "
                                     "(NaN, infinite or beyond float32 coordinates)", self.path)
                normals = transform_normals(m, n) if n is not None else None
                if normals is not None and not np.isfinite(normals).all():
                    raise SceneError(f"node {instance.node}'s transformed normals are not "
                                     "finite (a degenerate transform or morph)", self.path)
                tangents = None
                if t is not None:
                    linear = m[..., :3, :3]
                    xyz = (t[:, :3] @ linear.T if linear.ndim == 2
                           else np.einsum("vij,vj->vi", linear, t[:, :3]))
                    xyz /= np.maximum(np.linalg.norm(xyz, axis=1, keepdims=True), 1e-30)
                    # a mirroring transform turns the bitangent cross(N, T) over: flip its sign
                    tangents = np.c_[xyz, t[:, 3] * (-1.0 if mirrored else 1.0)]
                yield WorldPrimitive(instance, prim, positions, normals, tangents, mirrored)

    def camera_views(self, pose: Pose | None = None) -> list[tuple[CameraModel, np.ndarray, int]]:
        """(camera, world matrix, node) for every node of the scene that carries a camera."""
        pose = pose or self.pose()
        return [(self.cameras[c], pose.world[node], node) for node, c in self.camera_nodes]


def read_gltf(path: str | Path) -> GltfModel:
    """Read a .gltf or .glb file (see the module doc); every problem is one SceneError."""
    doc = read_document(Path(path))
    accessors = Accessors(doc)
    hierarchy = read_hierarchy(doc)
    nodes = doc.gltf.nodes
    cameras = read_cameras(doc)
    instances: list[MeshInstance] = []
    camera_nodes: list[tuple[int, int]] = []
    for node_index in hierarchy.order:
        node = nodes[node_index]
        if node.camera is not None:
            if not _is_int(node.camera) or not 0 <= node.camera < len(cameras):
                raise doc.error(f"node {node_index} uses camera {quote(node.camera)}, which "
                                "does not exist")
            camera_nodes.append((node_index, node.camera))
        if node.mesh is None:
            continue
        if not _is_int(node.mesh) or not 0 <= node.mesh < len(doc.gltf.meshes):
            raise doc.error(f"node {node_index} uses mesh {quote(node.mesh)}, which does not "
                            "exist")
        skin = node.skin
        if skin is not None and (not _is_int(skin) or not 0 <= skin < len(doc.gltf.skins)):
            raise doc.error(f"node {node_index} uses skin {quote(skin)}, which does not exist")
        instances.append(MeshInstance(node_index, node.mesh, skin))
    _check_totals(doc, accessors, instances)
    used = {i.mesh for i in instances}
    meshes = [read_mesh(doc, accessors, m) if m in used else None
              for m in range(len(doc.gltf.meshes))]
    skins = [_read_skin(doc, accessors, s) for s in range(len(doc.gltf.skins))]
    node_weights = {}
    for instance in instances:
        entry = meshes[instance.mesh]
        assert entry is not None  # every used mesh was read
        prims, default = entry
        if instance.skin is not None:
            k = len(skins[instance.skin].joints)
            for prim in prims:
                if prim.joints is None:
                    doc.warn(f"node {instance.node} has a skin but its mesh has no JOINTS_0 and "
                             "WEIGHTS_0 (drawn unskinned)")
                elif int(prim.joints.max()) >= k:
                    raise doc.error(f"mesh {instance.mesh} uses joint {int(prim.joints.max())}"
                                    f", past the {k} joints of skin {instance.skin}")
        raw = doc.raw["nodes"][instance.node].get("weights")  # pygltflib's Node lacks it
        if raw is not None and not isinstance(raw, list):
            raise doc.error(f"node {instance.node}'s weights must be an array of numbers")
        if raw:
            w = numbers(doc, raw, len(raw), f"node {instance.node}'s weights")
            if len(w) != len(default):
                raise doc.error(f"node {instance.node} has {len(w)} weights for "
                                f"{len(default)} morph targets")
            node_weights[instance.node] = w
    targets = [0] * len(nodes)
    for instance in instances:
        entry = meshes[instance.mesh]
        targets[instance.node] = len(entry[1]) if entry is not None else 0
    animations = read_animations(doc, accessors, targets)
    model = GltfModel(doc=doc, hierarchy=hierarchy, meshes=meshes, skins=skins,
                      cameras=cameras, animations=animations, instances=instances,
                      camera_nodes=camera_nodes, node_weights=node_weights)
    model.pose()  # the rest pose must be finite
    return model


def _check_totals(doc: Document, accessors: Accessors, instances: list[MeshInstance]) -> None:
    """The primitive, triangle and vertex limits, from the accessors' counts (nothing decoded)."""
    primitives = triangles = vertices = 0
    per_mesh: dict[int, tuple[int, int, int]] = {}
    for instance in instances:
        if instance.mesh not in per_mesh:
            prims = doc.gltf.meshes[instance.mesh].primitives
            if not isinstance(prims, list):
                raise doc.error(f"mesh {instance.mesh}'s primitives must be an array")
            counts = [triangle_count(doc, accessors, p) for p in prims]
            per_mesh[instance.mesh] = (len(prims), sum(c[0] for c in counts),
                                       sum(c[1] for c in counts))
        p, t, v = per_mesh[instance.mesh]
        primitives, triangles, vertices = primitives + p, triangles + t, vertices + v
        if primitives > limits.MAX_PRIMITIVES:
            raise doc.error(f"the scene draws more than {limits.MAX_PRIMITIVES} primitives "
                            "(MAX_PRIMITIVES)")
        if triangles > limits.MAX_TRIANGLES:
            raise doc.error(f"the scene draws more than {limits.MAX_TRIANGLES} triangles "
                            "(MAX_TRIANGLES)")
        if vertices > limits.MAX_VERTICES:
            raise doc.error(f"the scene draws more than {limits.MAX_VERTICES} vertices "
                            "(MAX_VERTICES)")


def _read_skin(doc: Document, accessors: Accessors, index: int) -> Skin:
    skin = doc.gltf.skins[index]
    joints = skin.joints
    nodes = len(doc.gltf.nodes)
    if not isinstance(joints, list) or not joints:
        raise doc.error(f"skin {index} has no joints")
    if len(joints) > limits.MAX_JOINTS:
        raise doc.error(f"skin {index} has {len(joints)} joints, more than kurv draws "
                        f"(MAX_JOINTS = {limits.MAX_JOINTS})")
    for j in joints:
        if not _is_int(j) or not 0 <= j < nodes:
            raise doc.error(f"skin {index} has joint {quote(j)}, which is not a node")
    k = len(joints)
    if skin.inverseBindMatrices is None:
        inverse = np.tile(np.eye(4), (k, 1, 1))
    else:
        data = accessors.floats(skin.inverseBindMatrices, f"skin {index} inverseBindMatrices",
                                ("MAT4",))
        if len(data) < k:
            raise doc.error(f"skin {index} has {len(data)} inverse bind matrices for {k} "
                            "joints")
        if not np.isfinite(data).all():
            raise doc.error(f"skin {index}'s inverse bind matrices have NaN or infinite "
                            "entries")
        inverse = data[:k].reshape(k, 4, 4).transpose(0, 2, 1)  # column-major in the file
    return Skin(joints=np.array(joints, dtype=np.int64), inverse_bind=inverse)
