"""Benchmark: where the frame without AO spends its time, pass by pass and line by line.

Renders one frame of a scene (default: the dragon at 1280x960), keeps its G-buffer, then times
variants of the composite's fragment shader and of the G-buffer pass in isolation, each draw
between two ``ctx.finish()`` calls (wall clock), the variants interleaved round by round so that
a shared machine's drift falls on all of them alike. Each variant strips or changes one thing
(a texture fetch, a ``pow``, a target, the fragment stage), so the differences say what costs.

Run: ``python -m benchmarks.frame_dissection [--size 1280x960] [--rounds 15] [SCENE.toml]``.
Reports medians in ms and the load average before and after (docs/performance.md, "The frame
without AO, dissected").
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import moderngl
import numpy as np
from rich.console import Console
from rich.table import Table

from kurv.effects import default_config, pipeline
from kurv.engine.config import parse_size
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.render.shaders import GLSL_VERSION
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import default_scene

# Composite variants: the body of main() after `px` is known, writing out_color. Inputs are the
# frame's own G-buffer (depth R32F, normal RGBA32F, albedo RGBA8, ao R16F).
_HEADER = """
in vec2 v_uv;
out vec4 out_color;
uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2D u_albedo;
uniform sampler2D u_ao;
uniform sampler2D u_lit;
uniform vec3 u_light_dir;
// sRGB encoding as a degree-6 polynomial in x^(1/4) (two square roots; within 0.003 of an
// 8-bit step of the exact curve).
vec3 srgb_poly(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    vec3 t = sqrt(sqrt(c));
    vec3 p = ((((((0.05033062 * t - 0.24899302) * t + 0.54850274) * t - 0.76551247) * t
               + 1.32795596) * t + 0.14799923) * t - 0.06028223);
    return mix(c * 12.92, p, step(0.0031308, c));
}
vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}
"""
_LIT = """
    vec3 albedo = texelFetch(u_albedo, px, 0).rgb;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    float A = 1.0 - pow(1.0 - texelFetch(u_ao, px, 0).r, 2.2);
    vec3 c = albedo * (0.5 * (1.0 - A) + 0.5 * (1.0 - A) * max(dot(n, u_light_dir), 0.0));
"""
_LIT_LINEAR_AO = _LIT.replace("pow(1.0 - texelFetch(u_ao, px, 0).r, 2.2)",
                              "(1.0 - texelFetch(u_ao, px, 0).r)")
COMPOSITES: dict[str, str] = {
    "1 fetch (RGBA32F), no maths": "out_color = texelFetch(u_normal, px, 0);",
    "1 fetch (R32F), no maths": "out_color = vec4(texelFetch(u_depth, px, 0).r);",
    "4 fetches, summed": "out_color = texelFetch(u_normal, px, 0) + texelFetch(u_albedo, px, 0)"
                         " + vec4(texelFetch(u_depth, px, 0).r + texelFetch(u_ao, px, 0).r);",
    "composite as today": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        vec3 sky = mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
        out_color = vec4(srgb_encode(sky), 1.0);
        return;
    }""" + _LIT + "out_color = vec4(srgb_encode(c), 1.0);",
    "  without the sRGB pow": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        out_color = vec4(mix(vec3(0.035), vec3(0.16), v_uv.y), 1.0);
        return;
    }""" + _LIT + "out_color = vec4(clamp(c, 0.0, 1.0), 1.0);",
    "  without the AO pow": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        vec3 sky = mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
        out_color = vec4(srgb_encode(sky), 1.0);
        return;
    }""" + _LIT_LINEAR_AO + "out_color = vec4(srgb_encode(c), 1.0);",
    "  without either pow": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        out_color = vec4(mix(vec3(0.035), vec3(0.16), v_uv.y), 1.0);
        return;
    }""" + _LIT_LINEAR_AO + "out_color = vec4(clamp(c, 0.0, 1.0), 1.0);",
    "  sRGB by exp2/log2 on 1 channel": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        out_color = vec4(vec3(exp2(log2(0.1 + 0.1 * v_uv.y) / 2.4)), 1.0);
        return;
    }""" + _LIT + "out_color = vec4(vec3(exp2(log2(max(c.g, 1e-6)) / 2.4)), 1.0);",
    "  sRGB as a polynomial in sqrt(sqrt(c))": """
    float d = texelFetch(u_depth, px, 0).r;
    if (d <= 0.0) {
        vec3 sky = mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
        out_color = vec4(srgb_poly(sky), 1.0);
        return;
    }""" + _LIT + "out_color = vec4(srgb_poly(c), 1.0);",
    "lean: RGBA16F (albedo, n.l) + ao, polynomial sRGB": """
    vec4 lit = texelFetch(u_lit, px, 0);
    vec3 sky = mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
    float A = 1.0 - pow(1.0 - texelFetch(u_ao, px, 0).r, 2.2);
    vec3 c = lit.rgb * (0.5 * (1.0 - A) + 0.5 * (1.0 - A) * lit.a);
    out_color = vec4(srgb_poly(lit.a < 0.0 ? sky : c), 1.0);""",
    "  the same with a branch for the sky": """
    vec4 lit = texelFetch(u_lit, px, 0);
    if (lit.a < 0.0) {
        vec3 sky = mix(vec3(0.035, 0.038, 0.045), vec3(0.16, 0.17, 0.19), v_uv.y);
        out_color = vec4(srgb_poly(sky), 1.0);
        return;
    }
    float A = 1.0 - pow(1.0 - texelFetch(u_ao, px, 0).r, 2.2);
    vec3 c = lit.rgb * (0.5 * (1.0 - A) + 0.5 * (1.0 - A) * lit.a);
    out_color = vec4(srgb_poly(c), 1.0);""",
    "  uv from gl_FragCoord, no branch": """
    vec3 albedo = texelFetch(u_albedo, px, 0).rgb;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    float A = texelFetch(u_ao, px, 0).r;
    out_color = vec4(albedo * (1.0 - A) * max(dot(n, u_light_dir), 0.0), 1.0);""",
}


def _composite_program(ctx: moderngl.Context, rc, body: str) -> moderngl.Program:
    vertex = rc.shaders.source("fullscreen.vert")
    frame_block = rc.shaders.source("lib/frame_uniforms.glsl").split("\n", 1)[1]  # without #version
    fragment = "\n".join([GLSL_VERSION, frame_block, _HEADER, "void main() {",
                          "ivec2 px = ivec2(v_uv * u_viewport.xy);", body, "}"])
    program = ctx.program(vertex_shader=vertex, fragment_shader=fragment)
    program["Frame"].binding = 0
    return program


def _timed(ctx: moderngl.Context, draw: Callable[[], None]) -> tuple[float, float]:
    """(wall ms, CPU ms) of one draw between two finishes. The CPU time is that of every
    thread of this process (the rasteriser's included on llvmpipe): the work done, which other
    processes on the machine change far less than the wall time."""
    ctx.finish()
    start, cpu = time.perf_counter(), time.process_time()
    draw()
    ctx.finish()
    return (time.perf_counter() - start) * 1e3, (time.process_time() - cpu) * 1e3


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", nargs="?", help="scene file (default: the dragon)")
    ap.add_argument("--size", default="1280x960")
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args(argv)
    size = parse_size(args.size)
    load_before = os.getloadavg()
    pipe = pipeline()
    scene = SceneFile.load(args.scene or default_scene(), default_config())
    with OffscreenRenderer(pipe) as r:
        stage = r.stage(scene, size=size, effect="none", view="composite")
        r.render(stage)
        result = r.render(stage, ("depth", "normal", "albedo", "ao"))
        ctx, rc = r.ctx, r.rc
        w, h = size
        textures = {}
        for name, comps, dtype in (("depth", 1, "f4"), ("normal", 4, "f4"),
                                   ("albedo", 4, "f1"), ("ao", 1, "f2")):
            data = result.arrays[name]
            if name == "normal":  # the export drops w; the depth goes back in
                data = np.concatenate([data, result.arrays["depth"][..., None]], axis=-1)
            if name == "albedo":
                data = np.concatenate([data, np.ones_like(data[..., :1])], axis=-1)
                data = np.round(data * 255)
            arr = np.ascontiguousarray(data[::-1]).astype({"f4": "f4", "f2": "f2",
                                                            "f1": "u1"}[dtype])
            textures[name] = ctx.texture(size, comps, arr.tobytes(), dtype=dtype)
        lit = np.concatenate([result.arrays["albedo"], np.where(
            result.arrays["depth"] > 0, np.maximum(result.arrays["normal"] @ np.array(
                (0.5, 0.7071, 0.5)), 0), -1.0)[..., None]], axis=-1)
        textures["lit"] = ctx.texture(size, 4, np.ascontiguousarray(lit[::-1]).astype("f2")
                                      .tobytes(), dtype="f2")
        out = ctx.texture(size, 4)
        fbo = ctx.framebuffer([out])
        programs = {label: _composite_program(ctx, rc, body) for label, body in COMPOSITES.items()}
        light = (0.5, 0.7071, 0.5)
        draws: dict[str, Callable[[], None]] = {}
        for label, prog in programs.items():
            def draw(prog=prog) -> None:
                fbo.use()
                for unit, name in enumerate(("depth", "normal", "albedo", "ao", "lit")):
                    textures[name].use(unit)
                    if f"u_{name}" in prog:
                        prog[f"u_{name}"] = unit
                if "u_light_dir" in prog:
                    prog["u_light_dir"] = light
                rc.draw_fullscreen(prog)
            draws[label] = draw
        draws.update(_gbuffer_draws(r, size))
        draws.update(_upsample_draws(r, size, result.arrays, fbo))
        times: dict[str, list[tuple[float, float]]] = {k: [] for k in draws}
        for _ in range(2):  # warm-up (JIT)
            for draw in draws.values():
                _timed(ctx, draw)
        for _ in range(args.rounds):
            for label, draw in draws.items():
                times[label].append(_timed(ctx, draw))
    load_after = os.getloadavg()
    table = Table(title=f"{scene.source.name if scene.source else 'scene'} {w}x{h}: "
                  f"median of {args.rounds} finish-fenced draws (ms)")
    table.add_column("variant")
    table.add_column("wall median", justify="right")
    table.add_column("wall min", justify="right")
    table.add_column("CPU median", justify="right")
    for label, ts in times.items():
        wall, cpu = [t[0] for t in ts], [t[1] for t in ts]
        table.add_row(label, f"{statistics.median(wall):.2f}", f"{min(wall):.2f}",
                      f"{statistics.median(cpu):.2f}")
    console = Console()
    console.print(table)
    console.print(f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after")


# G-buffer variants: the same vertex stage, fragment stages that write fewer or narrower targets.
_GB_VARIANTS: dict[str, tuple[str, tuple[tuple[int, str], ...]]] = {
    # label: (fragment body writing out0.., targets (components, dtype))
    "G-buffer as today (R32F, RGBA32F, RGBA8)": ("today", ((1, "f4"), (4, "f4"), (4, "f1"))),
    "  no R32F depth": ("no_depth", ((4, "f4"), (4, "f1"))),
    "  normal RGBA16F, no depth": ("no_depth", ((4, "f2"), (4, "f1"))),
    "  albedo only": ("albedo", ((4, "f1"),)),
    "  no colour target (zbuffer only)": ("nothing", ()),
    "  (albedo, n.l) RGBA16F only": ("lit", ((4, "f2"),)),
    "lean varyings: (albedo, n.l) RGBA16F only": ("lean_lit", ((4, "f2"),)),
    "lean varyings: normal RGBA16F + albedo (uniform colour)": ("lean", ((4, "f2"), (4, "f1"))),
    "lean varyings: albedo (uniform colour) only": ("lean_albedo", ((4, "f1"),)),
    "lean varyings: no colour target": ("lean_nothing", ()),
}
# The lean variants' vertex stage: position and normal in, view normal and depth out (4
# varyings instead of 12: no uv, no vertex colour for an untextured, uniformly coloured batch).
_LEAN_VERTEX = """
in vec3 in_position;
in vec3 in_normal;
out vec3 v_view_normal;
out float v_depth;
void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    v_view_normal = mat3(u_view) * in_normal;
    v_depth = -p.z;
    gl_Position = u_proj * p;
}"""
_GB_FRAGMENTS = {
    "today": """
layout(location = 0) out float out_depth;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out vec4 out_albedo;
void main() {
    vec3 n = normalize(v_view_normal);
    if (!gl_FrontFacing) n = -n;
    out_depth = -v_view_position.z;
    out_normal = vec4(n, -v_view_position.z);
    out_albedo = v_color * texture(u_base_color, v_uv);
}""",
    "no_depth": """
layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_albedo;
void main() {
    vec3 n = normalize(v_view_normal);
    if (!gl_FrontFacing) n = -n;
    out_normal = vec4(n, -v_view_position.z);
    out_albedo = v_color * texture(u_base_color, v_uv);
}""",
    "albedo": """
layout(location = 0) out vec4 out_albedo;
void main() {
    out_albedo = v_color * texture(u_base_color, v_uv);
}""",
    "nothing": """
void main() {
}""",
    "lean": """
layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_albedo;
void main() {
    vec3 n = normalize(v_view_normal);
    if (!gl_FrontFacing) n = -n;
    out_normal = vec4(n, v_depth);
    out_albedo = u_albedo;
}""",
    "lit": """
layout(location = 0) out vec4 out_lit;
uniform vec3 u_light_dir;
void main() {
    vec3 n = normalize(v_view_normal);
    if (!gl_FrontFacing) n = -n;
    out_lit = vec4((v_color * texture(u_base_color, v_uv)).rgb, max(dot(n, u_light_dir), 0.0));
}""",
    "lean_lit": """
layout(location = 0) out vec4 out_lit;
uniform vec3 u_light_dir;
void main() {
    vec3 n = normalize(v_view_normal);
    if (!gl_FrontFacing) n = -n;
    out_lit = vec4(u_albedo.rgb, max(dot(n, u_light_dir), 0.0));
}""",
    "lean_albedo": """
layout(location = 0) out vec4 out_albedo;
void main() {
    out_albedo = u_albedo;
}""",
    "lean_nothing": """
void main() {
}""",
}
_LEAN_INPUTS = """
in vec3 v_view_normal;
in float v_depth;
uniform vec4 u_albedo;
"""
_GB_INPUTS = """
in vec3 v_view_position;
in vec3 v_view_normal;
in vec2 v_uv;
in vec4 v_color;
uniform sampler2D u_base_color;
"""


def _gbuffer_draws(r: OffscreenRenderer, size: tuple[int, int]) -> dict[str, Callable[[], None]]:
    ctx, rc = r.ctx, r.rc
    scene = r.renderer.scene
    vertex = rc.shaders.source("gbuffer.vert")
    frame_block = rc.shaders.source("lib/frame_uniforms.glsl").split("\n", 1)[1]
    zbuffer = ctx.depth_texture(size)
    draws: dict[str, Callable[[], None]] = {}
    for label, (kind, targets) in _GB_VARIANTS.items():
        lean = kind.startswith("lean")
        fragment = "\n".join([GLSL_VERSION, frame_block, _LEAN_INPUTS if lean else _GB_INPUTS,
                              _GB_FRAGMENTS[kind]])
        vs = "\n".join([GLSL_VERSION, frame_block, _LEAN_VERTEX]) if lean else vertex
        prog = ctx.program(vertex_shader=vs, fragment_shader=fragment)
        if "u_albedo" in prog:
            prog["u_albedo"] = (0.8, 0.8, 0.8, 1.0)
        if "u_light_dir" in prog:
            prog["u_light_dir"] = (0.5, 0.7071, 0.5)
        prog["Frame"].binding = 0
        colours = [ctx.texture(size, c, dtype=d) for c, d in targets]
        fbo = ctx.framebuffer(colours, zbuffer)

        def draw(prog=prog, fbo=fbo) -> None:
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable_only(ctx.DEPTH_TEST)
            scene.draw(lambda variant: prog, "u_base_color")
            ctx.enable_only(0)
        draws[label] = draw
    return draws


# Half-resolution AO's upsample (shaders/ao_upsample.frag) and variants of its fetches.
_UPSAMPLE_VARIANTS = {
    "upsample as shipped (2 textureGather + 1 fetch)": "",
    "  4 + 4 texelFetch instead of the gathers": "FETCH",
    "  1 fetch of the half AO (nearest, no weights)": "NEAREST",
}


def _upsample_draws(r: OffscreenRenderer, size: tuple[int, int], arrays, fbo_unused):
    ctx, rc = r.ctx, r.rc
    w, h = size
    depth = arrays["depth"]
    half_depth = np.ascontiguousarray(depth[::-1][::2, ::2]).astype("f4")
    half_ao = np.ascontiguousarray(arrays["ao"][::-1][::2, ::2]).astype("f2")
    t_depth = ctx.texture(size, 1, np.ascontiguousarray(depth[::-1]).astype("f4").tobytes(),
                          dtype="f4")
    t_hdepth = ctx.texture((w // 2, h // 2), 1, half_depth.tobytes(), dtype="f4")
    t_hao = ctx.texture((w // 2, h // 2), 1, half_ao.tobytes(), dtype="f2")
    for t in (t_depth, t_hdepth, t_hao):
        t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        t.repeat_x = t.repeat_y = False
    zbuffer = ctx.depth_texture(size, np.where(depth[::-1] > 0, 0.5, 1.0).astype("f4").tobytes())
    target = ctx.texture(size, 1, dtype="f2")
    fbo = ctx.framebuffer([target], zbuffer)
    draws: dict[str, Callable[[], None]] = {}
    for label, variant in _UPSAMPLE_VARIANTS.items():
        source = rc.shaders.source("ao_upsample.frag", {"DEPTH_CHANNEL": "r"})
        if variant == "FETCH":
            source = source.replace("vec4 ao = textureGather(u_ao, corner);", """
    ivec2 i1 = min(i0 + 1, textureSize(u_ao, 0) - 1);
    vec4 ao = vec4(texelFetch(u_ao, ivec2(i0.x, i1.y), 0).r, texelFetch(u_ao, i1, 0).r,
                   texelFetch(u_ao, ivec2(i1.x, i0.y), 0).r, texelFetch(u_ao, i0, 0).r);""")
            source = source.replace("vec4 dq = textureGather(u_half_depth, corner);", """
    vec4 dq = vec4(texelFetch(u_half_depth, ivec2(i0.x, i1.y), 0).r,
                   texelFetch(u_half_depth, i1, 0).r,
                   texelFetch(u_half_depth, ivec2(i1.x, i0.y), 0).r,
                   texelFetch(u_half_depth, i0, 0).r);""")
        elif variant == "NEAREST":
            body = source.index("void main() {")
            source = source[:body] + """void main() {
    out_ao = texelFetch(u_ao, ivec2(gl_FragCoord.xy) >> 1, 0).r;
}"""
        prog = ctx.program(vertex_shader=rc.shaders.source("fullscreen.vert"),
                           fragment_shader=source)
        prog["Frame"].binding = 0

        def draw(prog=prog) -> None:
            fbo.use()
            fbo.depth_mask = False
            ctx.enable_only(ctx.DEPTH_TEST)
            ctx.depth_func = ">"
            fbo.clear()
            for unit, (name, tex) in enumerate((("u_ao", t_hao), ("u_half_depth", t_hdepth),
                                                ("u_depth", t_depth))):
                tex.use(unit)
                if name in prog:
                    prog[name] = unit
            if "u_tolerance" in prog:
                prog["u_tolerance"] = 0.03
            rc.draw_fullscreen(prog)
            ctx.depth_func = "<"
            ctx.enable_only(0)
        draws[label] = draw
    return draws


if __name__ == "__main__":
    main()
