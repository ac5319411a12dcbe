"""The `kurv` command: a table of subcommands, each imported only when it runs.

A subcommand is a module with ``add_arguments(parser)`` (its options and description) and
``run(args) -> exit status``, listed in `COMMANDS` with its one-line summary. `kurv --help`
imports none of them (no GL, numpy or trimesh), and `kurv render --help` imports only
tools/render.py. Errors caused by input (`KurvError`) are printed as one line and exit with
status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

PROG = "kurv"

# name -> (module, summary for `kurv --help`)
COMMANDS: dict[str, tuple[str, str]] = {
    "render": ("kurv.tools.render",
               "render scene files or models headless to PNG (and buffers to .npy)"),
    "profile": ("kurv.tools.profile",
                "time every pass of each AO effect on a scene (headless): tables, JSON, plots"),
    "compare": ("kurv.tools.compare",
                "score AO effects against a ray-traced reference (MAE, RMSE, bias, SSIM)"),
    "params": ("kurv.tools.params",
               "list the parameters of every effect (for --set and scene files)"),
    "demo": ("kurv.tools.demo",
             "interactive window: orbit camera, ImGui panel, live per-pass profiler"),
}


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The top-level parser; only the subcommand named in `argv` gets its full options."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="kurv: real-time ambient occlusion side by side: curvature AO "
        "(Hattori, Kubo and Morishima 2012), SSAO, HBAO and GTAO in one render graph.",
        epilog="Run 'kurv COMMAND --help' for the options of a command.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    chosen = next((a for a in argv if not a.startswith("-")), None)
    for name, (module_name, summary) in COMMANDS.items():
        p = sub.add_parser(name, help=summary, description=summary)
        if name == chosen:
            module = importlib.import_module(module_name)
            module.add_arguments(p)
            p.set_defaults(func=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `kurv` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv).parse_args(argv)
    from kurv.engine.errors import KurvError  # after parsing: `--help` imports nothing

    try:
        status = args.func(args)
    except KurvError as err:
        print(f"{PROG}: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    return int(status or 0)


if __name__ == "__main__":
    sys.exit(main())
