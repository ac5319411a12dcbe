"""kurv: real-time ambient occlusion side by side, in one render graph.

The repository root is this package: ``kurv.engine`` (GL core, render graph, scenes, profiling,
the ray-traced reference), ``kurv.effects`` (the G-buffer, the AO effects, blur, composite and
the frame recipe), ``kurv.tools`` (the ``kurv`` command and the Python API), with
``kurv.shaders`` and ``kurv.scenes`` as package data.

The Python API (kurv.tools.api) is re-exported here, loaded on first use (PEP 562), so that
``import kurv`` itself imports nothing else:

    import kurv
    with kurv.open("scenes/bunny.toml", effect="ssao") as scene:
        ao = scene.render("ao")
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.2.0"

# name -> the module it comes from
_API = {"open": "kurv.tools.api", "Session": "kurv.tools.api", "Image": "kurv.tools.api",
        "Shot": "kurv.tools.api", "Frames": "kurv.tools.api",
        "KurvError": "kurv.engine.errors"}
__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'kurv' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(__all__)
