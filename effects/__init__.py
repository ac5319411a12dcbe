"""kurv's effects, their registry and the pipeline that ties them to the engine.

Adding an effect means adding one module here (plus its shaders); `registry()` imports every
module of the package and collects the `Effect` subclasses, so scene files, ``--set``,
``--effect``, the profiler, the comparisons and the demo's panel see it without any other edit.
An `AOEffect` (effects/base.py) is selectable as the frame's ``effect``. `pipeline()` is what the
engine's renderers are handed: these effects, the frame settings and the frame recipe
(effects/recipe.py).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Mapping
from functools import cache

from kurv.effects.base import AOEffect
from kurv.engine.config import FrameConfig
from kurv.engine.render.effect import Effect
from kurv.engine.render.pipeline import Pipeline

NO_AO = "none"  # the AO effect that writes A = 0 (effects/none.py)


@cache
def registry() -> dict[str, type[Effect]]:
    """All effects by name, in a stable order: "none", the other AO effects by name, the rest."""
    found: dict[str, type[Effect]] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, Effect) and cls.__module__ == module.__name__ and cls.name:
                if cls.name in found:
                    raise RuntimeError(f"two effects are named '{cls.name}'")
                found[cls.name] = cls

    def order(item: tuple[str, type[Effect]]) -> tuple[bool, bool, str]:
        name, cls = item
        return (not issubclass(cls, AOEffect), name != NO_AO, name)

    return dict(sorted(found.items(), key=order))


def ao_effect_names() -> list[str]:
    """Names of the selectable AO effects, "none" first."""
    return [name for name, cls in registry().items() if issubclass(cls, AOEffect)]


def pipeline() -> Pipeline:
    """kurv's pipeline: every registered effect, their frame settings and `declare_frame`
    (made on each call, from the registry as it is: cheap, and a test may register one more)."""
    return make_pipeline(registry())


def default_config() -> FrameConfig:
    """Every declared default of kurv's pipeline: the configuration scene files start from."""
    return FrameConfig.defaults(pipeline())


def make_pipeline(effects: Mapping[str, type[Effect]]) -> Pipeline:
    """A pipeline of kurv's frame over these effects (e.g. the registry plus one of a test's)."""
    from kurv.effects.frame_settings import frame_settings
    from kurv.effects.recipe import EXPORTS, declare_frame

    ao = tuple(name for name, cls in effects.items() if issubclass(cls, AOEffect))
    return Pipeline(effects=dict(effects), Settings=frame_settings(ao), declare=declare_frame,
                    exports=EXPORTS)
