"""`kurv params`: list every effect's declared parameters (default, range, unit, doc).

A parameter that applies only under some values of its set (engine/params.py `when`) says so,
with ``(not with the defaults)`` when the defaults leave it without effect; one that never
applies (``none``'s inherited radius and blur) is not listed. An effect's presets follow its
parameters, one row each (``curvature_ao[high]``, the values it sets), as `--effects` and
`kurv compare` spell them."""

from __future__ import annotations

import argparse

from kurv.effects import pipeline, registry
from kurv.engine.errors import KurvError
from kurv.engine.params import specs


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv params`."""
    p.description = (
        "List the frame settings (a scene file's top-level keys, --size, --effect, --view) and "
        "the declared parameters of every effect, or of the effects named: the keys of "
        "[params.<effect>] in scene files and of --set effect.param=value."
    )
    p.add_argument("effects", nargs="*", metavar="EFFECT", help="only these effects")


def run(args: argparse.Namespace) -> int:
    """Print one table row per parameter: the frame settings first, then each effect's."""
    from rich.console import Console
    from rich.table import Table

    from kurv.tools.printing import markup

    effects = registry()
    unknown = [e for e in args.effects if e not in effects]
    if unknown:
        raise KurvError(f"unknown effect '{unknown[0]}' (known: {', '.join(effects)})")
    table = Table(box=None)
    table.add_column("parameter", no_wrap=True)
    table.add_column("default", no_wrap=True)
    table.add_column("allowed")
    table.add_column("what it does")
    owners = [("frame", pipeline().Settings), *((n, c.Params) for n, c in effects.items())]
    for name, params in owners:
        if args.effects and name not in args.effects:
            continue
        defaults = params()
        for s in specs(params):
            if s.applies is not None and s.applies.never:
                continue
            note = f" (shader variant {s.define})" if s.define else ""
            if s.applies is not None:
                note += f"; applies only when {s.applies.describe()}" + (
                    "" if s.applies_to(defaults) else " (not with the defaults)")
            default = "unset" if s.optional else repr(s.default)
            table.add_row(*(markup(t) for t in (f"{name}.{s.name}", default,
                                                 s.describe_range(), s.doc + note)))
        for preset, values in getattr(effects.get(name), "presets", {}).items():
            sets = ", ".join(f"{k} = {v!r}" for k, v in values.items())
            table.add_row(*(markup(t) for t in (f"{name}[{preset}]", "preset", "",
                                                 f"sets {sets}")))
    Console(width=max(Console().width, 140)).print(table)
    return 0
