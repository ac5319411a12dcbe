"""Declared shader defines, checked against the shaders: every parameter declared with
``define=`` is read by a shader its effect compiles, and no program is built with that define
given a second time (which would silently win over the declaration)."""

from __future__ import annotations

import re
from typing import Any

import pytest
from paths import SCENES

import kurv
from kurv.effects import ao_effect_names, registry
from kurv.engine.params import shader_defines, specs
from kurv.engine.render.effect import Effect


def _declared(cls: type[Effect]) -> dict[str, Any]:
    """define name -> its ParamSpec, for one effect class."""
    return {s.define: s for s in specs(cls.Params) if s.define}


def _changes(cls: type[Effect]) -> list[dict[str, Any]]:
    """Parameter sets that select each value of each define-parameter (one change each)."""
    out: list[dict[str, Any]] = [{}]
    for s in _declared(cls).values():
        if s.kind is bool:
            out.append({s.name: not s.default})
        elif s.choices:
            out += [{s.name: c} for c in s.choices if c != s.default]
    if cls.name == "curvature_ao":  # each scale and pipeline compiles other programs
        out += [{"scale": "pixel", "pipeline": p} for p in ("fused", "two_pass", "gbuffer")]
        scales = next(s.choices for s in specs(cls.Params) if s.name == "scale")
        out += [{"scale": scale, **change} for scale in scales for change in list(out)]
    return out


def _reads(source: str, define: str) -> bool:
    """Whether `define` occurs in `source` anywhere but its own ``#define`` line."""
    code = [line for line in source.splitlines()
            if not re.match(rf"\s*#define\s+{define}\b", line)]
    return re.search(rf"\b{define}\b", "\n".join(code)) is not None


def test_every_declared_define_is_read_and_never_shadowed(gl, monkeypatch):
    compiled: dict[str, list[str]] = {}  # effect -> sources of the programs it made
    original = Effect.program

    def recording(self, fragment, params=None, *, vertex="fullscreen.vert", **defines):
        program = original(self, fragment, params, vertex=vertex, **defines)  # refuses shadows
        declared = shader_defines(params) if params is not None else {}
        all_defines = {**declared, **{k: str(v) for k, v in defines.items()}}
        compiled.setdefault(self.name, []).append(
            self.rc.shaders.source(vertex, all_defines) + self.rc.shaders.source(fragment,
                                                                              all_defines))
        return program

    monkeypatch.setattr(Effect, "program", recording)
    effects = registry()
    ao_effects = ao_effect_names()
    for name, cls in effects.items():
        # An AO effect runs itself; the others run inside SSAO's frame (which blurs and
        # accumulates), with the curvature view (the curvature pass is declared).
        ao = name if name in ao_effects else "ssao"
        for change in _changes(cls):
            params = {name: change} if change else {}
            if ao != name:  # SSAO accumulating: the temporal pass is declared too
                params[ao] = {"accumulate": True}
            with kurv.open(SCENES / "box_corner.toml", ctx=gl, size=(64, 48), effect=ao,
                           params=params or None, view="curvature",
                           report=lambda line: None) as session:
                session.shot("ao")
    assert compiled, "no program was compiled"
    for name, cls in effects.items():
        for define, s in _declared(cls).items():
            sources = compiled.get(name, [])
            assert any(_reads(src, define) for src in sources), \
                f"{name}.{s.name} declares define {define}, which no shader of {name} reads"


def test_a_shadowed_define_is_refused(gl):
    from dataclasses import dataclass

    from kurv.engine.params import param
    from kurv.engine.render.context import RenderContext

    @dataclass(frozen=True)
    class P:
        a: int = param(1, 0, 4, define="A")

    class E(Effect[P]):
        name = "shadow_test"

    rc = RenderContext(gl)
    try:
        with pytest.raises(ValueError, match="A"):
            E(rc).program("blur.frag", P(), A=2)
    finally:
        rc.release()
