"""The model and scene file formats kurv reads, by suffix, and the first check of a path given
as a scene: what it is and whether it is there. Light on purpose (no numpy, trimesh or GL):
the command line checks its paths with it before importing any of those, so a missing file
answers at once."""

from __future__ import annotations

from pathlib import Path

from kurv.engine.errors import SceneError, not_a_file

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
        why = not_a_file(path)  # "not found", or "is a folder, not a file", a FIFO, ...
        if why is not None:
            raise SceneError("model file not found" if why == "not found" else
                             f"the model {why}", path)
        return
    if path.suffix.lower() != SCENE_SUFFIX:
        raise SceneError(
            f"not a scene file ({SCENE_SUFFIX}) or a model file ("
            + ", ".join(sorted(supported_suffixes())) + ")", path)
    why = not_a_file(path)
    if why is not None:
        raise SceneError("scene file not found" if why == "not found" else
                         f"the scene file {why}", path)
