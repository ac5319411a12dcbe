"""Command-line options shared by the subcommands: the scene, ``--size``, ``--effect``,
``--view`` and ``--set``, read and checked through the same declarations as scene files.

``--size``, ``--effect`` and ``--view`` are the frame-level settings (effects/frame.py
`FrameSettings`); ``--set owner.param=value`` sets any effect's parameter. Both are checked
before anything renders, against a default `FrameConfig`, so a typo fails at once with one line
naming the option.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from kurv.effects import pipeline
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override, spec, specs
from kurv.engine.render.config import FrameConfig

# setting -> the option that gives it on the command line
SETTING_OPTIONS = {"size": "--size", "effect": "--effect", "view": "--view"}


def bundled_scenes() -> Path:
    """The folder of the scene files shipped with kurv."""
    return Path(str(resources.files("kurv.scenes")))


def default_scene() -> Path:
    """The bundled default scene: the Stanford dragon with curvature AO."""
    return bundled_scenes() / "default.toml"


@dataclass(frozen=True)
class FrameOptions:
    """What the command line says about the frame: settings given and ``--set`` overrides."""

    settings: dict[str, Any] = field(default_factory=dict)
    overrides: tuple[Override, ...] = ()


def _setting_help(name: str) -> str:
    s = spec(pipeline().Settings, name)
    if s.choices:
        return f"{s.doc}: {', '.join(s.choices)} (overrides the scene file)"
    return f"{s.doc} (overrides the scene file)"


def add_frame_options(parser: argparse.ArgumentParser) -> None:
    """--size, --effect, --view and --set, as every rendering command takes them."""
    add_size_option(parser)
    parser.add_argument("--effect", metavar="NAME", help=_setting_help("effect"))
    parser.add_argument("--view", metavar="NAME", help=_setting_help("view"))
    add_set_option(parser)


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
    """Check the frame options present on `args` (--size, --effect, --view, --set)."""
    settings: dict[str, Any] = {}
    defaults = FrameConfig.defaults(pipeline())
    for name, option in SETTING_OPTIONS.items():
        value = getattr(args, name, None)
        if value is None:
            continue
        try:
            config = defaults.with_settings({name: value})
        except ParamError as err:  # "effect: 'x' is not one of ..." -> "--effect: 'x' is ..."
            raise KurvError(err.message.removeprefix(f"{name}: "), option) from None
        settings[name] = getattr(config.settings, name)
    overrides = parse_overrides(getattr(args, "overrides", []))
    return FrameOptions(settings, tuple(overrides))


def parse_overrides(texts: list[str]) -> list[Override]:
    """Check every --set against the effect's declared parameters (name, type and range)."""
    overrides = [Override.parse(text) for text in texts]
    FrameConfig.defaults(pipeline()).with_overrides(overrides)
    return overrides


def parse_size_option(text: str | None) -> tuple[int, int] | None:
    """Check --size WxH; None when it is not given."""
    if text is None:
        return None
    options = parse_frame_options(argparse.Namespace(size=text))
    return options.settings["size"]
