"""Parameter declarations: defaults in range, checking, --set parsing, dict round trips."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from kurv.effects import registry
from kurv.engine.errors import ParamError
from kurv.engine.params import (
    Override,
    coerce,
    from_dict,
    param,
    parse_text,
    shader_defines,
    spec,
    specs,
    to_dict,
)


@dataclass
class Demo:
    radius: float = param(0.5, 0.05, 4.0, unit="world units", doc="Radius")
    samples: int = param(16, 4, 64, doc="Kernel size", define="KERNEL_SIZE")
    mode: str = param("exact", choices=("exact", "paper"), doc="Mode", define="MODE")
    blur: bool = param(True, doc="Blur")
    tint: tuple = param((1.0, 0.5, 0.0), 0.0, 1.0, doc="Colour")


def test_every_registered_default_is_inside_its_declared_range():
    for name, cls in registry().items():
        for s in specs(cls.Params):
            coerce(s, s.default, f"{name}.")  # raises if a default breaks its own declaration
            assert s.doc, f"{name}.{s.name} has no doc"


def test_coerce_checks_type_and_range():
    r = spec(Demo, "radius")
    assert coerce(r, 1) == 1.0 and isinstance(coerce(r, 1), float)
    with pytest.raises(ParamError, match=r"radius: 9 is out of range \[0.05, 4\] world units"):
        coerce(r, 9.0)
    with pytest.raises(ParamError, match="expected a number"):
        coerce(r, True)
    with pytest.raises(ParamError, match="not a finite number"):
        coerce(r, float("nan"))
    with pytest.raises(ParamError, match="expected an integer"):
        coerce(spec(Demo, "samples"), 3.5)
    with pytest.raises(ParamError, match="'fast' is not one of exact, paper"):
        coerce(spec(Demo, "mode"), "fast")
    with pytest.raises(ParamError, match="list of 3 numbers"):
        coerce(spec(Demo, "tint"), [1, 2])


def test_command_line_text_is_parsed_with_the_declared_type():
    assert parse_text(spec(Demo, "blur"), "off") is False
    assert parse_text(spec(Demo, "samples"), "32") == 32
    assert parse_text(spec(Demo, "tint"), "0.1,0.2,0.3") == (0.1, 0.2, 0.3)
    with pytest.raises(ParamError, match="expected an integer|expected a number"):
        parse_text(spec(Demo, "samples"), "many")


def test_override_applies_to_a_copy():
    p = Demo()
    q = Override("ssao", "radius", 1.5).apply(p)
    assert (p.radius, q.radius) == (0.5, 1.5)
    with pytest.raises(ParamError, match="unknown parameter 'ssao.radious'"):
        Override("ssao", "radious", 1).apply(p, "ssao.")
    with pytest.raises(ParamError, match="ssao.radius: 9 is out of range"):
        Override("ssao", "radius", 9).apply(p, "ssao.")


def test_set_text_is_parsed_once_into_a_typed_override():
    from kurv.tools.options import parse_override

    assert parse_override("ssao.radius = 1.5") == Override("ssao", "radius", 1.5)
    assert parse_override("hbao.attenuation=off") == Override("hbao", "attenuation", False)
    with pytest.raises(ParamError, match="not of the form"):
        parse_override("radius=1")
    with pytest.raises(ParamError, match="ssao.samples: expected"):
        parse_override("ssao.samples=many")


def test_dict_round_trip_and_unknown_keys():
    p = from_dict(Demo, {"radius": 2, "mode": "paper", "tint": [0, 0, 1]})
    assert from_dict(Demo, to_dict(p)) == p
    with pytest.raises(ParamError, match="unknown parameter 'params.demo.glow'"):
        from_dict(Demo, {"glow": 1}, "params.demo.")


def test_shader_defines_come_from_define_fields():
    assert shader_defines(Demo(samples=8, mode="paper")) == {"KERNEL_SIZE": "8", "MODE": "1"}
