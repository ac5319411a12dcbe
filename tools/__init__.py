"""The `kurv` command line: one module per subcommand (tools/cli.py lists them), the demo
window in tools/demo/."""
