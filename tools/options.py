"""Command-line options shared by the subcommands (scene, size, effect, view, --set)."""

from __future__ import annotations

import argparse
import dataclasses
from importlib import resources
from pathlib import Path

from kurv.effects import ao_effect_names, registry
from kurv.effects.composite import VIEWS
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override, apply_overrides
from kurv.engine.render.frame import NO_EFFECT
from kurv.engine.scene.scene_file import check_effect, check_view, parse_size


def bundled_scenes() -> Path:
    """The folder of the scene files shipped with kurv."""
    return Path(str(resources.files("kurv.scenes")))


def default_scene() -> Path:
    """The bundled default scene: the Stanford dragon with curvature AO."""
    return bundled_scenes() / "default.toml"


def add_frame_options(parser: argparse.ArgumentParser) -> None:
    """--size, --effect, --view and --set, as every rendering command takes them."""
    add_size_option(parser)
    parser.add_argument("--effect", metavar="NAME",
                        help="AO effect: " + ", ".join([NO_EFFECT, *ao_effect_names()]))
    parser.add_argument("--view", metavar="NAME", help="buffer shown: " + ", ".join(VIEWS))
    add_set_option(parser)


def add_size_option(parser: argparse.ArgumentParser) -> None:
    """--size WxH."""
    parser.add_argument("--size", metavar="WxH",
                        help="image size in pixels, e.g. 1280x960 (overrides the scene file)")


def add_set_option(parser: argparse.ArgumentParser) -> None:
    """--set EFFECT.PARAM=VALUE (repeatable)."""
    parser.add_argument(
        "--set", dest="overrides", metavar="EFFECT.PARAM=VALUE", action="append", default=[],
        help="set a parameter, e.g. --set curvature_ao.radius=0.3 (repeatable); effects with "
        "parameters: " + ", ".join(n for n, c in registry().items() if _has_params(c)))


def _has_params(cls) -> bool:
    return bool(dataclasses.fields(cls.Params))


def parse_frame_options(args: argparse.Namespace):
    """Check --size, --effect, --view and --set before anything renders.

    Returns:
        (size or None, effect or None, view or None, list of Override)
    """
    size = parse_size_option(args.size)
    try:
        effect = check_effect(args.effect) if args.effect else None
    except ParamError as err:
        raise KurvError(err.message, "--effect") from None
    try:
        view = check_view(args.view) if args.view else None
    except ParamError as err:
        raise KurvError(err.message, "--view") from None
    return size, effect, view, parse_overrides(args.overrides)


def parse_size_option(text: str | None) -> tuple[int, int] | None:
    """Check --size WxH; None when it is not given."""
    try:
        return parse_size(text) if text else None
    except ParamError as err:
        raise KurvError(err.message, "--size") from None


def parse_overrides(texts: list[str]) -> list[Override]:
    """Check every --set against the effect's declared parameters (name, type and range)."""
    overrides = [Override.parse(text) for text in texts]
    apply_overrides({name: cls.Params() for name, cls in registry().items()}, overrides)
    return overrides
