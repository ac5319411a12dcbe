"""The cases of the quality suite and the fixed rule that splits them into a tuning and a check set.

A *source* is one scene to compare on: a procedural stress scene (engine/scene/stress.py), a
scene file of the repository (scenes/*.toml), a model file of the repository that no scene file
uses (scenes/assets, tests/data; rendered as `kurv render MODEL` shows it, fitted camera, auto
radius), or a model file under a folder given with ``--models``. A *case* is a source at one
radius: RADIUS_SCALES times the radius the source runs with (its scene file's, else the auto
radius; the stress scenes' is their design radius, 1).

The split (docs/quality.md, "The split"), written down before any result was looked at:

* every case of a source goes to its source's set (its three radii are never split);
* a stress scene: the instances of each family, in the order engine/scene/stress.py `FAMILIES`
  lists them (increasing in the length the family varies), alternate tune, check, tune, ...;
* a model: its *group* is the model file's stem in lower case with everything but letters and
  digits removed (``sponza_s_lod4.glb`` -> ``sponzaslod4``, ``DamagedHelmet.glb`` ->
  ``damagedhelmet``); the group is in the check set when the first byte of the SHA-256 of
  SPLIT_SALT + group is odd, else in the tuning set. Every scene file and copy of a model
  shares its group, so a model held out is held out at every radius, camera and format.
  SPLIT_SALT is ``kurv-quality-split/3/``: 3 is the smallest k for which the salt
  ``kurv-quality-split/k/`` splits the repository's 16 model groups 8 : 8 (chosen from the
  group names alone, before any case was run; it stays fixed when models are added).

The hash keeps each model's set when models are added; the alternation puts every failure class
in both sets.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from kurv.engine.scene import stress

REPO = Path(__file__).resolve().parent.parent
RADIUS_SCALES = (0.3, 1.0, 3.0)
SETS = ("tune", "check")
SPLIT_SALT = "kurv-quality-split/3/"
MODEL_FORMATS = (".glb", ".gltf", ".obj", ".ply", ".stl")  # preference order within a folder
REPO_MODEL_FOLDERS = (REPO / "scenes" / "assets", REPO / "tests" / "data")


@dataclass(frozen=True)
class Source:
    """One scene the suite compares on.

    Attributes:
        name: e.g. ``stress/fins-p0.25``, ``scene/default``, ``model/armadillo``.
        kind: "stress" or "model" (scene files and model files are both "model").
        group: what the split decides by (the stress instance's name, or the model's group).
        set: "tune" or "check".
        path: the scene or model file (for stress scenes: None until written).
        stress: the stress scene's name, or None.
    """

    name: str
    kind: str
    group: str
    set: str
    path: Path | None = None
    stress: str | None = None


@dataclass(frozen=True)
class Case:
    """A source at one radius (`scale` times the source's own)."""

    source: Source
    scale: float

    @property
    def name(self) -> str:
        """e.g. ``stress/fins-p0.25@0.3x``."""
        return f"{self.source.name}@{self.scale:g}x"


def model_group(path: Path) -> str:
    """The split group of a model file (see the module docstring)."""
    return re.sub(r"[^a-z0-9]", "", path.stem.lower())


def model_set(group: str) -> str:
    """The set of a model group: "check" when SHA-256(SPLIT_SALT + group)'s first byte is odd."""
    return SETS[hashlib.sha256((SPLIT_SALT + group).encode()).digest()[0] & 1]


def stress_sources() -> list[Source]:
    """Every stress instance, alternating tune / check within its family."""
    out = []
    for build, values in stress.FAMILIES.values():
        for i, value in enumerate(values):
            name = build(value).name
            out.append(Source(f"stress/{name}", "stress", name, SETS[i % 2], stress=name))
    return out


def find_models(folders: Sequence[Path]) -> list[Path]:
    """One file per model under `folders`. A folder holding models in several formats holds
    copies of the same models (an OBJ and the .glb made from it, a sample's glTF/ and
    glTF-Binary/ subfolders, which count as their parent): only its files of the most preferred
    format (MODEL_FORMATS) are taken."""
    by_folder: dict[Path, list[Path]] = {}
    for folder in folders:
        for path in sorted(folder.rglob("*")):
            if path.suffix.lower() not in MODEL_FORMATS or not path.is_file():
                continue
            parent = path.parent.parent if path.parent.name.startswith("glTF") else path.parent
            by_folder.setdefault(parent, []).append(path)
    models = []
    for paths in by_folder.values():
        best = min(MODEL_FORMATS.index(p.suffix.lower()) for p in paths)
        models += [p for p in paths if MODEL_FORMATS.index(p.suffix.lower()) == best]
    return sorted(models)


def scene_model(path: Path) -> Path:
    """The model file a scene file names (resolved against the scene file's folder)."""
    import tomllib

    data = tomllib.loads(path.read_text(encoding="utf-8"))
    return (path.parent / data["model"]).resolve()


def model_sources(extra_folders: Sequence[Path] = ()) -> list[Source]:
    """The repository's scene files and unused model files, then the models under
    `extra_folders` (each model once)."""
    out = []
    used = set()
    for path in sorted((REPO / "scenes").glob("*.toml")):
        model = scene_model(path)
        used.add(model)
        group = model_group(model)
        out.append(Source(f"scene/{path.stem}", "model", group, model_set(group), path))
    for model in find_models([f for f in REPO_MODEL_FOLDERS if f.is_dir()]):
        if model.resolve() in used:
            continue
        group = model_group(model)
        out.append(Source(f"model/{model.stem}", "model", group, model_set(group), model))
    names = {s.name for s in out}
    for folder in extra_folders:
        for model in find_models([folder]):
            group = model_group(model)
            name = f"{folder.name}/{model.relative_to(folder).with_suffix('')}"
            if name in names:
                continue
            names.add(name)
            out.append(Source(name, "model", group, model_set(group), model))
    return out


def cases(which: str = "all", extra_folders: Sequence[Path] = (),
          scales: tuple[float, ...] = RADIUS_SCALES) -> list[Case]:
    """The cases of set `which` ("tune", "check" or "all"), sources in order, each at `scales`."""
    sources = [*stress_sources(), *model_sources(extra_folders)]
    return [Case(s, k) for s in sources if which in ("all", s.set) for k in scales]
