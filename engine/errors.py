"""User-facing errors, and making untrusted text safe to print.

Anything a user can cause (a bad scene file, a corrupt model, an out-of-range parameter, a
machine without OpenGL) raises a `KurvError`. The command line prints it as one line and exits
with status 2; anything else is a bug, which the command line's last-resort catch reports as
one line too (exit status 70, asking for a report; ``--debug`` shows the traceback).

"One line" holds for whatever text a message quotes from a file: `KurvError` escapes control
characters (a newline in a glTF URI would otherwise forge a second error line, an ANSI escape
would reach the terminal) and cuts the line to `MAX_LINE_CHARS`. `quote` does the same for one
value inside a message, cut shorter.
"""

from __future__ import annotations

import contextlib
import sys
import unicodedata
from collections.abc import Iterator, Mapping
from pathlib import Path

MAX_LINE_CHARS = 400  # an error line is cut to this many characters (its length is said)
MAX_QUOTED_CHARS = 80  # a quoted value inside a message is cut to this many
MAX_OUTPUT_CHARS = 8192  # a line of normal output (``wrote PATH``): a path of PATH_MAX and more


def escape_controls(text: str) -> str:
    """`text` with control, format and separator characters written as escapes (\\n, \\x1b,
    \\u202e), so that it prints as one line and cannot drive the terminal."""
    out = []
    for ch in text:
        if ch in "\\":
            out.append(ch)
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\r":
            out.append("\\r")
        elif ch == "\t":
            out.append("\\t")
        elif unicodedata.category(ch) in ("Cc", "Cf", "Cs", "Zl", "Zp", "Co", "Cn"):
            code = ord(ch)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000
                       else f"\\U{code:08x}")
        else:
            out.append(ch)
    return "".join(out)


def cut(text: str, limit: int) -> str:
    """`text` cut to about `limit` characters, saying how long it was."""
    if len(text) <= limit:
        return text
    return f"{text[:max(limit - 24, 8)]}... ({len(text)} characters)"


def printable(text: str, limit: int) -> str:
    """`text` escaped (`escape_controls`) and cut to about `limit` characters, saying how long
    it was. Only the characters kept are escaped: a 20 MB value costs what a short one does
    (escaping all of it first took seconds)."""
    escaped = escape_controls(text[:limit])
    if len(text) <= limit and len(escaped) <= limit:
        return escaped
    return f"{escaped[:max(limit - 24, 8)]}... ({len(text)} characters)"


def say(line: object, *, stderr: bool = False) -> None:
    """Print one line of kurv's output through `printable`: whatever it holds (a file name
    from anywhere, a scene's name) prints as one line and cannot drive the terminal. Every
    line kurv prints goes through here, or is a `KurvError`'s (printable already), or is rich
    markup built with tools/printing.py `markup`."""
    print(printable(str(line), MAX_OUTPUT_CHARS), file=sys.stderr if stderr else sys.stdout)


def quote(value: object, limit: int = MAX_QUOTED_CHARS) -> str:
    """A value from a file for a message: in single quotes, escaped (`escape_controls`), cut."""
    return "'" + printable(str(value), limit) + "'"


class KurvError(Exception):
    """An error caused by input or environment, reported as one line.

    Args:
        message: what is wrong, in words a user can act on.
        source: the file (or other origin, such as ``--set``) the problem is in, if any.
    """

    def __init__(self, message: str, source: str | Path | None = None):
        super().__init__(message)
        self.message = message
        self.source = None if source is None else str(source)

    def __str__(self) -> str:
        if not self.source:
            return printable(self.message, MAX_LINE_CHARS)
        # A long path must not push out what is wrong: the message keeps up to half the line,
        # the file gets the rest.
        needs = min(len(printable(self.message, MAX_LINE_CHARS)), MAX_LINE_CHARS // 2)
        source = printable(self.source, MAX_LINE_CHARS - 2 - needs)
        return f"{source}: {printable(self.message, MAX_LINE_CHARS - len(source) - 2)}"


class ParamError(KurvError):
    """A parameter value that is unknown, of the wrong type or out of range."""


class SceneError(KurvError):
    """A scene file or model that cannot be read or makes no sense."""


class ContextError(KurvError):
    """No OpenGL context could be created."""


@contextlib.contextmanager
def working_on(source: str | Path) -> Iterator[None]:
    """Mark an exception escaping this block as having happened while `source` was worked on
    (the command line's last-resort catch names it)."""
    try:
        yield
    except Exception as err:
        if not isinstance(err, KurvError) and source_of(err) is None:
            err.kurv_source = str(source)  # type: ignore[attr-defined]
        raise


@contextlib.contextmanager
def named_as(names: Mapping[str, str]) -> Iterator[None]:
    """A KurvError escaping this block whose source is a key of `names` names its value
    instead: the API's keyword (``spp``) as the command-line option that gave it (``--spp``)."""
    try:
        yield
    except KurvError as err:
        if err.source is not None and err.source in names:
            err.source = names[err.source]
        raise


def not_a_file(path: str | Path) -> str | None:
    """Why `path` is not a file to read, in words (``not found``, ``is a folder``, ``is a named
    pipe (FIFO)``, ...), or None for a regular file (a symbolic link to one included)."""
    import stat

    try:
        mode = Path(path).stat().st_mode
    except (OSError, ValueError):  # missing, a name the system refuses (too long, a NUL byte)
        return "not found"
    if stat.S_ISREG(mode):
        return None
    kinds = ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
             (stat.S_ISCHR, "a device"), (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))
    return "is " + next((kind for test, kind in kinds if test(mode)), "not a regular file") \
        + ", not a file"


def source_of(err: BaseException) -> str | None:
    """The file an unexpected exception happened on (see `working_on`), or None."""
    return getattr(err, "kurv_source", None)
