"""Setting a program's uniforms by name when the GLSL compiler may have removed them.

A uniform a variant does not use is optimised out, and moderngl then raises KeyError for its
name: these helpers skip such names, so one parameter set serves every shader variant.
"""

from __future__ import annotations

from typing import Any

import moderngl


def write_uniform(program: moderngl.Program, name: str, data: bytes) -> None:
    """Write raw bytes into uniform (array) `name`, if the compiler kept it."""
    if name in program:
        uniform = program[name]
        assert isinstance(uniform, moderngl.Uniform), f"{name} is not a uniform"
        uniform.write(data)


def set_uniforms(program: moderngl.Program, values: dict[str, Any]) -> None:
    """Set uniforms by name, skipping any the compiler removed; a `bytes` value is written raw
    (a uniform array, `write_uniform`)."""
    for name, value in values.items():
        if isinstance(value, bytes):
            write_uniform(program, name, value)
        elif name in program:
            program[name] = value
