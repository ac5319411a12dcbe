"""A contact sheet: `kurv render` of every model in some folders, tiled into one PNG.

    python -m benchmarks.contact_sheet [FOLDER ...] [-o sheet.png] [--columns 5] [-- RENDER OPTIONS]

Each model file found under the folders (default: scenes/assets, and ../shared/assets when it
exists beside the repository) is rendered by `kurv render MODEL` with no scene file and, unless
options follow ``--``, no option at all, so the sheet shows what a new user sees first; each
tile is labelled with the model's path. A folder holding a model in several formats (glTF-Binary,
glTF, OBJ) is rendered once, from the first of .glb, .gltf, .obj, .ply, .stl. A model kurv
refuses gets a tile with its one-line error. The tests do not use this script.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import tempfile
from pathlib import Path

from PIL import Image, ImageDraw, ImageFont

from kurv.tools.cli import main as kurv

REPO = Path(__file__).resolve().parent.parent
DEFAULT_FOLDERS = (REPO / "scenes" / "assets", REPO.parent / "shared" / "assets")
FORMATS = (".glb", ".gltf", ".obj", ".ply", ".stl")  # preference order within a folder
TILE = (400, 300)  # pixels per model on the sheet
LABEL = 22  # pixels of label under each tile


def find_models(folders: list[Path]) -> list[Path]:
    """One model file per model: per folder tree, the preferred format of each stem."""
    models: dict[tuple[Path, str], Path] = {}
    for folder in folders:
        for path in sorted(folder.rglob("*")):
            if path.suffix.lower() not in FORMATS:
                continue
            # glTF samples keep each format in its own subfolder (glTF-Binary/, glTF/): key by
            # the folder above those, so one model is rendered once.
            parent = path.parent.parent if path.parent.name.startswith("glTF") else path.parent
            key = (parent, path.stem.lower())
            best = models.get(key)
            if best is None or FORMATS.index(path.suffix.lower()) < FORMATS.index(best.suffix):
                models[key] = path
    return sorted(models.values())


def render_tile(model: Path, options: list[str], folder: Path) -> tuple[Image.Image | None, str]:
    """`kurv render MODEL OPTIONS` into `folder`: the image (None on failure) and a note."""
    out = folder / f"{abs(hash(str(model)))}.png"
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        status = kurv(["render", str(model), *options, "-o", str(out)])
    if status != 0 or not out.exists():
        return None, err.getvalue().strip().splitlines()[-1] if err.getvalue() else "failed"
    return Image.open(out).convert("RGB"), ""


def _label(model: Path, folders: list[Path]) -> str:
    for folder in folders:
        if model.is_relative_to(folder):
            return f"{folder.parent.name}/{folder.name}/{model.relative_to(folder)}"
    return str(model)


def make_sheet(models: list[Path], folders: list[Path], options: list[str],
               columns: int) -> Image.Image:
    """Render every model and tile the results, `columns` per row, each with its label."""
    rows = math.ceil(len(models) / columns)
    tw, th = TILE
    sheet = Image.new("RGB", (columns * tw, rows * (th + LABEL)), (255, 255, 255))
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=13)
    with tempfile.TemporaryDirectory() as tmp:
        for i, model in enumerate(models):
            x, y = (i % columns) * tw, (i // columns) * (th + LABEL)
            image, note = render_tile(model, options, Path(tmp))
            if image is not None:
                image.thumbnail(TILE, Image.Resampling.LANCZOS)
                sheet.paste(image, (x + (tw - image.width) // 2, y + (th - image.height) // 2))
            else:
                draw.multiline_text((x + 8, y + 8), _wrap(note, 55), fill=(180, 0, 0), font=font)
            draw.text((x + 4, y + th + 3), _label(model, folders)[-60:], fill=(0, 0, 0),
                      font=font)
            print(f"{i + 1}/{len(models)} {model}" + (f": {note}" if note else ""))
    return sheet


def _wrap(text: str, width: int) -> str:
    return "\n".join(text[i:i + width] for i in range(0, len(text), width))


def main(argv: list[str] | None = None) -> int:
    """Find the models, render them and write the sheet."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folders", nargs="*", type=Path, metavar="FOLDER",
                        help="folders searched for models (default: scenes/assets and "
                        "../shared/assets)")
    parser.add_argument("-o", "--output", type=Path, default=Path("contact-sheet.png"))
    parser.add_argument("--columns", type=int, default=5)
    argv = list(argv) if argv is not None else None
    import sys

    argv = sys.argv[1:] if argv is None else argv
    options: list[str] = []
    if "--" in argv:
        options = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    args = parser.parse_args(argv)
    folders = [f.resolve() for f in (args.folders or DEFAULT_FOLDERS) if f.exists()]
    models = find_models(folders)
    if not models:
        parser.error("no model files found")
    sheet = make_sheet(models, folders, options, args.columns)
    sheet.save(args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
