"""The check every bad-input test shares: a refused command prints exactly one stderr line.

"One line" is what kurv promises for bad input (docs/reliability.md): exit status 2 and one
``kurv: FILE: problem`` line on stderr, with no library warning, traceback or second line
before or after it. The bad-input tests assert it through `refused` (or `one_line` where the
status comes otherwise), so a warning leaking into any of them fails the test.
"""

from __future__ import annotations


def one_line(err: str, *names: object) -> str:
    """The single line of stderr `err`, checked: exactly one line, starting ``kurv: ``, with no
    control character left in it, naming each of `names`."""
    lines = err.splitlines()
    assert len(lines) == 1 and err.endswith("\n"), f"expected one stderr line, got:\n{err}"
    line = lines[0]
    assert line.startswith("kurv: "), line
    assert not any(ord(c) < 32 or c == "\x7f" for c in line), repr(line)
    for name in names:
        assert str(name) in line, (name, line)
    return line


def refused(status: int, err: str, *names: object) -> str:
    """`one_line(err, *names)` of a command that must have exited with status 2."""
    assert status == 2, f"exit status {status}, stderr:\n{err}"
    return one_line(err, *names)
