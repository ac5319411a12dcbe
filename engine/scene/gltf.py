"""Loading models: glTF 2.0 (.gltf with its buffers and images, .glb) and whatever else trimesh
reads (OBJ, PLY, STL, OFF), into a world-space `Scene`.

The only module that imports trimesh. Every node is placed with its world transform (TRS or
matrix, a mesh used by several nodes appears at each), every primitive keeps its base-colour
factor and texture, and vertex normals come from the file or, when it has none, are computed
area-weighted. External files a model refers to are read only from inside the model's folder:
a URI with a scheme (http:, file:, ...) or a path leading out of the folder is refused.
Whatever is wrong with a file becomes one `SceneError` line naming it.
"""

from __future__ import annotations

import json
import logging
import os
import struct
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import trimesh
from PIL import Image

from kurv.engine.errors import SceneError
from kurv.engine.scene.mesh_order import morton_order
from kurv.engine.scene.model import FLOATS_PER_VERTEX, Batch, Scene

# trimesh logs recoverable problems at WARNING; they would reach stderr as stray lines.
logging.getLogger("trimesh").setLevel(logging.ERROR)

DEFAULT_ALBEDO = (0.8, 0.8, 0.8, 1.0)  # linear RGBA for models without any colour
# Required extensions that change how geometry is stored; trimesh cannot decode them.
UNSUPPORTED_EXTENSIONS = {"KHR_draco_mesh_compression", "EXT_meshopt_compression",
                          "KHR_meshopt_compression"}


def supported_suffixes() -> set[str]:
    """File suffixes `load_model` accepts, with the dot (``.glb``, ``.obj``, ...)."""
    return {"." + f for f in trimesh.available_formats() if "." not in f and f != "stl_ascii"}


class _FolderResolver(trimesh.resolvers.FilePathResolver):
    """Gives trimesh the files a model refers to, but only from inside the model's folder."""

    def __init__(self, model: Path):
        super().__init__(str(model))
        self.root = Path(self.parent).resolve()
        self.refused: list[str] = []

    def get(self, name: str) -> bytes:
        path = self.check(name)
        if not path.is_file():
            self.refused.append(f"'{name}' does not exist next to the model")
            raise FileNotFoundError(name)
        return path.read_bytes()

    def check(self, name: str) -> Path:
        """The path `name` refers to, or an error (recorded) when it is not allowed."""
        parsed = urlparse(name.strip())
        if parsed.scheme or parsed.netloc or name.strip().startswith("//"):
            self.refused.append(f"refusing external reference '{name}' (not a relative file)")
            raise PermissionError(name)
        relative = unquote(parsed.path)
        if os.path.isabs(relative):
            self.refused.append(f"refusing absolute path '{name}' (only paths relative to the "
                                "model's folder are read)")
            raise PermissionError(name)
        path = (self.root / relative).resolve()
        if not path.is_relative_to(self.root):
            self.refused.append(f"refusing reference '{name}', which leads outside {self.root}")
            raise PermissionError(name)
        return path

    def namespaced(self, namespace: str) -> _FolderResolver:
        raise PermissionError(namespace)  # archives with sub-folders are not supported


def load_model(path: str | os.PathLike) -> Scene:
    """Load a model file into a world-space scene.

    Raises:
        SceneError: the file is missing, unreadable, corrupt, refers outside its folder, has no
            triangles, or has non-finite vertex positions.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneError("model file not found", path)
    suffix = path.suffix.lower()
    if suffix not in supported_suffixes():
        known = ", ".join(sorted(supported_suffixes()))
        raise SceneError(f"unsupported model format '{suffix}' (supported: {known})", path)
    if suffix in (".gltf", ".glb"):
        _check_gltf_container(path)
    resolver = _FolderResolver(path)
    try:
        loaded = trimesh.load(str(path), force="scene", process=False, resolver=resolver)
    except Exception as err:  # trimesh raises many types for corrupt input
        if resolver.refused:
            raise SceneError(resolver.refused[0], path) from None
        reason = str(err).strip().splitlines()[0][:200] if str(err).strip() else ""
        raise SceneError(
            f"cannot read {suffix[1:]} file ({type(err).__name__}{': ' if reason else ''}{reason})",
            path,
        ) from None
    if resolver.refused:  # trimesh skips unreadable images with a warning; we refuse the file
        raise SceneError(resolver.refused[0], path)
    assert isinstance(loaded, trimesh.Scene)  # force="scene"
    return _flatten(loaded, path)


def _check_gltf_container(path: Path) -> None:
    """Check the glTF JSON (and a .glb's header and chunks) before trimesh sees the file.

    trimesh's messages for broken containers are vague or misleading; these say what is wrong.
    """
    data = path.read_bytes()
    if path.suffix.lower() == ".glb":
        if len(data) < 20 or data[:4] != b"glTF":
            raise SceneError("not a binary glTF file (no 'glTF' header)", path)
        version, length = struct.unpack_from("<II", data, 4)
        if version != 2:
            raise SceneError(f"glTF version {version} is not supported (only 2.0)", path)
        if length > len(data):
            raise SceneError(f"truncated: the header says {length} bytes, the file has "
                             f"{len(data)}", path)
        chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
        if chunk_type != 0x4E4F534A or 20 + chunk_length > len(data):  # "JSON"
            raise SceneError("corrupt binary glTF: the first chunk is not a complete JSON "
                             "chunk", path)
        text = data[20 : 20 + chunk_length]
    else:
        text = data
    try:
        document = json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SceneError(f"not valid glTF JSON ({err})", path) from None
    if not isinstance(document, dict) or not isinstance(document.get("asset"), dict):
        raise SceneError("not a glTF document (no 'asset' object)", path)
    version = str(document["asset"].get("version", ""))
    if not version.startswith("2."):
        raise SceneError(f"glTF version '{version}' is not supported (only 2.0)", path)
    required = set(document.get("extensionsRequired") or ()) & UNSUPPORTED_EXTENSIONS
    if required:
        raise SceneError(f"the file requires the glTF extension {sorted(required)[0]}, which "
                         "kurv cannot decode (re-export it without mesh compression)", path)


def _flatten(loaded: trimesh.Scene, path: Path) -> Scene:
    groups: dict[int, tuple[Image.Image | None, list[np.ndarray], list[np.ndarray]]] = {}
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
        vertices, faces, texture = _world_vertices(geom, name, np.asarray(transform, np.float64),
                                                   path)
        key = id(texture) if texture is not None else 0
        entry = groups.setdefault(key, (texture, [], []))
        entry[2].append(faces + sum(len(v) for v in entry[1]))
        entry[1].append(vertices)
    if not groups:
        raise SceneError("the model contains no triangles", path)
    batches = []
    for tex, vs, fs in groups.values():
        vertices, faces = morton_order(np.concatenate(vs), np.concatenate(fs))
        batches.append(Batch(vertices.astype(np.float32), faces.astype(np.uint32), tex))
    positions = np.concatenate([b.vertices[:, :3] for b in batches])
    bounds = np.array([positions.min(axis=0), positions.max(axis=0)], dtype=np.float64)
    if float(np.max(bounds[1] - bounds[0])) <= 0:
        raise SceneError("the model has zero size (all vertices at one point)", path)
    return Scene(source=path, batches=batches, bounds=bounds, node_count=nodes,
                 mesh_count=len(meshes))


def _world_vertices(geom: trimesh.Trimesh, name: str, transform: np.ndarray, path: Path):
    local = np.asarray(geom.vertices, dtype=np.float64)
    bad = int(np.count_nonzero(~np.isfinite(local).all(axis=1)))
    if bad:
        raise SceneError(f"mesh '{name}' has {bad} vertices with NaN or infinite coordinates",
                         path)
    if not np.isfinite(transform).all():
        raise SceneError("a node transform has NaN or infinite entries", path)
    linear = transform[:3, :3]
    positions = local @ linear.T + transform[:3, 3]
    faces = np.asarray(geom.faces, dtype=np.int64)
    if np.linalg.det(linear) < 0:  # a mirroring transform turns the winding inside out
        faces = faces[:, [0, 2, 1]]
    normals = None
    if "vertex_normals" in geom._cache:  # normals read from the file (trimesh caches them)
        normals = np.asarray(geom.vertex_normals, dtype=np.float64) @ np.linalg.inv(linear)
        lengths = np.linalg.norm(normals, axis=1, keepdims=True)
        normals = normals / np.where(lengths > 0, lengths, 1) if np.all(lengths > 1e-12) else None
    tri = positions[faces]
    # Unnormalised face normals have length 2 * area: their sum is the area-weighted normal.
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if normals is None:
        normals = trimesh.geometry.mean_vertex_normals(len(positions), faces, cross)
    else:
        # Two-sided shading flips normals on back faces, so the winding must agree with the
        # file's normals: rewind the faces that point against them.
        against = np.einsum("ij,ij->i", cross, normals[faces].sum(axis=1)) < 0
        faces[against] = faces[against][:, [0, 2, 1]]
    uv, colors, texture = _material(geom, len(positions))
    out = np.empty((len(positions), FLOATS_PER_VERTEX), dtype=np.float64)
    out[:, 0:3], out[:, 3:6], out[:, 6:8], out[:, 8:12] = positions, normals, uv, colors
    return out, faces, texture


def _material(geom: trimesh.Trimesh, count: int):
    """Per-vertex uv, linear RGBA base colour and the base-colour image (or None)."""
    visual = geom.visual
    uv = np.zeros((count, 2))
    colors = np.tile(DEFAULT_ALBEDO, (count, 1))
    texture = None
    if isinstance(visual, trimesh.visual.TextureVisuals):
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
