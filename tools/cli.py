"""The `kurv` command: a table of subcommands, each imported only when it runs.

A subcommand is a module with ``add_arguments(parser)`` (its options and description) and
``run(args) -> exit status``, listed in `COMMANDS` with its one-line summary. `kurv --help`
imports none of them (no GL, numpy or trimesh), and `kurv render --help` imports only
tools/commands/render.py.

Exit status and stderr (docs/reliability.md): errors caused by input (`KurvError`, and bad
command-line arguments) print one line and exit with status 2. Anything else is a bug: the
last-resort catch prints one line naming the file being worked on and asking for a report, and
exits with status `INTERNAL_ERROR` (``--debug`` shows the traceback instead). Warnings that
libraries raise (numpy's overflow, ...) are not let through as stray lines: a command that
succeeds anyway says so in one ``kurv: warning`` line. SIGTERM and SIGHUP end a command as
Ctrl-C does, so no temporary output file is left behind.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

PROG = "kurv"
INTERNAL_ERROR = 70  # sysexits' EX_SOFTWARE: a bug in kurv, not a problem with the input
TERMINATED = 143  # 128 + SIGTERM, as a shell reports it (SIGHUP: 129)
ENDING_SIGNALS = ("SIGTERM", "SIGHUP")  # a kill, a closed terminal: both unwind as Ctrl-C does
REDELIVER_SECONDS = 0.05  # a signal that came during an import is sent again this much later


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (``kurv: --size: expected one argument``)."""

    def error(self, message: str):
        from kurv.engine.errors import printable, say

        message = message.removeprefix("argument ")
        say(f"{PROG}: {printable(message, 300)} (see '{self.prog} --help')", stderr=True)
        sys.exit(2)


_DEBUG_HELP = "show the full traceback of an internal error, and library warnings as they come"

# name -> (module, summary for `kurv --help`)
COMMANDS: dict[str, tuple[str, str]] = {
    "render": ("kurv.tools.commands.render",
               "render scene files or models headless to PNG (and buffers to .npy)"),
    "profile": ("kurv.tools.commands.profile",
                "time every pass of each AO effect on a scene (headless): tables, JSON, plots"),
    "compare": ("kurv.tools.commands.compare",
                "score AO effects against a ray-traced reference (MAE, RMSE, bias, SSIM)"),
    "params": ("kurv.tools.commands.params",
               "list the parameters of every effect (for --set and scene files)"),
    "demo": ("kurv.tools.demo",
             "interactive window: orbit camera, ImGui panel, live per-pass profiler"),
}


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The top-level parser; only the subcommand named in `argv` gets its full options."""
    parser = _Parser(
        prog=PROG,
        description="kurv: real-time ambient occlusion side by side: curvature AO "
        "(Hattori, Kubo and Morishima 2012), SSAO, HBAO and GTAO in one render graph.",
        epilog="Run 'kurv COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    chosen = next((a for a in argv if not a.startswith("-")), None)
    for name, (module_name, summary) in COMMANDS.items():
        p = sub.add_parser(name, help=summary, description=summary)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help=_DEBUG_HELP)
        if name == chosen:
            module = importlib.import_module(module_name)
            module.add_arguments(p)
            p.set_defaults(func=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `kurv` console script; returns the exit status."""
    # The handlers first: a SIGTERM while the subcommand's modules import (seconds for GL and
    # Embree) killed the process by the signal instead of exit status 143.
    previous = _handle_ending_signals()
    try:
        status = _main(argv)
        return 128 + _ending if _ending else status  # an ending signal something swallowed
    finally:
        if _ending:  # the next signals stay ignored until the process is gone: restoring
            _ignore_ending_signals()  # SIG_DFL let a second quick SIGTERM kill it
        else:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


def _handle_ending_signals() -> dict[int, Any]:
    """Install `_terminate` for SIGTERM and SIGHUP and `_interrupt` for SIGINT (in the main
    thread); the handlers they replace."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    previous: dict[int, Any] = {}
    for name in ENDING_SIGNALS:
        if hasattr(signal, name):
            previous[getattr(signal, name)] = signal.signal(getattr(signal, name), _terminate)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _interrupt)
    return previous


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv).parse_args(argv)
    from kurv.engine.errors import KurvError, printable, say, source_of  # after parsing

    debug = getattr(args, "debug", False)
    try:
        with _library_warnings(debug) as caught:
            status = args.func(args)
        if caught and not status:  # a failure's own error line says what went wrong
            say(f"{PROG}: warning: {_warning_line(caught)}", stderr=True)
    except KurvError as err:
        say(f"{PROG}: {err}", stderr=True)
        return 2
    except KeyboardInterrupt:
        say(f"{PROG}: interrupted", stderr=True)
        return 130
    except Exception as err:  # the last resort: a bug, still reported as one line
        if debug:
            traceback.print_exc()
        where = source_of(err)
        reason = printable(f"{type(err).__name__}: {err}", 200)
        say(f"{PROG}: {printable(where, 200) + ': ' if where else ''}internal error ({reason}); "
            "please report it to the kurv developers with this file and this line (run with "
            "--debug for the traceback)", stderr=True)
        return INTERNAL_ERROR
    return int(status or 0)


_ending = 0  # the first ending signal's number: the process is on its way out
_ending_at = 0.0  # when it came (time.monotonic)
# A further ending signal this soon after the first is part of the same kill (a supervisor's
# repeated SIGTERM): ignored, so that it cannot cut the clean-up short. `_unwinding` alone
# cannot tell: inside a ``finally`` block or a context manager's __exit__ (where temporary
# files are removed) sys.exc_info() does not hold the propagating exception. Later, a signal
# acts again: the first one's exception was swallowed somewhere.
CLEANUP_GRACE_S = 5.0


def _ignore_ending_signals() -> None:
    for name in (*ENDING_SIGNALS, "SIGINT"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_IGN)


def _unwinding() -> bool:
    """Whether an ending signal's exception is unwinding the stack now (a ``finally`` block
    or handler runs because of it: `sys.exc_info` holds it there)."""
    return isinstance(sys.exc_info()[1], (SystemExit, KeyboardInterrupt))


def _importing(frame) -> bool:
    """Whether `frame` runs inside a module's import (Python's import machinery is on the
    stack): libraries wrap optional imports in ``except BaseException`` (trimesh does), which
    swallowed the exception of a signal that came then, and the command went on to its end."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _deliver_later(signum: int) -> None:
    """Send `signum` to this process again in `REDELIVER_SECONDS` (the import will be over)."""
    import os
    import threading

    timer = threading.Timer(REDELIVER_SECONDS, os.kill, (os.getpid(), signum))
    timer.daemon = True
    timer.start()


def _handled_already(signum: int, frame) -> bool:
    """Whether an ending signal needs nothing more now: it repeats one whose clean-up is running
    (ignored), or it came during an import (sent again a moment later, `_deliver_later`)."""
    if _ending and (_unwinding() or time.monotonic() - _ending_at < CLEANUP_GRACE_S):
        return True
    if _importing(frame):
        _deliver_later(signum)
        return True
    return False


def _terminate(signum, frame):
    """SIGTERM or SIGHUP: unwind like Ctrl-C (``finally`` blocks remove temporary files), then
    exit with 128 + the signal's number. A further ending signal while the clean-up runs is
    ignored, so that a supervisor's repeated kill cannot cut it short; one that comes during an
    import is delivered again a moment later (`_importing`)."""
    global _ending, _ending_at
    if _handled_already(signum, frame):
        return
    if not _ending:
        _ending, _ending_at = signum, time.monotonic()
    raise SystemExit(128 + _ending)


def _interrupt(signum, frame):
    """Ctrl-C: KeyboardInterrupt (exit status 130), with the rules of `_terminate` for a
    second one (two Ctrl-C once left a 0-byte temporary file behind)."""
    global _ending, _ending_at
    if _handled_already(signum, frame):
        return
    if _ending and _ending != signum:  # after a SIGTERM that was swallowed: its exit status
        raise SystemExit(128 + _ending)
    _ending, _ending_at = signum, time.monotonic()
    raise KeyboardInterrupt


@contextlib.contextmanager
def _library_warnings(debug: bool):
    """Collect the warnings raised while a command runs (shown as they come with --debug)."""
    if debug:
        yield []
        return
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        yield caught


def _warning_line(caught: list) -> str:
    from kurv.engine.errors import printable

    first = caught[0]
    more = f" and {len(caught) - 1} more" if len(caught) > 1 else ""
    module = first.filename.rsplit("site-packages/", 1)[-1]
    return printable(f"library warning ({first.category.__name__} in {module}: "
                     f"{first.message}){more}; the result may be wrong, --debug shows where",
                     300)


if __name__ == "__main__":
    sys.exit(main())
