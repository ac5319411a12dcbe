"""The model and scene file formats kurv reads, by suffix, and the first check of a path given
as a scene: what it is and whether it is there. Light on purpose (no numpy, trimesh or GL):
the command line checks its paths with it before importing any of those, so a missing file
answers at once."""

from __future__ import annotations

from pathlib import Path

from kurv.engine.errors import SceneError

GLTF_SUFFIXES = (".gltf", ".glb")
TRIMESH_SUFFIXES = (".obj", ".ply", ".stl", ".off")
SCENE_SUFFIX = ".toml"


def supported_suffixes() -> set[str]:
    """File suffixes `load_model` accepts, with the dot (``.glb``, ``.obj``, ...)."""
    return set(GLTF_SUFFIXES + TRIMESH_SUFFIXES)


def is_model_path(path: Path) -> bool:
    """Whether `path` names a model file (by its suffix), not a scene file."""
    return path.suffix.lower() in supported_suffixes()


def check_scene_path(path: Path) -> None:
    """Raise `SceneError` (one line naming `path`) unless it is a scene file (.toml) or a model
    file that exists: what `SceneFile.load` checks before reading anything."""
    if is_model_path(path):
        if not path.is_file():
            raise SceneError("model file not found", path)
        return
    if path.suffix.lower() != SCENE_SUFFIX:
        raise SceneError(
            f"not a scene file ({SCENE_SUFFIX}) or a model file ("
            + ", ".join(sorted(supported_suffixes())) + ")", path)
    if not path.is_file():
        raise SceneError("scene file not found", path)
