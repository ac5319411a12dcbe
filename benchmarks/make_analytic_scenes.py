"""Write the analytic test scenes (kurv.engine.scene.analytic) into the repository's scenes/:
assets/analytic/<name>.glb plus <name>.toml each.

    python -m benchmarks.make_analytic_scenes [--out scenes]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kurv.engine.scene.analytic import SCENES, SIZE, write_model


def write_scene(name: str, out: Path) -> tuple[Path, Path]:
    """Write scenes/assets/analytic/<name>.glb and scenes/<name>.toml; return both paths."""
    spec = SCENES[name]
    asset = write_model(name, out / "assets" / "analytic" / f"{name}.glb")
    cam = spec["camera"]
    lines = [
        f"# {spec['doc']}",
        "# Made by benchmarks/make_analytic_scenes.py; tests compare against closed forms.",
        f'model = "assets/analytic/{name}.glb"',
        f"size = [{SIZE[0]}, {SIZE[1]}]",
        'effect = "none"',
        'view = "composite"',
        "",
        "[camera]",
        *(f"{k} = {v}" for k, v in cam.items()),
        "",
    ]
    toml = out / f"{name}.toml"
    toml.write_text("\n".join(lines))
    return asset, toml


def main(argv: list[str] | None = None) -> int:
    """Write all analytic scenes."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent.parent / "scenes",
                        help="scenes folder (default: the repository's scenes/)")
    args = parser.parse_args(argv)
    for name in SCENES:
        asset, toml = write_scene(name, args.out)
        print(f"wrote {toml} and {asset}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
