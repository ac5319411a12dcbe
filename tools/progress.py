"""Progress bars for long commands (turntables, frame sequences, profiling, several scenes).

One look for all of them (rich, on stderr, removed when done) and one rule: shown only when
stderr is a terminal, so piped or redirected output stays exactly the command's results.
rich allows one live display at a time: a bar inside another command's bar (the views of one
scene of several) is not shown, the outer one is.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

Advance = Callable[..., None]  # advance(steps=1, description=None)


def shows_progress() -> bool:
    """Whether a progress bar would be seen: stderr is a terminal."""
    return sys.stderr.isatty()


@contextlib.contextmanager
def progress_bar(description: str, total: int | None, *,
                 enabled: bool | None = None) -> Iterator[Advance]:
    """A bar `description` of `total` steps (None: unknown) with the steps done, the time
    elapsed and the time left; yields ``advance(steps=1, description=None)``. `enabled`
    defaults to `shows_progress()`; a disabled bar prints nothing."""
    enabled = shows_progress() if enabled is None else enabled
    columns = (TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn(), TextColumn("left"), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True,
                  disable=not enabled) as bar:
        task = bar.add_task(description, total=total)

        def advance(steps: int = 1, description: str | None = None) -> None:
            if description is None:
                bar.advance(task, steps)
            else:
                bar.update(task, advance=steps, description=description)

        yield advance


def tracked(items, description: str, total: int, *, enabled: bool | None = None):
    """Iterate `items` (lazily: each is made when it is taken) with a bar of `total` steps."""
    with progress_bar(description, total, enabled=enabled) as advance:
        for item in items:
            yield item
            advance()
