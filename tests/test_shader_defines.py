"""Shader defines, checked against the shaders: every parameter declared with ``define=`` is
read by a shader its effect compiles, every define an effect gives `Effect.program` itself is
read by the program it builds, no two parameters of an effect declare one define, and no
program is built with a declared define given a second time (which would silently win over the
declaration). A define counts as read where a line of the program's sources names it, other
than its own ``#define`` and a ``#ifndef`` that only gives it a default."""

from __future__ import annotations

import io
import re
from collections import Counter
from typing import Any

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from paths import SCENES
from PIL import Image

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
    """Whether `define` occurs in `source` anywhere but its own ``#define`` lines and a
    ``#ifndef`` guarding its default."""
    source = re.sub(rf"#ifndef\s+{define}\s*\n\s*#define\s+{define}\b", "", source)
    code = [line for line in source.splitlines()
            if not re.match(rf"\s*#define\s+{define}\b", line)]
    return re.search(rf"\b{define}\b", "\n".join(code)) is not None


def _png(pixels: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(np.asarray(pixels, np.uint8)).save(out, format="PNG")
    return out.getvalue()


def _material_scene(folder) -> Any:
    """A scene file over a glTF whose materials select the G-buffer's variants and add the
    transparent pass: a textured quad with a mirrored-repeat sampler, an alpha MASK, a normal
    map and an emissive map (BASE_TEXTURE, MIRRORED_REPEAT, ALPHA_MASK, NORMAL_MAP, the
    surface target), a quad whose vertex colours differ (VERTEX_COLOR), one alpha BLEND."""
    b = GltfBuilder()
    b.add("images", {"bufferView": b.view(_png(np.full((2, 2, 4), 200))), "mimeType": "image/png"})
    b.add("samplers", {"wrapS": 33648, "wrapT": 33648})
    b.add("textures", {"source": 0, "sampler": 0})
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = np.array([[0, 2], [2, 2], [2, 0], [0, 0]], np.float32)
    tris = np.array([[0], [1], [2], [0], [2], [3]], np.uint32)
    materials = (
        ({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "alphaMode": "MASK",
          "normalTexture": {"index": 0}, "emissiveTexture": {"index": 0},
          "emissiveFactor": [1, 1, 1]}, {"TEXCOORD_0": b.accessor(uv)}),
        ({}, {"COLOR_0": b.accessor(np.eye(4, dtype=np.float32))}),
        ({"alphaMode": "BLEND", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 0.5]}},
         {}),
    )
    nodes = []
    for k, (material, attributes) in enumerate(materials):
        positions = quad * 0.5 + np.array([k - 1.0, 0, 0.1 * k], np.float32)
        prim = {"attributes": {"POSITION": b.accessor(positions), **attributes},
                "indices": b.accessor(tris, "u4"), "material": b.add("materials", material)}
        nodes.append(b.node(mesh=b.add("meshes", {"primitives": [prim]})))
    b.scene(*nodes)
    b.write_gltf(folder / "materials.gltf")
    path = folder / "materials.toml"
    path.write_text('model = "materials.gltf"\n[camera]\neye = [0, 0, 3]\ntarget = [0, 0, 0]\n')
    return path


def test_no_two_parameters_declare_one_define():
    for name, cls in registry().items():
        twice = [d for d, n in Counter(s.define for s in specs(cls.Params) if s.define).items()
                 if n > 1]
        assert not twice, f"{name} declares {twice} on more than one parameter"


def test_every_declared_define_is_read_and_never_shadowed(gl, monkeypatch, tmp_path):
    compiled: dict[str, list[str]] = {}  # effect -> sources of the programs it made
    unread: set[str] = set()  # defines given to Effect.program that its program does not read
    given: dict[str, set[str]] = {}  # effect -> the defines it gave Effect.program
    original = Effect.program

    def recording(self, fragment, params=None, *, vertex="fullscreen.vert", **defines):
        program = original(self, fragment, params, vertex=vertex, **defines)  # refuses shadows
        declared = shader_defines(params) if params is not None else {}
        all_defines = {**declared, **{k: str(v) for k, v in defines.items()}}
        source = (self.rc.shaders.source(vertex, all_defines)
                  + self.rc.shaders.source(fragment, all_defines))
        compiled.setdefault(self.name, []).append(source)
        given.setdefault(self.name, set()).update(defines)
        unread.update(f"{self.name}: {vertex} + {fragment} is built with {define}, which it "
                      "does not read" for define in defines if not _reads(source, define))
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
    # with each AO effect: the G-buffer's material variants and the transparent pass; the AO at
    # half resolution (which a G-buffer extra such as the surface target turns off)
    for ao in ao_effects:
        with kurv.open(_material_scene(tmp_path), ctx=gl, size=(64, 48), effect=ao,
                       report=lambda line: None) as session:
            for view in ("composite", "emissive"):
                session.set(view=view)
                session.shot("ao")
        with kurv.open(SCENES / "box_corner.toml", ctx=gl, size=(64, 48), effect=ao,
                       ao_resolution="half", report=lambda line: None) as session:
            session.shot("ao")
    missing = set(effects) - set(compiled) - {"none"}  # "none" clears its target, no program
    assert not missing, f"no program of {sorted(missing)} was compiled"
    assert not unread, "\n".join(sorted(unread))
    variants = {"BASE_TEXTURE", "VERTEX_COLOR", "NORMAL_MAP", "ALPHA_MASK", "MIRRORED_REPEAT",
                "WRITE_SURFACE", "WRITE_CURVATURE"}
    assert variants <= given["gbuffer"], f"not compiled: {variants - given['gbuffer']}"
    assert "ALL_OUTPUTS" in given["transparent"]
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
