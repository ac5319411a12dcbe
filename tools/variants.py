"""Effect variants on the command line: ``ssao``, ``curvature_ao[mode=paper]``, ``hbao[4x4]``.

A variant is an AO effect (or ``none``) plus parameter values, written ``NAME[param=value,...]``;
a bare word inside the brackets names one of the effect's presets (``hbao[4x4]``, expanded by
engine/config.py `preset_overrides`, as ``--effect`` and a scene file's are). A name that
is not the effect's parameter but a frame setting of the AO (`VARIANT_SETTINGS`:
``ssao[ao_resolution=half]``) sets that for the variant's frames. The values are checked
against the declarations when the list is parsed, before anything renders, and the variant's
name (as written, without spaces) labels its results.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from kurv.effects import NO_AO as NO_EFFECT
from kurv.effects.base import AOEffect
from kurv.engine.config import SETTINGS, FrameConfig, preset_overrides
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override, parse_text, spec, specs

_ITEM = re.compile(r"([A-Za-z_]\w*)(?:\[(.*)\])?")
# Frame settings a variant may set for its own frames (effects/frame_settings.py FrameSettings).
VARIANT_SETTINGS = ("ao_resolution",)

# The paper's comparison: curvature AO (the default, its two-scale `multi` preset and the paper's
# own estimator and model, `paper`) against SSAO-16 and HBAO at 8x4 and 4x4 (16 taps, as many
# as SSAO-16), and today's baseline, GTAO at its default preset (XeGTAO's high, 3x3).
# `kurv profile` also times curvature AO's other pipelines.
COMPARE_EFFECTS = ("curvature_ao", "curvature_ao[multi]", "curvature_ao[paper]", "ssao", "hbao",
                   "hbao[directions=4,steps=4]", "gtao")
PROFILE_EFFECTS = ("curvature_ao", "curvature_ao[multi]", "curvature_ao[paper]",
                   "curvature_ao[pipeline=two_pass]", "curvature_ao[pipeline=gbuffer]", "ssao",
                   "hbao", "hbao[directions=4,steps=4]", "gtao")


@dataclass(frozen=True)
class Variant:
    """One entry of an effect list.

    Attributes:
        name: the label, e.g. ``hbao[directions=4,steps=4]``.
        effect: the registry name of the AO effect, or "none".
        overrides: the variant's parameter values, typed (`Override`), checked when parsed.
    """

    name: str
    effect: str
    overrides: tuple[Override, ...] = ()
    settings: tuple[tuple[str, Any], ...] = ()  # frame settings (VARIANT_SETTINGS) and values

    def sets(self, param: str) -> bool:
        """Whether the variant gives a value for `param`."""
        return any(o.name == param for o in self.overrides)

    def config(self, base: FrameConfig, overrides: Sequence[Override]) -> FrameConfig:
        """The configuration this variant renders with, as a value: `base` with `overrides`
        (what it runs with, its own values among them: tools/comparison.py `_overrides`,
        tools/profile_run.py `overrides_for`), its effect and its frame settings on top."""
        return base.with_layer([*overrides, Override(SETTINGS, "effect", self.effect),
                                *Override.each(SETTINGS, dict(self.settings))])


def blur_default(variant: Variant, overrides: Sequence[Override]) -> list[Override]:
    """The paper's setup for a variant compared or profiled: its blur off, unless the variant
    or `overrides` (``--set``) set it. (SSAO and HBAO blur by default when rendered, as they are
    used; their comparisons are of the raw estimators unless asked.)"""
    if variant.sets("blur") or any(o.owner == variant.effect and o.name == "blur"
                                   for o in overrides):
        return []
    return [Override(variant.effect, "blur", False)]


def parse_variants(text: str, effects: dict[str, Any], option: str = "--effects") -> list[Variant]:
    """Parse a comma-separated list of variants.

    Args:
        text: e.g. ``curvature_ao,curvature_ao[mode=paper],hbao[directions=4,steps=4]``.
        effects: the registry (name -> effect class).
        option: the option named in error messages.

    Raises:
        KurvError: naming the entry that is malformed, unknown or out of range.
    """
    variants: list[Variant] = []
    for item in _split(text.replace(" ", ""), option):
        variant = _parse_item(item, effects, option)
        if any(v.name == variant.name for v in variants):
            raise KurvError(f"'{variant.name}' is listed twice", option)
        variants.append(variant)
    if not variants:
        raise KurvError("no effects given", option)
    return variants


def variants_or_defaults(text: str | None, defaults: tuple[str, ...],
                         option: str = "--effects") -> list[Variant]:
    """The variants `text` lists or, when it is None, `defaults` followed by every other
    registered AO effect at its defaults (so a new effect is profiled and compared with no edit
    here); a default that does not parse is an error like any other list's."""
    from kurv.effects import registry

    effects = registry()
    if text is None:
        listed = {item.partition("[")[0] for item in defaults}
        others = [name for name, cls in effects.items() if issubclass(cls, AOEffect)
                  and name != NO_EFFECT and name not in listed]
        text = ",".join([*defaults, *others])
    return parse_variants(text, effects, option)


def _split(text: str, option: str) -> list[str]:
    """Split at the commas outside brackets."""
    items, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += {"[": 1, "]": -1}.get(ch, 0)
        if depth < 0 or depth > 1:
            raise KurvError(f"unbalanced brackets in '{text}'", option)
        if ch == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    if depth:
        raise KurvError(f"unbalanced brackets in '{text}'", option)
    items.append(text[start:])
    return [item for item in items if item]


def _parse_item(item: str, effects: dict[str, Any], option: str) -> Variant:
    match = _ITEM.fullmatch(item)
    if match is None:
        raise KurvError(f"'{item}' is not NAME or NAME[param=value,...]", option)
    name, inside = match.group(1), match.group(2)
    ao_names = [n for n, cls in effects.items() if issubclass(cls, AOEffect)]
    if name == NO_EFFECT:
        if inside is not None:
            raise KurvError(f"'{NO_EFFECT}' takes no parameters", option)
        return Variant(item, NO_EFFECT)
    if name not in ao_names:
        known = ", ".join(ao_names)
        raise KurvError(f"unknown AO effect '{name}' (known: {known})", option)
    cls = effects[name]
    overrides: list[Override] = []
    settings: list[tuple[str, Any]] = []
    try:
        for part in (inside or "").split(","):
            if not part:
                continue
            key, sep, value = part.partition("=")
            if sep and key in VARIANT_SETTINGS:
                settings.append((key, _setting(key, value, item, option)))
            elif sep:  # text, parsed here once by its declaration (name, type and range)
                where = f"{name}."
                overrides.append(Override(name, key, parse_text(spec(cls.Params, key, where),
                                                                value, where)))
            elif part not in cls.presets and part in {p.name for p in specs(cls.Params)}:
                raise ParamError(f"'{part}' is a parameter of {name}, not a preset: give it a "
                                 f"value ({part}=...)")
            else:  # a preset: typed values (the one expansion, as `--effect`'s), checked below
                overrides += preset_overrides(name, cls.presets, [part])
        params = cls.Params()
        for o in overrides:
            params = o.apply(params, f"{name}.")
    except ParamError as err:
        raise KurvError(f"{item}: {err.message}", option) from None
    return Variant(item, name, tuple(overrides), tuple(settings))


def _setting(key: str, text: str, item: str, option: str) -> Any:
    """A frame setting's value in a variant, parsed and checked by its declaration."""
    from kurv.effects import default_config

    defaults = default_config()
    try:
        value = parse_text(spec(defaults.settings, key), text)
        return getattr(defaults.with_layer([Override(SETTINGS, key, value)]).settings, key)
    except ParamError as err:
        raise KurvError(f"{item}: {err.message}", option) from None

