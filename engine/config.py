"""One immutable frame configuration: the frame-level settings and every effect's parameters.

A `FrameConfig` starts from a pipeline's defaults and is layered, each layer checked against
the declarations (engine/params.py) as it is applied: the scene file's top-level settings and
``[params.<effect>]`` tables, then ``--set`` overrides and command-line settings, then the demo
panel's edits. Every layer returns a new configuration; a renderer is handed one per frame, so
no effect holds parameter state and nothing can change a configuration another part is using.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from kurv.engine.errors import ParamError
from kurv.engine.params import Override, coerce, param, spec, specs, to_dict

MAX_SIZE = 16384  # pixels per side; the driver's own limits are checked before allocating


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


@dataclass(frozen=True)
class FrameConfig:
    """The frame-level settings plus the parameters of every effect of a pipeline.

    Attributes:
        settings: an instance of the pipeline's ``Settings`` dataclass.
        params: effect name -> that effect's (frozen) parameters.
    """

    settings: Any
    params: Mapping[str, Any]

    @classmethod
    def defaults(cls, pipeline: Any) -> FrameConfig:
        """Every declared default of `pipeline` (a `Pipeline`)."""
        params = {name: effect.Params() for name, effect in pipeline.effects.items()}
        return cls(pipeline.Settings(), MappingProxyType(params))

    def of(self, owner: str) -> Any:
        """The parameters of effect `owner`; ParamError naming the known ones if unknown."""
        try:
            return self.params[owner]
        except KeyError:
            raise ParamError(f"unknown effect '{owner}' (known: {', '.join(self.params)})") \
                from None

    def with_settings(self, values: Mapping[str, Any], where: str = "") -> FrameConfig:
        """These frame-level settings changed (each checked; `where` prefixes messages)."""
        if not values:
            return self
        # A size may come as the command line writes it ("1280x960").
        given = {k: parse_size(v) if k == "size" and isinstance(v, str) else v
                 for k, v in values.items()}
        checked = {k: coerce(spec(self.settings, k, where), v, where) for k, v in given.items()}
        return dataclasses.replace(self, settings=dataclasses.replace(self.settings, **checked))

    def with_params(self, owner: str, values: Mapping[str, Any], where: str = "") -> FrameConfig:
        """Effect `owner`'s parameters changed (each checked against its declaration)."""
        current = self.of(owner)
        if not values:
            return self
        prefix = where or f"{owner}."
        checked = {k: coerce(spec(current, k, prefix), v, prefix) for k, v in values.items()}
        return self._with(owner, dataclasses.replace(current, **checked))

    def with_tables(self, tables: Mapping[str, Any], where: str = "params.") -> FrameConfig:
        """A scene file's ``[params.<effect>]`` tables applied (unknown names are errors)."""
        config = self
        for owner, table in tables.items():
            if owner not in self.params:
                raise ParamError(f"unknown effect '{where}{owner}' "
                                 f"(known: {', '.join(self.params)})")
            if not isinstance(table, Mapping):
                raise ParamError(f"'{where}{owner}' must be a table")
            config = config.with_params(owner, table, f"{where}{owner}.")
        return config

    def with_overrides(self, overrides: Iterable[Override]) -> FrameConfig:
        """``--set owner.param=value`` overrides applied in order (text parsed and checked)."""
        config = self
        for o in overrides:
            if o.owner not in config.params:
                raise ParamError(f"unknown effect '{o.owner}' (known: "
                                 f"{', '.join(config.params)})", "--set")
            config = config._with(o.owner, o.apply(config.params[o.owner]))
        return config

    def _with(self, owner: str, params: Any) -> FrameConfig:
        return dataclasses.replace(self, params=MappingProxyType({**self.params, owner: params}))

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML/JSON values: ``{"settings": {...}, "params": {effect: {...}}}``."""
        return {"settings": to_dict(self.settings),
                "params": {name: to_dict(p) for name, p in self.params.items()
                           if specs(p)}}
