"""GLSL programs from shaders/, with #include, #define variants and a cache.

Each pass has one file in shaders/ (``ssao.frag``); post passes share ``fullscreen.vert``. A
line ``#include "lib/frame_uniforms.glsl"`` pastes that file in once. The loader writes the
``#version`` line and the variant's ``#define`` lines itself, so shader files start with a
header comment.
Programs are cached by (vertex file, fragment file, defines): switching a shader-variant
parameter back and forth compiles each variant once.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

import moderngl

GLSL_VERSION = "#version 330 core"
FRAME_BLOCK = "Frame"  # the std140 uniform block of lib/frame_uniforms.glsl
FRAME_BINDING = 0

_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)


def shader_dir() -> Path:
    """The folder holding the shader files (works for a checkout and an installed package)."""
    return Path(str(resources.files("kurv.shaders")))


class ShaderError(Exception):
    """A shader that fails to compile or link (a bug, reported with the file name)."""


class ShaderLibrary:
    """Loads and caches programs for one context.

    Args:
        ctx: the moderngl context.
        root: the shader folder; defaults to the package's shaders/.
    """

    def __init__(self, ctx: moderngl.Context, root: Path | None = None):
        self.ctx = ctx
        self.root = root or shader_dir()
        self._programs: dict[tuple, moderngl.Program] = {}

    def source(self, name: str, defines: dict[str, str] | None = None) -> str:
        """The full text of shader `name` with its includes and defines resolved."""
        lines = [GLSL_VERSION]
        lines += [f"#define {k} {v}" for k, v in sorted((defines or {}).items())]
        lines.append(self._expand(name, set()))
        return "\n".join(lines)

    def _expand(self, name: str, seen: set[str]) -> str:
        if name in seen:
            return ""
        seen.add(name)
        path = self.root / name
        if not path.is_file():
            raise ShaderError(f"shader file not found: {path}")
        text = path.read_text()
        return _INCLUDE.sub(lambda m: self._expand(m.group(1), seen), text)

    def program(
        self,
        fragment: str,
        vertex: str = "fullscreen.vert",
        defines: dict[str, str] | None = None,
    ) -> moderngl.Program:
        """The program for these files and defines, compiled on first use."""
        defines = {k: str(v) for k, v in (defines or {}).items()}
        key = (vertex, fragment, tuple(sorted(defines.items())))
        prog = self._programs.get(key)
        if prog is None:
            try:
                prog = self.ctx.program(
                    vertex_shader=self.source(vertex, defines),
                    fragment_shader=self.source(fragment, defines),
                )
            except moderngl.Error as err:
                raise ShaderError(f"{vertex} + {fragment} {defines}: {err}") from None
            block = prog.get(FRAME_BLOCK, None)
            if isinstance(block, moderngl.UniformBlock):
                block.binding = FRAME_BINDING
            self._programs[key] = prog
        return prog

    @property
    def cached(self) -> int:
        """How many program variants are compiled."""
        return len(self._programs)

    def release(self) -> None:
        """Free every compiled program (the cache starts empty again)."""
        for prog in self._programs.values():
            prog.release()
        self._programs.clear()
