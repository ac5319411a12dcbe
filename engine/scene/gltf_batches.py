"""A posed glTF model as kurv's world-space `Scene`: draw batches, and the animation that
re-poses them.

Every drawn primitive of `GltfModel.world_primitives` (skinned, morphed and placed on the CPU)
becomes rows of the interleaved vertex layout (engine/scene/model.py); primitives that share a
texture, sampler, alpha mode and sidedness are merged into one `Batch` and its triangles put in
Morton order. The uv column holds the set the base-colour texture reads (its `texCoord`, after
KHR_texture_transform), flipped to v' = 1 - v for OpenGL's bottom-up textures; the colour
column is the material's base colour factor times COLOR_0 (a primitive without material is
0.8 grey, or its COLOR_0). Normals come from the file or, when it has none, are area-weighted
face normals of the posed triangles. A primitive whose material has a normal texture gets six
more columns: its tangent (the file's TANGENT, or generated per triangle from the uv set, see
`generated_tangents`) and the normal texture's uv.

`GltfAnimation.vertices(clip, t)` redoes the CPU deformation for a time t and returns each
batch's new rows in the same order, so a renderer only rewrites its vertex buffers: the
G-buffer, the ray-traced reference and every AO effect all see the deformed surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kurv.engine.errors import SceneError
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.gltf_container import quote, resolve_uri
from kurv.engine.scene.gltf_images import ImageDecoder
from kurv.engine.scene.gltf_materials import Material, read_materials
from kurv.engine.scene.gltf_model import FLOAT32_MAX, GltfModel, WorldPrimitive
from kurv.engine.scene.gltf_nodes import CameraModel
from kurv.engine.scene.mesh_arrays import area_weighted_normals, wind_along_normals
from kurv.engine.scene.mesh_order import morton_permutation
from kurv.engine.scene.model import (
    FLOATS_PER_NORMAL_MAPPED_VERTEX,
    FLOATS_PER_VERTEX,
    Batch,
    Scene,
)

DEFAULT_ALBEDO = (0.8, 0.8, 0.8, 1.0)  # linear RGBA of a primitive without material or colour
# A static mesh is uploaded once and drawn instanced (one draw call per primitive, all its
# nodes at once) when it is drawn by at least INSTANCE_MIN_NODES nodes, or when its copies
# would add at least INSTANCE_MIN_COPIED_VERTICES vertices: below both, merging its copies into
# its material's batch costs less than the extra draw calls (the reciprocating saw's 5 shared
# meshes, 2 to 23 nodes of 84 to 7168 vertices, stay merged in one batch).
INSTANCE_MIN_NODES = 64
INSTANCE_MIN_COPIED_VERTICES = 50_000


@dataclass
class _Group:
    """The primitives merged into one batch and how their rows were reordered."""

    key: tuple
    slots: list[int] = field(default_factory=list)  # indices into the primitive list
    order: np.ndarray | None = None  # kept rows of the concatenated primitives, in batch order


def _vertex_sums(count: int, faces: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(count, 3): for each vertex, the sum of `values` (per face, (m, 3)) over its faces
    (np.bincount per column: several times faster than np.add.at)."""
    ids = faces.ravel()
    per_corner = np.repeat(values, 3, axis=0)
    return np.stack([np.bincount(ids, per_corner[:, d], count) for d in range(3)], axis=1)


def generated_tangents(positions: np.ndarray, normals: np.ndarray, uv: np.ndarray,
                       faces: np.ndarray) -> np.ndarray:
    """Per-vertex tangents (xyz, bitangent sign w) from the triangles' uv gradients.

    Not MikkTSpace: each triangle's dP/du and dP/dv (Lengyel 2001) are summed at its vertices
    (weighted by the triangle's size in uv, as the unnormalised sums are), T is made orthogonal
    to the normal (Gram-Schmidt) and w = sign(dot(cross(N, T), dP/dv)). `uv` is in OpenGL's
    orientation (v up the image), as glTF's normal maps expect the bitangent to point up.
    Vertices without a usable uv gradient get any unit vector orthogonal to N.
    """
    p, t = positions[faces], uv[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    r = np.where(np.abs(det) > 1e-20, 1.0 / np.where(det == 0, 1, det), 0.0)[:, None]
    du = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r * np.abs(det)[:, None]
    dv = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r * np.abs(det)[:, None]
    tan, bit = _vertex_sums(len(positions), faces, du), _vertex_sums(len(positions), faces, dv)
    tan -= normals * np.einsum("ij,ij->i", normals, tan)[:, None]
    length = np.linalg.norm(tan, axis=1, keepdims=True)
    # a fallback tangent: the axis least aligned with N, made orthogonal to it
    axis = np.eye(3)[np.argmin(np.abs(normals), axis=1)]
    fallback = axis - normals * np.einsum("ij,ij->i", normals, axis)[:, None]
    fallback /= np.maximum(np.linalg.norm(fallback, axis=1, keepdims=True), 1e-30)
    tan = np.where(length > 1e-20, tan / np.maximum(length, 1e-30), fallback)
    w = np.where(np.einsum("ij,ij->i", np.cross(normals, tan), bit) < 0, -1.0, 1.0)
    return np.c_[tan, w]


class GltfAnimation:
    """Re-poses a glTF scene's batches: the model, its clips and the batch layout."""

    def __init__(self, model: GltfModel, groups: list[_Group], faces: list[np.ndarray],
                 uv1: list[np.ndarray | None]):
        self.model = model
        self._groups = groups
        self._faces = faces  # per primitive slot, the triangles as drawn (winding fixed)
        self._uv1 = uv1  # per primitive slot, the normal texture's uv (None without one)

    @property
    def clips(self) -> list[tuple[str | None, float]]:
        """(name, duration in seconds) of each animation of the file."""
        return [(a.name, a.duration) for a in self.model.animations]

    def clip_index(self, clip: int | str) -> int:
        """The index of a clip by name or number (a SceneError names the clips otherwise)."""
        return self.model.animation_index(clip)

    def posed(self, clip: int | str | None, time: float) -> list[WorldPrimitive]:
        """Per primitive slot, the primitive at `time` seconds with normals filled in."""
        items = self.model.world_primitives(self.model.pose(clip, time))
        for slot, item in enumerate(items):
            if item.normals is None:
                item.normals = area_weighted_normals(item.positions, self._faces[slot])
        return items

    def vertices(self, clip: int | str | None, time: float,
                 base: list[np.ndarray]) -> list[np.ndarray]:
        """Each batch's vertex rows at `time`: `base` (the batches' current rows) with the
        position and normal columns replaced."""
        posed = self.posed(clip, time)
        out = []
        for group, rows in zip(self._groups, base, strict=True):
            p = np.concatenate([posed[s].positions for s in group.slots])[group.order]
            n = np.concatenate([posed[s].normals for s in group.slots])[group.order]
            new = rows.copy()
            new[:, 0:3], new[:, 3:6] = p, n
            if rows.shape[1] == FLOATS_PER_NORMAL_MAPPED_VERTEX:
                t = []
                for s in group.slots:
                    item = posed[s]
                    uv1, normals = self._uv1[s], item.normals
                    assert uv1 is not None and normals is not None  # normal-mapped, posed
                    t.append(item.tangents if item.tangents is not None else generated_tangents(
                        item.positions, normals, uv1, self._faces[s]))
                new[:, 12:16] = np.concatenate(t)[group.order]
            out.append(new)
        return out


def _why_no_triangles(raw: dict) -> str:
    """What the file's primitives are instead, for the refusal: their modes (points and lines
    are not drawn) or their missing POSITION."""
    from kurv.engine.scene.gltf_geometry import MODE_NAMES, TRIANGLES

    modes, unplaced = set(), 0
    for mesh in raw.get("meshes", []):
        for prim in mesh.get("primitives", []) if isinstance(mesh, dict) else []:
            if not isinstance(prim, dict):
                continue
            mode = prim.get("mode", TRIANGLES)
            if mode in MODE_NAMES and mode < TRIANGLES:
                modes.add(MODE_NAMES[mode])
            elif "POSITION" not in (prim.get("attributes") or {}):
                unplaced += 1
    reasons = []
    if modes:
        reasons.append(f"its primitives are {', '.join(sorted(modes))}, which kurv does not "
                       "draw (it draws triangles)")
    if unplaced:
        reasons.append(f"{unplaced} triangle primitive{'s' if unplaced > 1 else ''} without a "
                       "POSITION attribute")
    return ": " + "; ".join(reasons) if reasons else ""


def scene_from_gltf(model: GltfModel, clip: int | str | None = None,
                    time: float = 0.0) -> Scene:
    """The model posed at `time` in `clip` (the rest pose without one) as a Scene."""
    doc = model.doc
    path = doc.path
    materials = read_materials(doc)
    _warn_unused_missing_images(model, materials)
    images = ImageDecoder(doc)
    if clip is not None and not model.animations:
        doc.warn("the scene asks for an animation, but the file has none")
        clip = None
    pose = model.pose(clip, time)
    animated = bool(model.animations)
    instanced = {} if animated else _instanced_meshes(model, pose, materials)
    placed = {id(i) for group in instanced.values() for i in group}
    items = model.world_primitives(pose, [i for i in model.instances if id(i) not in placed])
    if not any(len(item.primitive.triangles) for item in items) and not any(
            len(prim.triangles) for mesh in instanced
            for prim in (model.meshes[mesh] or ([], None))[0]):
        raise doc.error("the model contains no triangles" + _why_no_triangles(doc.raw))
    rows: list[np.ndarray] = []  # per primitive slot, float32 vertex rows
    world: list[np.ndarray] = []  # per slot, float64 world positions (for the Morton order)
    faces: list[np.ndarray] = []
    uv1: list[np.ndarray | None] = []
    groups: dict[tuple, _Group] = {}
    textures: dict[tuple, tuple[Any, Any]] = {}
    for slot, item in enumerate(items):
        material = materials[item.primitive.material] if item.primitive.material is not None \
            else None
        vertex_rows, tri, texture_key, normal_key, surface, normal_uv = _rows(
            item, material, images, textures, doc)
        rows.append(vertex_rows)
        world.append(item.positions)
        faces.append(tri)
        uv1.append(normal_uv)
        key = batch_key(material, texture_key, normal_key, surface)
        groups.setdefault(key, _Group(key)).slots.append(slot)
    del items
    shared = [batch for mesh, group in instanced.items()
              for batch in _instanced_batches(model, pose, mesh, group, materials, images,
                                              textures)]
    if not animated:  # the rows are all a static model's geometry now: drop the file's copy
        model.release_geometry()
    batches = [_batch(group, rows, world, faces, textures) for group in groups.values()]
    batches += shared
    del world
    lo = np.min([b.world_positions(i).min(axis=0) for b in batches
                 for i in range(b.instance_count)], axis=0)
    hi = np.max([b.world_positions(i).max(axis=0) for b in batches
                 for i in range(b.instance_count)], axis=0)
    bounds = np.array([lo, hi], dtype=np.float64)
    if float(np.max(bounds[1] - bounds[0])) <= 0:
        raise doc.error("the model has zero size (all vertices at one point)")
    animation = GltfAnimation(model, list(groups.values()), faces, uv1) if animated else None
    del faces
    meshes = {i.mesh for i in model.instances}
    scene = Scene(source=Path(path), batches=batches, bounds=bounds,
                  node_count=len(model.hierarchy.order), mesh_count=len(meshes),
                  warnings=list(doc.warnings), animation=animation, gltf=model)
    scene.pose_clip, scene.pose_time = clip, float(time)
    return scene


def batch_key(material: Material | None, texture_key: tuple | None, normal_key: tuple | None,
              surface: tuple) -> tuple:
    """What primitives must share to be drawn in one call: the base-colour texture and
    sampler, the alpha cutoff, sidedness, the normal texture, the surface maps and blending
    (the base colour factor is in the vertex colour column, so it does not split a batch)."""
    cutoff = material.alpha_cutoff if material is not None and \
        material.alpha_mode == "MASK" else None
    double = material.double_sided if material is not None else True
    blend = material is not None and material.alpha_mode == "BLEND"
    return (texture_key, cutoff, double, normal_key, surface, blend)


def _instanced_meshes(model: GltfModel, pose, materials: list[Material]) -> dict[int, list]:
    """The meshes of a static model drawn instanced, with the nodes that draw them: those
    drawn by `INSTANCE_MIN_NODES` or more nodes (or whose copies would add
    `INSTANCE_MIN_COPIED_VERTICES`), none skinned, without morph targets or alpha BLEND
    materials (sorted per triangle). A node that mirrors the mesh is placed on the CPU
    like any other (its winding turns over)."""
    by_mesh: dict[int, list] = {}
    for instance in model.instances:
        by_mesh.setdefault(instance.mesh, []).append(instance)
    out = {}
    for mesh, instances in by_mesh.items():
        entry = model.meshes[mesh]
        if entry is None or len(entry[1]) or any(i.skin is not None for i in instances):
            continue
        if any(p.material is not None and materials[p.material].alpha_mode == "BLEND"
               for p in entry[0]):
            continue
        kept = [i for i in instances if np.linalg.det(pose.world[i.node][:3, :3]) > 0]
        copied = (len(kept) - 1) * sum(len(p.positions) for p in entry[0])
        if len(kept) >= 2 and (len(kept) >= INSTANCE_MIN_NODES
                               or copied >= INSTANCE_MIN_COPIED_VERTICES):
            out[mesh] = kept
    return out


def _instanced_batches(model: GltfModel, pose, mesh: int, instances: list, materials,
                       images: ImageDecoder, textures: dict) -> list[Batch]:
    """One instanced batch per primitive of `mesh`: its rows in the mesh's space (in Morton
    order) and the world matrix of every node in `instances`."""
    matrices = np.stack([pose.world[i.node] for i in instances])
    out = []
    for item in model.world_primitives(pose, instances[:1], local=True):
        lo, hi = item.positions.min(axis=0), item.positions.max(axis=0)
        corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        # an affine map's largest coordinate over a box is at one of its corners
        placed = np.einsum("kij,cj->kci", matrices, corners)[..., :3]
        if not np.isfinite(placed).all() or np.abs(placed).max() > FLOAT32_MAX:
            raise model.doc.error(f"mesh {mesh}'s instances have vertices beyond float32's "
                                  "range (NaN, infinite or too large coordinates)")
        material = materials[item.primitive.material] if item.primitive.material is not None \
            else None
        vertex_rows, tri, texture_key, normal_key, surface, _ = _rows(item, material, images,
                                                                      textures, model.doc)
        group = _Group(batch_key(material, texture_key, normal_key, surface), [0])
        batch = _batch(group, [vertex_rows], [item.positions], [tri], textures)
        batch.instances = matrices.astype(np.float32)
        out.append(batch)
    return out


def _batch(group: _Group, rows: list, world: list, faces: list, textures: dict) -> Batch:
    """The group's primitives merged into one batch, its triangles in Morton order; each
    merged slot's rows are dropped from `rows` as they are used (bounded memory)."""
    slots = group.slots
    if len(slots) == 1:
        positions, all_faces = world[slots[0]], faces[slots[0]]
    else:
        positions = np.concatenate([world[s] for s in slots])
        offsets = np.cumsum([0] + [len(world[s]) for s in slots])
        all_faces = np.concatenate([faces[s] + np.uint32(offsets[i])
                                    for i, s in enumerate(slots)])
    group.order, batch_faces = morton_permutation(positions, all_faces)
    del positions, all_faces
    vertices = np.concatenate([rows[s] for s in slots])[group.order] if len(slots) > 1 \
        else rows[slots[0]][group.order]
    for s in slots:
        rows[s] = None
    texture_key, cutoff, double, normal_key, surface, blend = group.key
    emissive, emissive_key, occlusion_key, strength, surface_uv = surface

    def image_of(key: tuple | None) -> tuple[Any, Any]:
        return textures[key] if key is not None else (None, None)

    image, sampler = image_of(texture_key)
    normal_image, normal_sampler = image_of(normal_key[:2] if normal_key is not None else None)
    return Batch(vertices, batch_faces, image, sampler=sampler,
                 alpha_cutoff=cutoff, double_sided=double,
                 normal_texture=normal_image, normal_sampler=normal_sampler,
                 normal_scale=normal_key[2] if normal_key is not None else 1.0,
                 emissive=emissive, emissive_texture=image_of(emissive_key)[0],
                 emissive_sampler=image_of(emissive_key)[1],
                 occlusion_texture=image_of(occlusion_key)[0],
                 occlusion_sampler=image_of(occlusion_key)[1],
                 occlusion_strength=strength, surface_uv=surface_uv, blend=blend)


def _rows(item: WorldPrimitive, material: Material | None, images: ImageDecoder,
          textures: dict, doc) -> tuple[np.ndarray, np.ndarray, tuple | None, tuple | None,
                                        tuple, np.ndarray | None]:
    """A primitive's float32 vertex rows, its uint32 triangles (winding fixed), its texture
    keys and surface key, and the normal texture's float64 uv (None without one)."""
    prim = item.primitive
    positions = item.positions
    faces = prim.triangles.astype(np.uint32)  # MAX_VERTICES keeps every index below 2^32
    if item.mirrored:  # a mirroring transform turns the winding inside out
        faces = faces[:, [0, 2, 1]]
    normals = item.normals
    if normals is None:
        normals = area_weighted_normals(positions, faces)
    else:
        wind_along_normals(positions, faces, normals)
    count = len(positions)
    uv = None
    colors = np.asarray(DEFAULT_ALBEDO if material is None else material.base_color)
    if prim.colors is not None:
        colors = prim.colors if material is None else colors * prim.colors
    texture_key = None
    base = material.base_texture if material is not None else None
    if base is not None and base.texcoord >= len(prim.texcoords):
        doc.warn(f"a base-colour texture reads TEXCOORD_{base.texcoord}, which its primitive "
                 "lacks (drawn untextured)")
        base = None
    # The uv column holds the base-colour texture's set or, without one, the emissive or
    # occlusion texture's.
    uv_ref = base or next((r for r in (material.emissive_texture, material.occlusion_texture)
                           if r is not None and r.texcoord < len(prim.texcoords)), None) \
        if material is not None else None
    if uv_ref is not None:
        uv = uv_ref.transform_uv(prim.texcoords[uv_ref.texcoord])
        uv = np.c_[uv[:, 0], 1.0 - uv[:, 1]]  # glTF's v runs down the image
    if base is not None:
        texture_key = (base.image, base.sampler)
        if texture_key not in textures:
            textures[texture_key] = (images.rgba(base.image), base.sampler)
    normal_key = None
    uv1 = None
    ref = material.normal_texture if material is not None else None
    width = FLOATS_PER_VERTEX
    if ref is not None:
        if ref.texcoord < len(prim.texcoords):
            uv1 = ref.transform_uv(prim.texcoords[ref.texcoord])
            uv1 = np.c_[uv1[:, 0], 1.0 - uv1[:, 1]]
            normal_key = (ref.image, ref.sampler, ref.strength)
            if normal_key[:2] not in textures:
                textures[normal_key[:2]] = (images.rgba(ref.image), ref.sampler)
            width = FLOATS_PER_NORMAL_MAPPED_VERTEX
        else:
            doc.warn(f"a normal texture reads TEXCOORD_{ref.texcoord}, which its primitive "
                     "lacks (drawn with the vertex normals)")
    # float32 from the start: each column is rounded once, as the float64 rows were when
    # they were converted at the end
    out = np.empty((count, width), dtype=np.float32)
    out[:, 0:3], out[:, 3:6], out[:, 8:12] = positions, normals, colors
    out[:, 6:8] = 0.0 if uv is None else uv
    if normal_key is not None:
        assert uv1 is not None
        tangents = item.tangents
        if tangents is None:
            tangents = generated_tangents(positions, normals, uv1, faces)
        out[:, 12:16], out[:, 16:18] = tangents, uv1
    surface = _surface_key(material, uv_ref, ref if normal_key is not None else None, images,
                           textures, doc)
    return out, faces, texture_key, normal_key, surface, uv1


def _uv_of(ref) -> tuple:
    """What decides a texture's uv: its set and its KHR_texture_transform."""
    return (ref.texcoord, ref.offset, ref.rotation, ref.scale)


def _surface_key(material: Material | None, uv_ref, normal_ref, images: ImageDecoder,
                 textures: dict, doc) -> tuple:
    """(emissive factor, emissive texture key, occlusion texture key, strength, uv columns):
    the emissive and occlusion maps read the uv column that has their set and transform (the
    base colour's, or the normal map's); one that matches neither is dropped with a warning."""
    if material is None:
        return ((0.0, 0.0, 0.0), None, None, 0.0, (0, 0))
    keys: list[tuple | None] = []
    columns: list[int] = []
    for ref, kind in ((material.emissive_texture, "emissive"),
                      (material.occlusion_texture, "occlusion")):
        column = None
        if ref is not None:
            if uv_ref is not None and _uv_of(ref) == _uv_of(uv_ref):
                column = 0
            elif normal_ref is not None and _uv_of(ref) == _uv_of(normal_ref):
                column = 1
            else:
                doc.warn(f"an {kind} texture reads a uv set (or transform) that neither the "
                         "base colour nor the normal texture uses (drawn without it)")
        if ref is None or column is None:
            keys.append(None)
            columns.append(0)
            continue
        key = (ref.image, ref.sampler)
        if key not in textures:
            textures[key] = (images.rgba(ref.image), ref.sampler)
        keys.append(key)
        columns.append(column)
    occlusion = material.occlusion_texture
    strength = occlusion.strength if keys[1] is not None and occlusion is not None else 0.0
    return (tuple(material.emissive), keys[0], keys[1], strength, tuple(columns))


def _warn_unused_missing_images(model: GltfModel, materials: list[Material]) -> None:
    """A missing image file that kurv never reads is a warning, not an error."""
    doc = model.doc
    used = {ref.image for m in materials
            for ref in (m.base_texture, m.normal_texture, m.emissive_texture,
                        m.occlusion_texture) if ref is not None}
    for index, image in enumerate(doc.gltf.images):
        uri = image.uri
        if index in used or not isinstance(uri, str) or uri.startswith("data:"):
            continue
        try:
            missing = not resolve_uri(doc.root, uri, doc.path).is_file()
        except Exception:  # noqa: BLE001 - a refused URI is never read, so it is not missing
            missing = False
        if missing:
            doc.warn(f"image {index} {quote(uri)} is missing (kurv does not use it)")



@dataclass(frozen=True)
class FileCamera:
    """A camera of the glTF file as kurv can use it.

    `camera` is the kurv `Camera` (None for an orthographic one, with `unsupported` saying
    why); `model` is the file's own description (engine/scene/gltf_nodes.py: CameraModel).
    """

    index: int  # the camera's index in the file's cameras
    node: int  # the node that carries it
    name: str | None
    model: CameraModel
    camera: Camera | None
    unsupported: str | None = None


def file_cameras(scene: Scene) -> list[FileCamera]:
    """The file's cameras, placed by their nodes at the scene's current pose.

    A glTF camera looks down its node's local -z with +y up. The kurv camera's eye is the
    node's world origin, its target one unit along the view direction past the point nearest
    the scene's centre (so orbiting starts at the model), its fov the file's yfov; near and
    far are the file's, with a missing zfar (an infinite projection) taken from the scene's
    bounds. The file's aspectRatio is not kept: kurv's image size sets the aspect.
    """
    model = scene.gltf
    if model is None or not model.camera_nodes:
        return []
    pose = model.pose(scene.pose_clip, scene.pose_time)
    out = []
    for node, c in model.camera_nodes:
        cam = model.cameras[c]
        world = pose.world[node]
        eye = world[:3, 3]
        forward = world[:3, :3] @ np.array([0.0, 0.0, -1.0])
        up = world[:3, :3] @ np.array([0.0, 1.0, 0.0])
        length = np.linalg.norm(forward)
        if not length > 0 or not np.linalg.norm(np.cross(forward, up)) > 0:
            raise SceneError(f"camera node {node}'s transform is degenerate (no view "
                             "direction)", scene.source)
        forward = forward / length
        if cam.type == "orthographic":
            out.append(FileCamera(c, node, cam.name, cam, None,
                                  "orthographic cameras are not drawn: kurv's AO effects "
                                  "reconstruct positions for a perspective projection"))
            continue
        distance = max(float(np.dot(scene.centre - eye, forward)), 1e-3)
        far = cam.zfar
        if far is None:  # the farthest corner of the bounds, with a margin
            lo, hi = scene.bounds
            corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                for z in (lo[2], hi[2])])
            far = max(float(np.linalg.norm(corners - eye, axis=1).max()) * 1.05, cam.znear * 2)
        camera = Camera(eye=tuple(map(float, eye)),
                        target=tuple(map(float, eye + forward * distance)),
                        up=tuple(map(float, up / np.linalg.norm(up))),
                        fov=float(np.degrees(cam.yfov)), near=cam.znear, far=float(far))
        out.append(FileCamera(c, node, cam.name, cam, camera))
    return out
