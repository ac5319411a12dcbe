"""Loading models into a world-space `Scene`: glTF 2.0 (.gltf with its buffers and images,
.glb) through kurv's own reader, and OBJ, PLY, STL and OFF through trimesh.

glTF files go to engine/scene/gltf_model.py (the format as a game engine reads it: sparse
accessors, strips and fans, skins, morph targets, animations, cameras, the limits of
gltf_limits.py) and engine/scene/gltf_batches.py (batches, posed at a clip and time). This is the
only module that imports trimesh: every node is placed with its world transform, every mesh
keeps its colour and texture, and vertex normals come from the file or, when it has none, are
computed area-weighted. Archives (.zip, .bz2, .tar.*, and every other format beside these) are
refused: trimesh would decompress them without a bound. Textures of OBJ and PLY models share
the glTF reader's image limits (checked from the header before trimesh decodes them) and are
decoded here, so a corrupt one is refused while loading. External files a model refers to
are read only from inside the model's folder: a URI with a scheme (http:, file:, ...) or a
path leading out of the folder is refused. Whatever is wrong with a file becomes one
`SceneError` line naming it.
"""

from __future__ import annotations

import logging
import os
import warnings
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

from kurv.engine.errors import SceneError, not_a_file
from kurv.engine.scene.formats import GLTF_SUFFIXES, supported_suffixes
from kurv.engine.scene.gltf_batches import scene_from_gltf
from kurv.engine.scene.gltf_container import quote, resolve_uri
from kurv.engine.scene.gltf_images import header_size
from kurv.engine.scene.gltf_limits import image_size_problem
from kurv.engine.scene.gltf_model import FLOAT32_MAX, read_gltf
from kurv.engine.scene.mesh_arrays import chunks, face_cross, wind_along_normals
from kurv.engine.scene.mesh_order import morton_permutation
from kurv.engine.scene.model import FLOATS_PER_VERTEX, Batch, Scene

# trimesh logs recoverable problems at WARNING; they would reach stderr as stray lines.
logging.getLogger("trimesh").setLevel(logging.ERROR)

DEFAULT_ALBEDO = (0.8, 0.8, 0.8, 1.0)  # linear RGBA for models without any colour


class _FolderResolver(trimesh.resolvers.FilePathResolver):
    """Gives trimesh the files a model refers to, but only from inside the model's folder."""

    def __init__(self, model: Path):
        super().__init__(str(model))
        self.root = Path(self.parent).resolve()
        self.refused: list[str] = []
        self.image_bytes = 0  # the images handed out so far, decoded to RGBA8

    def get(self, name: str) -> bytes:
        path = self.check(name)
        if not path.is_file():
            self.refused.append(f"{quote(name)} does not exist next to the model")
            raise FileNotFoundError(name)
        data = path.read_bytes()
        self.check_image(name, data)
        return data

    def check_image(self, name: str, data: bytes) -> None:
        """Refuse (recorded) an image past the image limits, from its header: trimesh would
        decode it, or skip it without a word when Pillow refuses it."""
        try:
            size = header_size(data)
            problem = None if size is None else image_size_problem(*size, self.image_bytes)
        except ValueError as err:  # past Pillow's decompression-bomb limit
            size, problem = None, str(err)
        if problem:
            self.refused.append(f"image {quote(name)} {problem}")
            raise PermissionError(name)
        if size is not None:
            self.image_bytes += size[0] * size[1] * 4

    def check(self, name: str) -> Path:
        """The path `name` refers to, or an error (recorded) when it is not allowed."""
        try:
            return resolve_uri(self.root, name, Path(self.parent))
        except SceneError as err:
            self.refused.append(err.message)
            raise PermissionError(name) from None

    def namespaced(self, namespace: str) -> _FolderResolver:
        raise PermissionError(namespace)  # archives with sub-folders are not supported


def load_model(path: str | os.PathLike, clip: int | str | None = None,
               time: float = 0.0) -> Scene:
    """Load a model file into a world-space scene.

    Args:
        path: the model file.
        clip: a glTF animation (name or index) to pose the model with, or None for the rest
            pose; the scene keeps its animation for `Scene.set_pose`.
        time: the time in `clip`, seconds.

    Raises:
        SceneError: the file is missing, unreadable, corrupt, refers outside its folder, has no
            triangles, has non-finite vertex positions or passes one of the reader's limits.
    """
    path = Path(path)
    why = not_a_file(path)
    if why is not None:
        raise SceneError("model file not found" if why == "not found" else f"the model {why}",
                         path)
    suffix = path.suffix.lower()
    if suffix not in supported_suffixes():
        known = ", ".join(sorted(supported_suffixes()))
        raise SceneError(f"unsupported model format {quote(suffix)} (supported: {known})", path)
    if suffix in GLTF_SUFFIXES:
        # numpy's overflow warnings would leak as stray lines: every result is checked for
        # finite values instead, and refused with one line.
        with np.errstate(all="ignore"):
            return scene_from_gltf(read_gltf(path), clip, time)
    resolver = _FolderResolver(path)
    try:
        loaded = trimesh.load(str(path), force="scene", process=False, resolver=resolver)
    except Exception as err:  # trimesh raises many types for corrupt input
        if resolver.refused:
            raise SceneError(resolver.refused[0], path) from None
        reason = str(err).strip().splitlines()[0] if str(err).strip() else ""
        raise SceneError(
            f"cannot read {suffix[1:]} file ({type(err).__name__}"
            f"{': ' + quote(reason, 200)[1:-1] if reason else ''})", path) from None
    if resolver.refused:  # trimesh skips unreadable images with a warning; we refuse the file
        raise SceneError(resolver.refused[0], path)
    assert isinstance(loaded, trimesh.Scene)  # force="scene"
    # An OBJ without a material library gets trimesh's default material (grey 0.4 times a
    # grey 2x2 texture: nearly black); kurv draws it in its own default grey instead.
    materials = suffix != ".obj" or _obj_has_materials(path)
    return _flatten(loaded, path, materials)


def _obj_has_materials(path: Path) -> bool:
    """Whether an OBJ names a material library (an ``mtllib`` line)."""
    with path.open("rb") as f:
        return any(line.lstrip().startswith(b"mtllib") for line in f)


def _flatten(loaded: trimesh.Scene, path: Path, materials: bool = True) -> Scene:
    groups: dict[int, tuple[Image.Image | None, list[np.ndarray], list[np.ndarray],
                            list[np.ndarray]]] = {}  # texture, positions, rows, faces
    nodes = 0
    meshes: set[str] = set()
    for node in loaded.graph.nodes_geometry:
        transform, name = loaded.graph[node]
        name = str(name)
        geom = loaded.geometry.get(name)
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        nodes += 1
        meshes.add(name)
        positions, vertices, faces, texture = _world_vertices(
            geom, name, np.asarray(transform, np.float64), materials, path)
        key = id(texture) if texture is not None else 0
        entry = groups.setdefault(key, (texture, [], [], []))
        entry[3].append(faces + sum(len(v) for v in entry[1]))
        entry[1].append(positions)
        entry[2].append(vertices)
    if not groups:
        raise SceneError("the model contains no triangles", path)
    batches = []
    for tex, ps, vs, fs in groups.values():
        # the Morton order of the float64 positions, the rows already float32
        order, faces = morton_permutation(np.concatenate(ps), np.concatenate(fs))
        texture = None if tex is None else _decoded(tex, path)
        batches.append(Batch(np.concatenate(vs)[order], faces, texture))
    positions = np.concatenate([b.vertices[:, :3] for b in batches])
    bounds = np.array([positions.min(axis=0), positions.max(axis=0)], dtype=np.float64)
    if float(np.max(bounds[1] - bounds[0])) <= 0:
        raise SceneError("the model has zero size (all vertices at one point)", path)
    return Scene(source=path, batches=batches, bounds=bounds, node_count=nodes,
                 mesh_count=len(meshes))


def _decoded(image: Image.Image, path: Path) -> Image.Image:
    """`image` (opened by trimesh, not yet decoded) decoded to RGBA8 now, so that a corrupt or
    truncated texture is refused while loading, before any scene is replaced (not at upload)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Pillow warns on oddities it decodes anyway
            return image.convert("RGBA")
    except Exception as err:  # noqa: BLE001 - Pillow raises many types for corrupt data
        name = image.info.get("file_path", "the texture")
        reason = quote(str(err) or "corrupt data", 120)[1:-1]
        raise SceneError(f"image {quote(name)} cannot be decoded ({type(err).__name__}: "
                         f"{reason})", path) from None


def _world_vertices(geom: trimesh.Trimesh, name: str, transform: np.ndarray, materials: bool,
                    path: Path):
    local = np.asarray(geom.vertices, dtype=np.float64)
    bad = int(np.count_nonzero(~np.isfinite(local).all(axis=1)))
    if bad:
        raise SceneError(f"mesh '{name}' has {bad} vertices with NaN or infinite coordinates",
                         path)
    if not np.isfinite(transform).all():
        raise SceneError("a node transform has NaN or infinite entries", path)
    linear = transform[:3, :3]
    with np.errstate(all="ignore"):  # an overflow is refused below, in one line
        positions = local @ linear.T + transform[:3, 3]
    # The GPU draws float32: a finite float64 past its range would become inf (and their
    # normals' cross products overflow), leaving an empty picture.
    if not np.isfinite(positions).all() or np.abs(positions).max() > FLOAT32_MAX:
        raise SceneError(f"mesh {quote(name)} has vertex coordinates beyond float32's range "
                         f"(up to {np.abs(positions).max():.3g})", path)
    faces = np.asarray(geom.faces, dtype=np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= len(positions)):  # a PLY's, say
        raise SceneError(f"mesh {quote(name)} has face indices outside its {len(positions)} "
                         f"vertices (from {faces.min()} to {faces.max()})", path)
    if np.linalg.det(linear) < 0:  # a mirroring transform turns the winding inside out
        faces = faces[:, [0, 2, 1]]
    normals = None
    if "vertex_normals" in geom._cache:  # normals read from the file (trimesh caches them)
        normals = np.asarray(geom.vertex_normals, dtype=np.float64) @ np.linalg.inv(linear)
        lengths = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = normals / np.where(lengths > 0, lengths, 1) if np.all(lengths > 1e-12) else None
    if normals is None:
        # Unnormalised face normals have length 2 * area: their sum is the area-weighted
        # normal (trimesh's sum; its rounding differs from engine/scene/mesh_arrays.py's).
        cross = np.concatenate([face_cross(positions, faces[a:b])
                                for a, b in chunks(len(faces))])
        normals = trimesh.geometry.mean_vertex_normals(len(positions), faces, cross)
        del cross
    else:
        wind_along_normals(positions, faces, normals)
    uv, colors, texture = _material(geom, len(positions), materials)
    # float32 rows from the start: each value rounded once, as when float64 rows were converted
    out = np.empty((len(positions), FLOATS_PER_VERTEX), dtype=np.float32)
    out[:, 0:3], out[:, 3:6], out[:, 6:8], out[:, 8:12] = positions, normals, uv, colors
    return positions, out, faces, texture


def _material(geom: trimesh.Trimesh, count: int, materials: bool = True):
    """Per-vertex uv, linear RGBA base colour and the base-colour image (or None); with
    `materials` false, trimesh's made-up default material is ignored."""
    visual = geom.visual
    uv = np.zeros((count, 2))
    colors = np.tile(DEFAULT_ALBEDO, (count, 1))
    texture = None
    if isinstance(visual, trimesh.visual.TextureVisuals) and materials:
        material = visual.material
        factor = getattr(material, "baseColorFactor", None)
        if factor is None and hasattr(material, "diffuse"):
            factor = material.diffuse
        if factor is not None:
            colors[:] = np.asarray(factor, dtype=np.float64)[:4] / 255.0
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        if image is not None and visual.uv is not None and len(visual.uv) == count:
            uv = np.asarray(visual.uv, dtype=np.float64)
            texture = image
    elif isinstance(visual, trimesh.visual.ColorVisuals) and visual.defined:
        vc = np.asarray(visual.vertex_colors, dtype=np.float64)
        if len(vc) == count:
            colors = vc[:, :4] / 255.0
    return uv, colors, texture
