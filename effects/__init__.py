"""The effect registry: every `Effect` subclass in the modules of this package.

Adding an effect means adding one module here (plus its shaders); `registry()` imports every
module of the package and collects the classes, so scene files, ``--set``, ``--effect``, the
profiler and the demo's panel see it without any other edit.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from functools import cache

from kurv.effects.base import Effect


@cache
def registry() -> dict[str, type[Effect]]:
    """All effects by name, in a stable order (AO effects in module order, then the rest)."""
    found: dict[str, type[Effect]] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name == "base":
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, Effect) and cls.__module__ == module.__name__ and cls.name:
                if cls.name in found:
                    raise RuntimeError(f"two effects are named '{cls.name}'")
                found[cls.name] = cls
    return dict(sorted(found.items(), key=lambda kv: (not kv[1].is_ao, kv[0])))


def ao_effect_names() -> list[str]:
    """Names of the selectable AO effects."""
    return [name for name, cls in registry().items() if cls.is_ao]


def provider_of(resource: str) -> str | None:
    """The effect that makes `resource` on demand, if any."""
    for name, cls in registry().items():
        if resource in cls.provides:
            return name
    return None
