"""What a renderer renders: a `Pipeline` is handed in, the engine names no effect.

A pipeline bundles the effects a renderer instantiates (by name), the frame-level settings they
share (a parameters dataclass, see engine/params.py, which must declare ``size``), the recipe
that declares one frame's passes, and the buffer names that recipe can hand back for reading.
kurv's own pipeline is `kurv.effects.pipeline()`; tests and other programs can make others.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from kurv.engine.render.effect import Effect
    from kurv.engine.render.frame_declaration import Frame


@dataclass(frozen=True)
class Pipeline:
    """The effects, settings and recipe of one kind of frame.

    Attributes:
        effects: every effect class a renderer makes one instance of, by its name.
        Settings: the frame-level settings dataclass (declared with `param()`; has ``size``).
        declare: the recipe: adds one frame's passes to ``frame.graph`` and returns the
            resource name of every buffer it made, by export name (``depth``, ``ao``, ...).
        exports: the export names `declare` can return (what ``--aov`` accepts).
    """

    effects: Mapping[str, type[Effect]]
    Settings: type
    declare: Callable[[Frame], Mapping[str, str]]
    exports: tuple[str, ...]
