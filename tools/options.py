"""Command-line options shared by the subcommands: the scene, ``--size``, ``--effect``,
``--radius``, ``--view``, ``--set`` and the camera (``--camera``, ``--orbit``,
``--camera-from-file``), read and checked through the same declarations as scene files.

``--size``, ``--effect``, ``--radius``, ``--view`` and ``--ao-resolution`` are the frame-level
settings (effects/frame_settings.py `FrameSettings`); ``--set owner.param=value`` sets any
effect's parameter; the camera options are a ``[camera]`` table on the command line
(engine/scene/scene_file.py `SceneFile.with_camera`). All are checked before anything renders,
against a default `FrameConfig`, so a typo fails at once with one line naming the option.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from kurv.effects import default_config, pipeline
from kurv.engine.config import FrameConfig, parse_size
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override, coerce, parse_text, spec, specs

# setting -> the option that gives it on the command line
SETTING_OPTIONS = {"size": "--size", "effect": "--effect", "radius": "--radius",
                   "view": "--view", "ao_resolution": "--ao-resolution"}
CAMERA_OPTION_KEYS = ("eye", "target", "up", "fov", "near", "far")  # --camera KEY=VALUE
TURNTABLE_SECONDS = 6  # one turn of --turntable's GIF or MP4, and of Session.turntable's frames


def bundled_scenes() -> Path:
    """The folder of the scene files shipped with kurv."""
    return Path(str(resources.files("kurv.scenes")))


def default_scene() -> Path:
    """The bundled default scene: the Stanford dragon with curvature AO."""
    return bundled_scenes() / "default.toml"


def scene_argument(text: str | None) -> Path | None:
    """A command's SCENE argument, checked (a scene or model file that exists) before anything
    heavy is imported; None when it is not given (the bundled default scene)."""
    from kurv.engine.scene.formats import check_scene_path

    if text is None:
        return None
    path = Path(text)
    check_scene_path(path)
    return path


@dataclass(frozen=True)
class FrameOptions:
    """What the command line says about the frame: settings given and ``--set`` overrides."""

    settings: dict[str, Any] = field(default_factory=dict)
    overrides: tuple[Override, ...] = ()
    camera: dict[str, Any] = field(default_factory=dict)  # [camera] keys (SceneFile.with_camera)

    def session_args(self) -> dict[str, Any]:
        """These options as `Session.set` (tools/api.py) takes them."""
        return {**self.settings, "overrides": self.overrides, "camera": self.camera,
                "camera_source": "--camera"}


def _setting_help(name: str) -> str:
    s = spec(pipeline().Settings, name)
    if s.choices:
        return f"{s.doc}: {', '.join(s.choices)} (overrides the scene file)"
    return f"{s.doc} (overrides the scene file)"


def add_frame_options(parser: argparse.ArgumentParser) -> None:
    """--size, --effect, --radius, --view, --set and the camera options, as every rendering
    command takes them."""
    add_size_option(parser)
    parser.add_argument("--effect", metavar="NAME", help=_setting_help("effect"))
    add_radius_option(parser)
    parser.add_argument("--view", metavar="NAME", help=_setting_help("view"))
    add_ao_resolution_option(parser)
    add_set_option(parser)
    add_camera_options(parser)


def add_ao_resolution_option(parser: argparse.ArgumentParser) -> None:
    """--ao-resolution full|half (the frame's AO resolution)."""
    parser.add_argument("--ao-resolution", dest="ao_resolution", metavar="full|half",
                        help=_setting_help("ao_resolution"))


def add_radius_option(parser: argparse.ArgumentParser) -> None:
    """--radius auto|R (the frame's AO radius)."""
    parser.add_argument("--radius", metavar="auto|R",
                        help="AO radius of every AO effect: auto (the default: a fraction of the "
                        "model's bounding radius) or world units (overrides the scene file; an "
                        "effect's own radius set with --set wins)")


def add_camera_options(parser: argparse.ArgumentParser) -> None:
    """--camera KEY=VALUE ..., --orbit AZIMUTH,ELEVATION and --camera-from-file N."""
    group = parser.add_argument_group("camera (over the scene file's [camera])")
    group.add_argument(
        "--camera", metavar="KEY=VALUE", nargs="+", action="extend", default=[],
        help="camera keys, e.g. --camera eye=0,1,4 target=0,0.5,0 up=0,1,0 fov=40 (also near=, "
        "far=): eye and target give an explicit camera, fov and up alone change the scene's")
    group.add_argument(
        "--orbit", metavar="AZIMUTH,ELEVATION",
        help="look at the fitted target from AZIMUTH degrees round (0 = from +z, 90 = from +x) "
        "and ELEVATION degrees up, framing the model (a negative azimuth: --orbit=-30,20)")
    group.add_argument("--camera-from-file", type=int, metavar="N",
                       help="look through the glTF file's camera N (0 = the first)")


def add_size_option(parser: argparse.ArgumentParser) -> None:
    """--size WxH."""
    parser.add_argument("--size", metavar="WxH",
                        help="image size in pixels, e.g. 1280x960 (overrides the scene file)")


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """--set EFFECT.PARAM=VALUE (repeatable)."""
    owners = [name for name, cls in pipeline().effects.items() if specs(cls.Params)]
    parser.add_argument(
        "--set", dest="overrides", metavar="EFFECT.PARAM=VALUE", action="append", default=[],
        help="set a parameter, e.g. --set curvature_ao.radius=0.3 (repeatable); effects with "
        "parameters: " + ", ".join(owners))


def parse_frame_options(args: argparse.Namespace) -> FrameOptions:
    """Parse and check the frame options present on `args` (--size, --effect, --radius,
    --view, --set and the camera): the one place their text becomes typed values."""
    settings: dict[str, Any] = {}
    presets: list[Override] = []  # the values of the presets --effect names, before --set's
    defaults = default_config()
    for name, option in SETTING_OPTIONS.items():
        given = getattr(args, name, None)
        if given is None:
            continue
        declared = spec(defaults.settings, name)
        try:
            if not isinstance(given, str):  # typed by argparse already (compare's --radius)
                value = coerce(declared, given)
            elif name == "size":
                value = parse_size(given)  # "WxH"
            elif name == "effect":  # "curvature_ao[high]": the effect and its presets' values
                effect, *presets = defaults.effect_choice(given)
                value = parse_text(declared, effect.value)
            else:
                value = parse_text(declared, given)  # as --set reads it ("0.5" is a number)
        except ParamError as err:  # "effect: 'x' is not one of ..." -> "--effect: 'x' is ..."
            raise KurvError(err.message.removeprefix(f"{name}: "), option) from None
        settings[name] = value
    overrides = parse_overrides(getattr(args, "overrides", []))
    return FrameOptions(settings, (*presets, *overrides), parse_camera_options(args))


def parse_camera_options(args: argparse.Namespace) -> dict[str, Any]:
    """The camera options present on `args` as ``[camera]`` keys (values checked)."""
    from kurv.engine.scene.camera import Camera  # numpy and pyglm: only once they are given

    layer: dict[str, Any] = {}
    for text in getattr(args, "camera", None) or []:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key or not value.strip():
            raise KurvError(f"'{text}' is not of the form KEY=VALUE (keys: "
                            f"{', '.join(CAMERA_OPTION_KEYS)})", "--camera")
        if key not in CAMERA_OPTION_KEYS:
            raise KurvError(f"unknown key '{key}' (known: {', '.join(CAMERA_OPTION_KEYS)})",
                            "--camera")
        try:
            layer[key] = parse_text(spec(Camera, key), value, "camera.")
        except ParamError as err:
            raise KurvError(err.message, "--camera") from None
    orbit = getattr(args, "orbit", None)
    if orbit is not None:
        if "eye" in layer or "target" in layer:
            raise KurvError("cannot be combined with --camera eye= or target= (the orbit "
                            "places the eye)", "--orbit")
        layer["orbit"] = parse_orbit(orbit)
    index = getattr(args, "camera_from_file", None)
    if index is not None:
        if layer:
            raise KurvError("cannot be combined with --camera or --orbit", "--camera-from-file")
        if index < 0:
            raise KurvError(f"{index} is not a camera's index (0, 1, ...)", "--camera-from-file")
        layer["from_file"] = index
    return layer


def parse_orbit(text: str) -> tuple[float, float]:
    """``AZIMUTH,ELEVATION`` in degrees (elevation within +-89), checked."""
    from kurv.engine.scene.scene_file import orbit_angles

    try:
        angles = [float(v) for v in text.split(",")]
    except ValueError:
        angles = []
    if len(angles) != 2:
        raise KurvError(f"'{text}' is not of the form AZIMUTH,ELEVATION (degrees, e.g. 30,20)",
                        "--orbit")
    try:
        return orbit_angles(angles)
    except ParamError as err:
        raise KurvError(err.message, "--orbit") from None


def parse_override(text: str, defaults: FrameConfig | None = None,
                   source: str = "--set") -> Override:
    """``owner.param=value`` as a typed `Override`, its value parsed and checked against the
    declaration of `defaults` (kurv's pipeline's by default); ParamError naming `source`."""
    config = defaults if defaults is not None else default_config()
    key, sep, value = text.partition("=")
    owner, dot, name = key.strip().partition(".")
    name = name.strip()
    if not sep or not dot or not owner or not name or not value.strip():
        raise ParamError(f"'{text}' is not of the form effect.param=value", source)
    try:
        where = f"{owner}."
        declared = spec(config.of(owner), name, where)
        return Override(owner, name, parse_text(declared, value, where))
    except ParamError as err:
        raise ParamError(err.message, source) from None


def parse_overrides(texts: list[str], defaults: FrameConfig | None = None) -> list[Override]:
    """Every ``--set`` text as a typed `Override`, checked (name, type and range)."""
    config = defaults if defaults is not None else default_config()
    return [parse_override(text, config) for text in texts]
