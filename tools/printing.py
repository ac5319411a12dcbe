"""Text for rich's markup: what kurv prints as tables goes through the one quoting function.

rich's own `rich.markup.escape` escapes only its markup brackets: ESC, the C1 CSI (U+009B) and
U+202E (right-to-left override) went through it to the terminal, and a newline split a table's
title. `markup` escapes those first (engine/errors.py `printable`), then the brackets. Plain
lines go through engine/errors.py `say`.
"""

from __future__ import annotations

from rich.markup import escape

from kurv.engine.errors import MAX_OUTPUT_CHARS, printable


def markup(text: object) -> str:
    """`text` as rich markup that shows it as it is: controls escaped, brackets escaped."""
    return escape(printable(str(text), MAX_OUTPUT_CHARS))
