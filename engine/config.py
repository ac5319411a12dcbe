"""One immutable frame configuration: the frame-level settings and every effect's parameters.

A `FrameConfig` starts from a pipeline's defaults and is layered one way, `with_layer`, each
layer a sequence of typed `Override` values (owner, name, value) checked against the
declarations (engine/params.py) as it is applied: the scene file's top-level settings and
``[params.<effect>]`` tables, then the command line's ``--set`` and settings, then the demo
panel's edits. Text is parsed into values before, at the edge that reads it (tools/options.py,
tools/variants.py; a scene file's TOML is typed already). Every layer returns a new
configuration; a renderer is handed one per frame, so no effect holds parameter state and
nothing can change a configuration another part is using.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from kurv.engine.errors import ParamError, quote
from kurv.engine.params import Override, param, specs, to_dict

MAX_SIZE = 16384  # pixels per side; the driver's own limits are checked before allocating
SETTINGS = "frame"  # the owner of the frame-level settings in an Override ("frame.size")
EFFECT_CHOICE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[([^\[\]]*)\])?")  # name[preset,...]


def size_param(default: tuple[int, int]) -> Any:
    """The frame-level ``size`` declaration: image width and height in pixels."""
    return param(default, 1, MAX_SIZE, unit="px", doc="Image size: width and height in pixels")


def parse_size(value: Any) -> tuple[int, int]:
    """A size given as ``"WxH"`` (the command line) or ``[w, h]``, checked; raises ParamError."""
    if isinstance(value, str):
        try:
            value = [int(p) for p in value.lower().split("x")]
        except ValueError:
            raise ParamError(f"size '{value}' is not of the form WIDTHxHEIGHT") from None
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        raise ParamError(f"size must be [width, height] in whole pixels, got {value!r}")
    w, h = value
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise ParamError(f"size {w}x{h} is out of range: each side must be 1 to {MAX_SIZE} pixels")
    return int(w), int(h)


def preset_overrides(effect: str, declared: Mapping[str, Mapping[str, Any]],
                     chosen: Iterable[str]) -> list[Override]:
    """The values of presets `chosen` of `effect`, whose `declared` presets (its ``presets``)
    map each name to the parameter values it sets: each preset's values in turn, so a later
    preset wins where two set one parameter. ParamError names an unknown preset and the
    effect's presets.

    The one expansion of a preset's name, shared by `FrameConfig.effect_choice` (a scene
    file's ``effect``, ``--effect``, `kurv.open`) and tools/variants.py (``--effects``, the
    benchmarks' lists), so ``hbao[4x4]`` means the same values and an unknown preset reads the
    same wherever it is written; each caller splits its own brackets (the variants' take
    ``param=value`` items and frame settings too).
    """
    overrides: list[Override] = []
    for preset in chosen:
        if preset not in declared:
            names = f"presets: {', '.join(declared)}" if declared else "it has no presets"
            raise ParamError(f"{quote(preset)} is not a preset of {effect} ({names})")
        overrides += Override.each(effect, declared[preset])
    return overrides


@dataclass(frozen=True)
class FrameConfig:
    """The frame-level settings plus the parameters of every effect of a pipeline.

    Attributes:
        settings: an instance of the pipeline's ``Settings`` dataclass.
        params: effect name -> that effect's (frozen) parameters.
    """

    settings: Any
    params: Mapping[str, Any]
    # effect name -> preset name -> the parameter values it sets (each effect's `presets`)
    presets: Mapping[str, Mapping[str, Mapping[str, Any]]] = field(
        default_factory=lambda: MappingProxyType({}))

    @classmethod
    def defaults(cls, pipeline: Any) -> FrameConfig:
        """Every declared default of `pipeline` (a `Pipeline`)."""
        params = {name: effect.Params() for name, effect in pipeline.effects.items()}
        presets = {name: MappingProxyType(dict(effect.presets))
                   for name, effect in pipeline.effects.items() if effect.presets}
        return cls(pipeline.Settings(), MappingProxyType(params), MappingProxyType(presets))

    def effect_choice(self, value: Any) -> list[Override]:
        """The overrides of the frame setting ``effect`` as a user gives it: an effect's name
        (``ssao``), or the name with presets in brackets (``curvature_ao[high]``,
        ``hbao[4x4]``: the effect, then each preset's values in order, so a later layer's
        ``[params]`` or ``--set`` still wins; `preset_overrides`, shared with the variants'
        lists). ParamError names an unknown preset and the effect's presets; anything else
        (another text, a value that is no text) is checked as the setting's choice (its error
        lists the effects)."""
        match = EFFECT_CHOICE.fullmatch(value.strip()) if isinstance(value, str) else None
        if match is None or match.group(2) is None or match.group(1) not in self.params:
            return [Override(SETTINGS, "effect", value)]
        name, chosen = match.group(1), [p.strip() for p in match.group(2).split(",")]
        return [Override(SETTINGS, "effect", name),
                *preset_overrides(name, self.presets.get(name, {}), chosen)]

    def of(self, owner: str) -> Any:
        """The parameters of effect `owner`; ParamError naming the known ones if unknown."""
        try:
            return self.params[owner]
        except KeyError:
            raise ParamError(f"unknown effect '{owner}' (known: {', '.join(self.params)})") \
                from None

    def with_layer(self, overrides: Iterable[Override], where: str = "",
                   source: str | None = None) -> FrameConfig:
        """These values over this configuration, in order (a later one wins), each checked
        against its declaration: frame-level settings (owner ``"frame"``) and effect
        parameters alike. The one way a configuration changes.

        Args:
            overrides: typed values (`Override`): a scene file's keys and tables, the command
                line's, the panel's edits, a variant's.
            where: prefixes effect names in messages (a scene file's ``"params."``).
            source: what a ParamError names (e.g. ``"--set"``); None keeps the error's own.
        """
        settings, params = self.settings, dict(self.params)
        try:
            for o in overrides:
                if o.owner == SETTINGS:
                    settings = o.apply(settings)
                elif o.owner in params:
                    params[o.owner] = o.apply(params[o.owner], f"{where}{o.owner}.")
                else:
                    raise ParamError(f"unknown effect '{where}{o.owner}' "
                                     f"(known: {', '.join(params)})")
        except ParamError as err:
            if source is None:
                raise
            raise ParamError(err.message, source) from None
        return FrameConfig(settings, MappingProxyType(params), self.presets)

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML/JSON values: ``{"settings": {...}, "params": {effect: {...}}}``."""
        return {"settings": to_dict(self.settings),
                "params": {name: to_dict(p) for name, p in self.params.items()
                           if specs(p)}}
