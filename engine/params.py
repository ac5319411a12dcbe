"""Parameters declared once.

An effect's parameters are a dataclass whose fields are made with `param()`: a default, a range,
a unit, a doc string and, where it matters, a list of choices or a shader define. Everything that
reads or writes parameters (scene files, the CLI's ``--set effect.param=value``, the ImGui panel,
the profiler's JSON) is generic code over these declarations, so adding a parameter is one line.

Supported value types, decided by the type of the default: bool, int, float, str (with
``choices``), fixed-length tuples of numbers (vectors of floats, or of ints such as a size), and
"a keyword or a number": a str default with ``choices`` and ``number=True`` also takes any number
in the range (the frame's ``radius``: ``"auto"`` or world units).
A parameter may declare when it applies (``applies=when(mode="exact")``): the other values of
its own set it has an effect under. The panel, ``kurv params`` and the JSON outputs show or mark
only what applies, and setting one that does not is a one-line note (`inapplicable`).
Parameter sets are frozen dataclasses: a change makes a new set (`Override.apply`),
so a configuration can be shared without anyone changing it behind another's back.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from kurv.engine.errors import ParamError, quote

_TRUE = {"true", "on", "yes", "1"}


@dataclass(frozen=True)
class Applies:
    """When a parameter has an effect: each named value of its own set is one of the listed
    ones. A name is a parameter, or a method of the set giving a value in force (curvature AO's
    ``estimator_scale()``: its ``scale``, except where its pipeline overrides it)."""

    conditions: tuple[tuple[str, tuple[Any, ...]], ...]
    never: str = ""  # why it never applies (a field a subclass inherits but cannot use)

    def holds(self, params: Any) -> bool:
        """Whether the parameter has an effect in `params` (an instance of its set)."""
        if self.never:
            return False
        for name, values in self.conditions:
            value = getattr(params, name)
            if callable(value):
                value = value()
            if value not in values:
                return False
        return True

    def describe(self) -> str:
        """The condition as text: ``mode = exact and estimator scale = pixel``."""
        if self.never:
            return f"never ({self.never})"
        parts = []
        for name, values in self.conditions:
            shown = " or ".join(str(v).lower() if isinstance(v, bool) else str(v)
                                for v in values)
            parts.append(f"{name.replace('_', ' ')} = {shown}")
        return " and ".join(parts)


def never(why: str) -> Applies:
    """A parameter that has no effect in this set whatever the values (`why`, in words): not
    listed by ``kurv params`` or the panel."""
    return Applies((), never=why)


def when(**conditions: Any) -> Applies:
    """``when(mode="exact", estimator_scale=("radius", "multi"))``: an `Applies` (a value or a
    tuple of the values each name may have)."""
    return Applies(tuple((name, values if isinstance(values, tuple) else (values,))
                         for name, values in conditions.items()))
_FALSE = {"false", "off", "no", "0"}


def param(
    default: Any,
    lo: float | None = None,
    hi: float | None = None,
    *,
    unit: str = "",
    doc: str = "",
    choices: tuple[str, ...] | None = None,
    define: str | None = None,
    number: bool = False,
    lo_open: bool = False,
    applies: Applies | None = None,
) -> Any:
    """Declare one parameter as a dataclass field.

    Args:
        default: the default value; its type is the parameter's type.
        lo: smallest allowed value (inclusive), or None for no bound. For vectors, per component.
        hi: largest allowed value (inclusive), or None for no bound.
        unit: the unit, e.g. "world units", "px", "degrees"; shown in the UI and the docs.
        doc: one sentence saying what the parameter does.
        choices: the allowed values of a string parameter.
        define: the name of the GLSL ``#define`` this parameter sets. Changing such a parameter
            selects another (cached) shader variant instead of a uniform.
        number: for a str parameter with `choices`: a number within [lo, hi] is accepted too
            (as a float), besides the keywords.
        lo_open: `lo` itself is excluded (a value must be greater than it: "any positive").
        applies: when the parameter has an effect (`when`); None: always.
    """
    meta = {"lo": lo, "hi": hi, "unit": unit, "doc": doc, "choices": choices, "define": define,
            "number": number, "lo_open": lo_open, "applies": applies}
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamSpec:
    """Everything declared about one parameter, read back from its field."""

    name: str
    default: Any
    lo: float | None
    hi: float | None
    unit: str
    doc: str
    choices: tuple[str, ...] | None
    define: str | None
    number: bool = False  # a keyword parameter that takes numbers too
    lo_open: bool = False  # lo is excluded
    applies: Applies | None = None  # when it has an effect; None: always

    def applies_to(self, params: Any) -> bool:
        """Whether this parameter has an effect in `params` (an instance of its set)."""
        return self.applies is None or self.applies.holds(params)

    @property
    def kind(self) -> type:
        """The value type: bool, int, float, str or tuple."""
        return type(self.default)

    @property
    def element(self) -> type:
        """The type of a tuple's components: int when the default's are all ints, else float."""
        ints = all(isinstance(v, int) and not isinstance(v, bool) for v in self.default)
        return int if ints else float

    def describe_range(self) -> str:
        """The allowed values as text, e.g. ``[0.05, 4] world units`` or ``one of exact, paper``."""
        if self.choices and not self.number:
            return "one of " + ", ".join(self.choices)
        if self.kind is bool:
            return "true or false"
        if self.choices:
            return f"{', '.join(self.choices)} or a number in {self.numeric_range()}"
        return self.numeric_range()

    def numeric_range(self) -> str:
        """The allowed numbers as text, e.g. ``[0.05, 4] world units`` or ``(0, inf]``."""
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        text = f"{'(' if self.lo_open else '['}{lo}, {hi}]"
        return f"{text} {self.unit}" if self.unit else text


def specs(params: Any) -> list[ParamSpec]:
    """The declared parameters of a params dataclass (class or instance), in declaration order."""
    out = []
    for f in dataclasses.fields(params):
        meta = f.metadata
        choices = meta.get("choices")
        out.append(
            ParamSpec(
                name=f.name,
                default=f.default,
                lo=meta.get("lo"),
                hi=meta.get("hi"),
                unit=meta.get("unit", ""),
                doc=meta.get("doc", ""),
                choices=choices,
                define=meta.get("define"),
                number=meta.get("number", False),
                lo_open=meta.get("lo_open", False),
                applies=meta.get("applies"),
            )
        )
    return out


def inapplicable(params: Any) -> list[str]:
    """The names of the parameters of `params` (an instance) that have no effect there."""
    return [s.name for s in specs(params) if not s.applies_to(params)]


def spec(params: Any, name: str, where: str = "") -> ParamSpec:
    """The spec of one named parameter, or a ParamError listing the known names."""
    for s in specs(params):
        if s.name == name:
            return s
    known = ", ".join(s.name for s in specs(params)) or "it has no parameters"
    raise ParamError(f"unknown parameter '{where}{name}' (known: {known})")


def coerce(s: ParamSpec, value: Any, where: str = "") -> Any:
    """Check one value against its declaration and return it in the declared type.

    Ints are accepted for floats; bools are never accepted as numbers. Raises ParamError.
    """
    label = f"{where}{s.name}"

    def fail(problem: str) -> ParamError:
        return ParamError(f"{label}: {problem}")

    kind = s.kind
    if kind is bool:
        if not isinstance(value, bool):
            raise fail(f"expected true or false, got {value!r}")
        return value
    if kind is str and s.number and not isinstance(value, str):
        return _number(float, value, s, fail)  # the keyword parameter's numeric form
    if kind is str:
        if not isinstance(value, str):
            raise fail(f"expected a string, got {quote(repr(value))}")
        if s.choices and value not in s.choices:
            raise fail(f"{quote(value)} is not {s.describe_range()}")
        return value
    if kind is tuple:
        if not isinstance(value, (list, tuple)) or len(value) != len(s.default):
            raise fail(f"expected a list of {len(s.default)} numbers, got {quote(repr(value))}")
        return tuple(_number(s.element, v, s, fail) for v in value)
    return _number(kind, value, s, fail)


def _number(kind: type, value: Any, s: ParamSpec, fail) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail(f"expected a number, got {quote(repr(value))}")
    if kind is int:
        if isinstance(value, float):
            if not value.is_integer():
                raise fail(f"expected an integer, got {value!r}")
            value = int(value)
    else:
        try:
            value = float(value)
        except OverflowError:  # an integer beyond float's range (TOML integers are unbounded)
            raise fail(f"a {len(str(abs(value)))}-digit integer is out of range "
                       f"{s.describe_range()}") from None
        if not math.isfinite(value):
            raise fail(f"{value} is not a finite number")
    below = s.lo is not None and (value <= s.lo if s.lo_open else value < s.lo)
    if below or (s.hi is not None and value > s.hi):
        raise fail(f"{value:g} is out of range {s.numeric_range()}")
    return value


def parse_text(s: ParamSpec, text: str, where: str = "") -> Any:
    """Parse a value written on the command line (``--set``) and check it like `coerce`."""
    kind = s.kind
    raw = text.strip()
    value: Any = raw
    try:
        if kind is bool:
            if raw.lower() in _TRUE:
                value = True
            elif raw.lower() in _FALSE:
                value = False
        elif kind is int:
            value = int(raw)
        elif kind is float:
            value = float(raw)
        elif kind is tuple:
            value = [s.element(v) for v in raw.strip("[]()").split(",")]
        elif kind is str and s.number and raw not in (s.choices or ()):
            value = float(raw)
    except ValueError:
        pass  # coerce() reports the string with the expected type
    return coerce(s, value, where)


def from_dict(cls: type, table: dict[str, Any], where: str = "") -> Any:
    """Build a params instance from a dict (a TOML table), rejecting unknown keys and bad values.

    Args:
        cls: the params dataclass.
        table: the values given; missing keys keep their defaults.
        where: a prefix naming the table in messages, e.g. ``"params.ssao."``.
    """
    values = {}
    for key, value in table.items():
        s = spec(cls, key, where)  # raises for unknown keys
        values[key] = coerce(s, value, where)
    return cls(**values)


def to_dict(params: Any) -> dict[str, Any]:
    """The parameters as plain TOML/JSON values (tuples become lists)."""
    out = {}
    for s in specs(params):
        value = getattr(params, s.name)
        out[s.name] = list(value) if isinstance(value, tuple) else value
    return out


def shader_defines(params: Any) -> dict[str, str]:
    """The ``#define`` values this parameter set selects (for the shader-variant cache key)."""
    out = {}
    for s in specs(params):
        if s.define:
            value = getattr(params, s.name)
            if isinstance(value, bool):
                value = int(value)
            elif isinstance(value, str) and s.choices:
                value = s.choices.index(value)
            out[s.define] = str(value)
    return out


@dataclass(frozen=True)
class Override:
    """One ``--set owner.param=value`` from the command line, not yet applied."""

    owner: str
    name: str
    text: str

    @classmethod
    def of(cls, owner: str, name: str, value: Any) -> Override:
        """The override that sets `value` (a declared value, e.g. from the Python API)."""
        return cls(owner, name, value_text(value))

    @classmethod
    def parse(cls, text: str) -> Override:
        """Split ``owner.param=value``; raises ParamError when the form is wrong."""
        key, sep, value = text.partition("=")
        owner, dot, name = key.strip().partition(".")
        if not sep or not dot or not owner or not name or not value.strip():
            raise ParamError(f"'{text}' is not of the form effect.param=value", "--set")
        return cls(owner, name.strip(), value)

    def apply(self, params: Any) -> Any:
        """A copy of `params` with this override applied (checked)."""
        where = f"{self.owner}."
        try:
            value = parse_text(spec(params, self.name, where), self.text, where)
        except ParamError as err:
            raise ParamError(err.message, "--set") from None
        return dataclasses.replace(params, **{self.name: value})


def value_text(value: Any) -> str:
    """A declared value as ``--set`` would write it (`parse_text` reads it back exactly)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return ",".join(value_text(v) for v in value)
    return repr(value) if isinstance(value, float) else str(value)
