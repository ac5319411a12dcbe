"""The `kurv` subcommands, one module each (render, profile, compare, params; the demo's is
tools/demo/): ``add_arguments(parser)`` and ``run(args)``, listed in tools/cli.py's `COMMANDS`.
A command parses its options and calls the library beside it in tools/ (the Python API in
tools/api.py, the comparison, the profile run and their reports)."""
