"""Scene files (TOML): what to render, from where, with which settings and parameters.

One loader serves `kurv render`, `kurv profile`, `kurv compare`, the demo and the Python API.
The top-level keys are ``model``, ``output``, ``[camera]``, ``[params.<effect>]`` and the
pipeline's frame-level settings (kurv's: ``size``, ``effect``, ``view``), read by the same
declarations (engine/params.py) as everything else. Every key is checked when the file is read
(unknown keys, types, ranges, effect and view names), so a bad file fails before anything is
rendered, with one line naming the file and the key. The result carries a `FrameConfig`: the
pipeline's defaults with the file's values on top, which the command line and the demo then
layer their own values onto. The format is documented in docs/scene-format.md;
`SceneFile.to_toml()` writes it back.
"""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from kurv.engine.config import SETTINGS, FrameConfig, parse_size
from kurv.engine.errors import ParamError, SceneError, not_a_file, quote
from kurv.engine.params import Override, coerce, from_dict, param, spec, specs, to_dict
from kurv.engine.scene.camera import MAX_ELEVATION, THREE_QUARTER, Camera, orbit_direction
from kurv.engine.scene.formats import check_scene_path, is_model_path, supported_suffixes
from kurv.engine.scene.gltf_batches import file_cameras
from kurv.engine.scene.model import Scene

FILE_KEYS = ("model", "output", "camera", "params", "animation")  # besides the settings
MAX_SPEED = 100.0  # |speed| of [animation]: a playback rate, not a time
CAMERA_KEYS = ("orbit", "from_file")  # [camera] keys besides Camera's and Fit's fields
MAX_SCENE_FILE_BYTES = 1 << 20  # a scene file is a few hundred bytes; refused beyond 1 MiB
MAX_PATH_CHARS = 4096  # an output path, characters (Linux's PATH_MAX is 4096 bytes)


@dataclass(frozen=True)
class Fit:
    """``[camera]`` with ``fit = true``: frame the model's bounds."""

    fit: bool = param(False, doc="Frame the model's bounds instead of using eye and target")
    fov: float = param(45.0, 1.0, 170.0, unit="degrees", doc="Vertical field of view")
    direction: tuple = param(
        orbit_direction(*THREE_QUARTER),
        doc="From the model's centre towards the eye (need not be unit); the default is a "
        "three-quarter view"
    )
    up: tuple = param((0.0, 1.0, 0.0), doc="Up direction")


@dataclass(frozen=True)
class AnimationSettings:
    """``[animation]``: which glTF clip poses the model, at what time, played how fast.

    `clip` is the animation's name or index (None: the first clip), `time` the time in it in
    seconds, `speed` the playback rate (1 = real time) for the demo and frame sequences.
    """

    clip: int | str | None = None
    time: float = 0.0
    speed: float = 1.0

    def at(self, seconds: float) -> float:
        """The clip time `seconds` of playback after `time`."""
        return self.time + self.speed * seconds


@dataclass(frozen=True)
class SceneFile:
    """A parsed, checked scene.

    Attributes:
        path: the scene file (None for a model rendered directly).
        model: the model file, absolute or relative to the working directory.
        config: the pipeline's defaults with this file's settings and parameter tables applied.
        output: the PNG to write, or None for the default (./kurv-out/<name>.png).
        camera: an explicit camera table (checked values), or None to fit.
        fit: the fitting options when `camera` and `file_camera` are None.
        file_camera: look through the model file's camera of this index (``from_file``).
        tables: the effects whose ``[params.<effect>]`` table the file gives (written back by
            `to_toml`).
        animation: the ``[animation]`` table (clip, time, speed), or None for the rest pose.
    """

    path: Path | None
    model: Path
    config: FrameConfig
    output: Path | None = None
    camera: dict[str, Any] | None = None
    fit: Fit = field(default_factory=Fit)
    tables: tuple[str, ...] = ()
    file_camera: int | None = None
    animation: AnimationSettings | None = None

    @property
    def name(self) -> str:
        """A short name: the scene file's or the model's stem."""
        return (self.path or self.model).stem

    @property
    def source(self) -> Path:
        """The file errors should name."""
        return self.path or self.model

    @property
    def size(self) -> tuple[int, int]:
        """The image size the file asks for (width, height)."""
        return tuple(self.config.settings.size)

    # -- reading ---------------------------------------------------------------------------

    @classmethod
    def load(cls, path: str | Path, defaults: FrameConfig) -> SceneFile:
        """Read and check a scene file, or a model file (rendered with a fitted camera), over
        `defaults` (a pipeline's: `kurv.effects.default_config()`)."""
        path = Path(path)
        check_scene_path(path)
        if is_model_path(path):
            return cls(path=None, model=path, config=defaults)
        try:
            size = path.stat().st_size
            if size > MAX_SCENE_FILE_BYTES:
                raise SceneError(f"the file is {size} bytes; a scene file may have at most "
                                 f"{MAX_SCENE_FILE_BYTES} (MAX_SCENE_FILE_BYTES)", path)
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as err:
            raise SceneError(f"TOML syntax error: {err}", path) from None
        except RecursionError:  # tomllib recurses once per nested array or inline table
            raise SceneError("TOML syntax error: arrays or tables nested too deeply",
                             path) from None
        except (UnicodeDecodeError, OSError) as err:
            raise SceneError(f"cannot read the file ({err})", path) from None
        except ValueError as err:  # e.g. an integer of more than 4300 digits
            raise SceneError(f"TOML syntax error: {err}", path) from None
        try:
            return cls._from_table(path, data, defaults)
        except ParamError as err:
            raise SceneError(err.message, path) from None

    @classmethod
    def _from_table(cls, path: Path, data: dict[str, Any], config: FrameConfig) -> SceneFile:
        setting_keys = [s.name for s in specs(config.settings)]
        known = (*FILE_KEYS[:1], *setting_keys, *FILE_KEYS[1:])
        unknown = [k for k in data if k not in known]
        if unknown:
            raise ParamError(f"unknown key {quote(unknown[0])} (known: {', '.join(known)})")
        if "model" not in data:
            raise ParamError("missing key 'model' (the model file, relative to this file)")
        model = path.parent / _string(data, "model")
        why = not_a_file(model)
        if why is not None:  # "not found", or "is a folder, not a file", a FIFO, ...
            raise ParamError(f"model {quote(data['model'])} {why} (looked at "
                             f"{quote(model, 200)})")
        if model.suffix.lower() not in supported_suffixes():
            raise ParamError(f"model {quote(data['model'])} is not a supported model format")
        settings = {k: data[k] for k in setting_keys if k in data}
        if isinstance(settings.get("size"), str):  # as the command line writes it, "1280x960"
            settings["size"] = parse_size(settings["size"])
        # the effect may name presets ("curvature_ao[high]"): their values follow it
        layer = [o for k, v in settings.items() for o in (
            config.effect_choice(v) if k == "effect" else [Override(SETTINGS, k, v)])]
        config = config.with_layer(layer)
        # a preset's values are written back as its effect's [params] table
        tables = tuple(dict.fromkeys(o.owner for o in layer if o.owner != SETTINGS))
        output = None
        if "output" in data:
            out = _string(data, "output")
            if not out.lower().endswith(".png"):
                raise ParamError(f"output {quote(out)} must be a .png file")
            if len(out) > MAX_PATH_CHARS:  # resolving it would take minutes, for nothing
                raise ParamError(f"output {quote(out)} is longer than any file path "
                                 f"(MAX_PATH_CHARS = {MAX_PATH_CHARS})")
            output = path.parent / out
            # A scene file writes only inside its own folder: a downloaded one must not
            # overwrite the user's files. Writing elsewhere takes the user's own -o.
            folder = path.parent.resolve()
            try:
                inside = (folder / out).resolve().is_relative_to(folder)
            except (OSError, ValueError):  # a NUL byte, a name too long, a link loop
                raise ParamError(f"output {quote(out)} is not a usable file name") from None
            if not inside:
                raise ParamError(f"output {quote(out)} leads outside the scene file's folder "
                                 "(a scene file writes only inside it; give -o to write "
                                 "elsewhere)")
        camera, fit, file_camera = None, Fit(), None
        if "camera" in data:
            camera, fit, file_camera = _camera_table(data["camera"])
        if "params" in data:
            if not isinstance(data["params"], dict):
                raise ParamError("'params' must be a table of tables, e.g. [params.ssao]")
            for owner, table in data["params"].items():
                if owner not in config.params:
                    raise ParamError(f"unknown effect 'params.{owner}' "
                                     f"(known: {', '.join(config.params)})")
                if not isinstance(table, dict):
                    raise ParamError(f"'params.{owner}' must be a table")
                config = config.with_layer(Override.each(owner, table), where="params.")
            tables = tuple(dict.fromkeys((*tables, *data["params"])))
        animation = _animation_table(data["animation"]) if "animation" in data else None
        return cls(path=path, model=model, config=config, output=output, camera=camera,
                   fit=fit, tables=tables, file_camera=file_camera, animation=animation)

    # -- using -----------------------------------------------------------------------------

    def resolve_camera(self, model: Scene, aspect: float,
                       points: np.ndarray | None = None) -> Camera:
        """The camera for `model` at image `aspect` (width / height); a fitted camera frames
        `points` (world units) instead of the model's vertices when given (every pose of a
        clip, for a sequence)."""
        bounds = model.bounds
        if self.file_camera is not None:
            return file_camera(model, self.file_camera, self.source)
        try:
            if not np.isfinite(bounds).all():
                raise ValueError("the model's positions are not finite (its node transforms "
                                 "overflow)")
            if self.camera is None:
                f = self.fit
                camera = Camera.fit(model.sample_points() if points is None else points,
                                    aspect, fov=f.fov, direction=f.direction, up=f.up)
            else:
                values = dict(self.camera)
                if "near" not in values or "far" not in values:
                    with np.errstate(all="ignore"):  # overflow: validate() says what is wrong
                        near, far = clip_range(np.asarray(values["eye"]), bounds)
                    values.setdefault("near", near)
                    values.setdefault("far", max(far, values["near"] * 2))
                camera = Camera(**values)
            camera.validate()
        except ValueError as err:
            raise SceneError(str(err), self.source) from None
        return camera

    def with_camera(self, layer: dict[str, Any]) -> SceneFile:
        """This scene with the command line's camera on top: `layer` holds ``[camera]`` keys
        (``--camera`` gives eye, target, up, fov, near, far; ``--orbit`` gives orbit;
        ``--camera-from-file`` gives from_file), checked as a scene file's are.

        Keys the layer does not give keep the scene's values where they still apply: ``--camera
        fov=30`` narrows a fitted camera and an explicit one alike; ``--orbit`` fits from that
        direction with the scene's fov and up; eye and target replace a fitted camera (both are
        needed then). Raises ParamError.
        """
        if not layer:
            return self
        if "from_file" in layer:
            table: dict[str, Any] = {"from_file": layer["from_file"]}
        else:
            now = self.camera if self.camera is not None else to_dict(self.fit)
            kept = {k: now[k] for k in ("fov", "up") if k in now}
            if "orbit" in layer:
                table = {**kept, "fit": True, **layer}
            elif "eye" in layer or "target" in layer:
                table = {**kept, **(self.camera or {}), **layer}
                if "eye" in layer and self.camera is not None:  # clip range from the new eye
                    for key in ("near", "far"):
                        if key not in layer:
                            table.pop(key, None)
                for key in ("eye", "target"):
                    if key not in table:
                        raise ParamError(f"give {key}= too (the scene's camera is fitted)")
            elif self.camera is not None:
                table = {**self.camera, **layer}
            else:
                extra = [k for k in layer if k in ("near", "far")]
                if extra:
                    raise ParamError(f"{extra[0]}= needs eye= and target= (the scene's camera "
                                     "is fitted)")
                table = {**to_dict(self.fit), "fit": True, **layer}
        camera, fit, index = _camera_table(table)
        return dataclasses.replace(self, camera=camera, fit=fit, file_camera=index)

    def pose(self, model: Scene, time: float | None = None) -> tuple[int | str | None, float]:
        """(clip, time) to pose `model` with: the file's ``[animation]``, with `time` (seconds,
        e.g. from ``--time``) replacing its time; without either, the rest pose (None, 0)."""
        settings = self.animation
        if settings is None and time is None:
            return None, 0.0
        settings = settings or AnimationSettings()
        if time is not None:
            settings = AnimationSettings(settings.clip, time, settings.speed)
        if model.animation is None:
            return None, 0.0  # nothing moves (the loader warned if the file asked for a clip)
        clip = 0 if settings.clip is None else settings.clip
        model.animation.clip_index(clip)  # a SceneError naming the clips when unknown
        return clip, settings.time

    def with_config(self, config: FrameConfig, tables: tuple[str, ...] | None = None
                    ) -> SceneFile:
        """This scene with another configuration (and, optionally, the tables to write)."""
        return dataclasses.replace(self, config=config,
                                   tables=self.tables if tables is None else tables)

    def to_toml(self, camera: Camera | None = None, relative_to: Path | None = None) -> str:
        """This scene as TOML; with `camera`, an explicit camera replaces fitting."""
        base = relative_to or (self.path.parent if self.path else Path.cwd())
        table: dict[str, Any] = {"model": _relative(self.model, base),
                                 **to_dict(self.config.settings)}
        if camera is not None:
            table["camera"] = to_dict(camera)
        elif self.file_camera is not None:
            table["camera"] = {"from_file": self.file_camera}
        elif self.camera is not None:
            table["camera"] = {k: list(v) if isinstance(v, tuple) else v
                               for k, v in self.camera.items()}
        else:
            table["camera"] = {"fit": True, **{k: v for k, v in to_dict(self.fit).items()
                                               if k != "fit"}}
        if self.tables:
            table["params"] = {name: to_dict(self.config.of(name)) for name in self.tables}
        if self.animation is not None:
            a = self.animation
            table["animation"] = {**({"clip": a.clip} if a.clip is not None else {}),
                                  "time": a.time, "speed": a.speed}
        return tomli_w.dumps(table)


# -- helpers ----------------------------------------------------------------------------------


def clip_range(eye: np.ndarray, bounds: np.ndarray) -> tuple[float, float]:
    """Near and far distances that keep a box in view from `eye` (world units)."""
    lo, hi = bounds
    radius = float(np.linalg.norm(hi - lo)) / 2 or 1.0
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    far = float(np.max(np.linalg.norm(corners - eye, axis=1))) * 1.05
    nearest = float(np.linalg.norm(np.clip(eye, lo, hi) - eye))  # 0 when inside the box
    near = max(nearest * 0.5, radius * 1e-4)
    return near, max(far, near * 2)


def _string(data: dict[str, Any], key: str) -> str:
    value = data[key]
    if not isinstance(value, str) or not value:
        raise ParamError(f"'{key}' must be a non-empty string, got {quote(repr(value))}")
    return value


def file_camera(model: Scene, index: int, source: Path) -> Camera:
    """The model file's camera number `index` (0 = the first camera node, in the order of
    engine/scene/gltf_batches.py `file_cameras`), as a kurv camera at the model's pose."""
    cameras = file_cameras(model)
    if not 0 <= index < len(cameras):
        have = (f"it has {len(cameras)} (0 to {len(cameras) - 1})" if cameras
                else "it has none")
        raise SceneError(f"camera {index} of the model file does not exist: {have}", source)
    found = cameras[index]
    if found.camera is None:
        raise SceneError(f"camera {index} of the model file cannot be used: "
                         f"{found.unsupported}", source)
    return found.camera


def orbit_angles(value: Any) -> tuple[float, float]:
    """A checked orbit ``[azimuth, elevation]`` in degrees; ParamError says what is wrong."""
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
        raise ParamError(f"expected [azimuth, elevation] in degrees, got {value!r}")
    azimuth, elevation = (float(v) for v in value)
    if not (np.isfinite(azimuth) and np.isfinite(elevation)):
        raise ParamError("azimuth and elevation must be finite numbers")
    if abs(elevation) > MAX_ELEVATION:
        raise ParamError(f"elevation {elevation:g} is out of range "
                         f"[-{MAX_ELEVATION:g}, {MAX_ELEVATION:g}] degrees")
    return azimuth, elevation


def _animation_table(table: Any) -> AnimationSettings:
    if not isinstance(table, dict):
        raise ParamError("'animation' must be a table")
    for key in table:
        if key not in ("clip", "time", "speed"):
            raise ParamError(f"unknown key 'animation.{key}' (known: clip, time, speed)")
    clip = table.get("clip")
    if clip is not None and not ((isinstance(clip, int) and not isinstance(clip, bool)
                                  and clip >= 0) or (isinstance(clip, str) and clip)):
        raise ParamError("animation.clip must be an animation's name or index (0, 1, ...)")
    values = {}
    for key, lo, hi in (("time", 0.0, None), ("speed", -MAX_SPEED, MAX_SPEED)):
        if key not in table:
            continue
        value = table[key]
        if (not isinstance(value, int | float) or isinstance(value, bool)
                or not np.isfinite(value) or value < lo or (hi is not None and value > hi)):
            bounds = f"at least {lo:g}" if hi is None else f"from {lo:g} to {hi:g}"
            raise ParamError(f"animation.{key} must be a number {bounds}, got {value!r}")
        values[key] = float(value)
    return AnimationSettings(clip=clip, **values)


def _camera_table(table: Any) -> tuple[dict[str, Any] | None, Fit, int | None]:
    """A checked ``[camera]`` table: (explicit camera values or None, fitting, file camera)."""
    if not isinstance(table, dict):
        raise ParamError("'camera' must be a table")
    camera_keys = {s.name for s in specs(Camera)}
    fit_keys = {s.name for s in specs(Fit)}
    for key in table:
        if key not in camera_keys | fit_keys | set(CAMERA_KEYS):
            known = ", ".join(sorted(camera_keys | fit_keys | set(CAMERA_KEYS)))
            raise ParamError(f"unknown key {quote('camera.' + str(key))} (known: {known})")
    if "from_file" in table:
        index = table["from_file"]
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            raise ParamError(f"camera.from_file must be a camera's index (0, 1, ...), "
                             f"got {index!r}")
        others = [k for k in table if k != "from_file"]
        if others:
            raise ParamError(f"camera.from_file cannot be combined with camera.{others[0]}")
        return None, Fit(), index
    if "orbit" in table:
        if "direction" in table:
            raise ParamError("camera.orbit and camera.direction both give the view's "
                             "direction: give one")
        try:
            azimuth, elevation = orbit_angles(table["orbit"])
        except ParamError as err:
            raise ParamError(f"camera.orbit: {err.message}") from None
        up = coerce(spec(Fit, "up"), table.get("up", Fit.up), "camera.")
        if not (np.isfinite(up).all() and np.linalg.norm(up) > 0):
            raise ParamError("camera.up must be a finite, non-zero vector")
        direction = orbit_direction(azimuth, elevation, up)
        table = {**{k: v for k, v in table.items() if k != "orbit"}, "direction": direction}
        table.setdefault("fit", True)
    if table.get("fit") is True or ("eye" not in table and "target" not in table):
        if table and table.get("fit") is not True:
            raise ParamError("camera needs 'eye' and 'target', or 'fit = true'")
        extra = [k for k in table if k not in fit_keys]
        if extra:
            raise ParamError(f"camera.{extra[0]} cannot be combined with fit = true")
        fit = from_dict(Fit, table, "camera.")
        try:  # framing a unit box checks direction and up now, not at render time
            Camera.fit(np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]), 1.0, fov=fit.fov,
                       direction=fit.direction, up=fit.up)
        except ValueError as err:
            raise ParamError(str(err)) from None
        return None, fit, None
    if "fit" in table and table["fit"] is not False:
        coerce(spec(Fit, "fit"), table["fit"], "camera.")
    for key in ("eye", "target"):
        if key not in table:
            raise ParamError(f"camera needs '{key}' (or fit = true)")
    values = {k: coerce(spec(Camera, k), v, "camera.") for k, v in table.items()
              if k in camera_keys}
    if "direction" in table:
        raise ParamError("camera.direction only applies with fit = true")
    candidate = Camera(**{"near": 1.0, "far": 2.0, **values})
    try:
        candidate.validate()
    except ValueError as err:
        raise ParamError(str(err)) from None
    return values, Fit(), None


def _relative(path: Path, base: Path) -> str:
    try:
        return Path(path).resolve().relative_to(base.resolve()).as_posix()
    except ValueError:
        return str(Path(path).resolve())
