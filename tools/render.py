"""`kurv render`: render scene files (or model files) headless into PNGs and .npy buffers."""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kurv.effects import pipeline
from kurv.engine.errors import KurvError
from kurv.engine.reference import DEFAULT_SPP
from kurv.tools.options import FrameOptions, add_frame_options, default_scene, parse_frame_options

DEFAULT_OUT_DIR = Path("kurv-out")
MAX_FRAMES = 10_000


REFERENCE = "reference"  # the ray-traced reference AO (tools/reference.py), not a GL buffer




def exportable_buffers() -> list[str]:
    """Buffer names `--aov` accepts: what a frame can hand back, and ``reference``."""
    return [*pipeline().exports, REFERENCE]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv render`."""
    p.description = (
        "Render scene files (.toml) or model files (.glb, .gltf, .obj, .ply) "
        "headless. With no scene, renders the bundled default scene (the Stanford dragon with "
        f"curvature AO) into ./{DEFAULT_OUT_DIR}/. Exit status 0 only if every scene rendered."
    )
    p.add_argument("scenes", nargs="*", metavar="SCENE",
                   help="scene files or model files (default: the bundled dragon scene)")
    p.add_argument("-o", "--output", metavar="PATH",
                   help="output PNG (one scene) or folder (any number of scenes); default: the "
                   f"scene's 'output' key, else ./{DEFAULT_OUT_DIR}/NAME.png")
    add_frame_options(p)
    p.add_argument(
        "--aov", metavar="NAME=PATH.npy", action="append", default=[],
        help="also write buffer NAME as a float32 .npy array (repeatable): "
        + ", ".join(exportable_buffers())
        + "; with several scenes PATH must contain {scene}, replaced by each scene's name")
    p.add_argument("--time", type=float, metavar="T",
                   help="pose an animated glTF model at T seconds of its clip (the scene's "
                   "[animation] clip, else the first); default: the scene's [animation] time, "
                   "else the rest pose")
    p.add_argument("--frames", type=int, metavar="N",
                   help=f"render N frames of the animation (1 to {MAX_FRAMES}) into the folder "
                   "-o names, as NAME_0000.png, NAME_0001.png, ..., or into -o NAME.gif")
    p.add_argument("--fps", type=float, default=24.0, metavar="F",
                   help="frames per second of --frames (default 24): frame i is at "
                   "time + speed * i / F")
    p.add_argument("--reference-radius", type=float, metavar="R",
                   help="ray length of --aov reference, world units (default: the AO effect's "
                   "radius, else 5%% of the model's bounding radius)")
    p.add_argument("--reference-spp", type=int, default=DEFAULT_SPP, metavar="N",
                   help=f"rays per pixel of --aov reference (default {DEFAULT_SPP})")
    p.add_argument("--no-legend", dest="legend", action="store_false",
                   help="no colour bar in the PNG of a colour-mapped view (depth, curvature)")


@dataclass(frozen=True)
class _Aov:
    name: str
    path: str

    def path_for(self, scene_name: str) -> Path:
        return Path(self.path.replace("{scene}", scene_name))


def _parse_aovs(texts: list[str], several: bool) -> list[_Aov]:
    known = exportable_buffers()
    aovs = []
    for text in texts:
        name, sep, path = text.partition("=")
        name, path = name.strip(), path.strip()
        if not sep or not name or not path:
            raise KurvError(f"'{text}' is not of the form NAME=PATH.npy", "--aov")
        if name not in known:
            raise KurvError(f"unknown buffer '{name}' (known: {', '.join(known)})", "--aov")
        if not path.endswith(".npy"):
            raise KurvError(f"'{path}' must end with .npy", "--aov")
        if several and "{scene}" not in path:
            raise KurvError(f"'{path}' must contain {{scene}} when rendering several scenes",
                            "--aov")
        aovs.append(_Aov(name, path))
    return aovs


def _output_path(scene: Any, output: str | None, several: bool) -> Path:
    if output is None:
        return scene.output or DEFAULT_OUT_DIR / f"{scene.name}.png"
    out = Path(output)
    if out.suffix.lower() == ".png" and not several:
        return out
    return out / f"{scene.name}.png"


def run(args: argparse.Namespace) -> int:
    """Render every scene; report bad ones as one line each and go on with the rest."""
    paths = [Path(s) for s in args.scenes] or [default_scene()]
    several = len(paths) > 1
    if several and args.output and Path(args.output).suffix.lower() == ".png":
        raise KurvError("give a folder, not a .png file, when rendering several scenes", "-o")
    options = parse_frame_options(args)
    aovs = _parse_aovs(args.aov, several)
    timing = _parse_timing(args)

    from rich.progress import Progress

    from kurv.engine.render.offscreen import OffscreenRenderer  # GL once the arguments are fine

    failures = 0
    with OffscreenRenderer(pipeline()) as renderer, \
            Progress(transient=True, disable=not several) as progress:
        task = progress.add_task("rendering", total=len(paths))
        for path in paths:
            try:
                written = _render_one(renderer, path, args.output, several, options, aovs,
                                      reference_options(args, several), timing,
                                      legend=getattr(args, "legend", True))
                for w in written:
                    print(f"wrote {w}")
            except KurvError as err:
                failures += 1
                print(f"kurv: {err}", file=sys.stderr)
            progress.advance(task)
    if several and failures:
        print(f"kurv: {failures} of {len(paths)} scenes failed", file=sys.stderr)
    return 2 if failures else 0


def reference_options(args: argparse.Namespace, several: bool) -> dict:
    """How `--aov reference` is traced: radius (None: the rule of tools/reference.py), spp and
    whether to show a progress bar (not inside the several-scenes bar)."""
    return {"radius": args.reference_radius, "spp": args.reference_spp,
            "progress": sys.stderr.isatty() and not several}


@dataclass(frozen=True)
class _Timing:
    time: float | None = None
    frames: int | None = None
    fps: float = 24.0


def _parse_timing(args: argparse.Namespace) -> _Timing:
    import math

    time, frames, fps = args.time, args.frames, args.fps
    if time is not None and not (math.isfinite(time) and time >= 0):
        raise KurvError(f"{time!r} must be a time in seconds, 0 or more", "--time")
    if frames is not None:
        if not 1 <= frames <= MAX_FRAMES:
            raise KurvError(f"{frames} is out of range (1 to {MAX_FRAMES} frames)", "--frames")
        if not (math.isfinite(fps) and 0 < fps <= 1000):
            raise KurvError(f"{fps!r} is out of range (more than 0, up to 1000)", "--fps")
        if not args.output or Path(args.output).suffix.lower() == ".png":
            raise KurvError("a frame sequence needs -o FOLDER (it writes NAME_0000.png, ...) "
                            "or -o NAME.gif", "--frames")
        if args.aov:
            raise KurvError("--aov cannot be combined with --frames", "--frames")
    return _Timing(time, frames, fps)


def _render_frames(renderer, scene, output: str | None, timing: _Timing) -> list[Path]:
    """A numbered sequence: frame i at time + speed * i / fps of the scene's clip."""
    from kurv.engine.output import write_png

    assert output is not None and timing.frames is not None  # _parse_timing checked both
    folder = Path(output)
    model = renderer.load_model(scene.model)
    if model.animation is None:
        raise KurvError("--frames needs an animated glTF model", scene.source)
    _, start = scene.pose(model, timing.time)
    speed = scene.animation.speed if scene.animation is not None else 1.0
    if folder.suffix.lower() == ".gif":  # an animated GIF (Pillow), written when complete
        from PIL import Image

        from kurv.engine.output import atomic_path

        frames = []
        for i in range(timing.frames):
            renderer.set_time(scene, start + speed * i / timing.fps)
            frames.append(Image.fromarray(renderer.render().image))
        with atomic_path(folder) as tmp:
            frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:],
                           duration=round(1000 / timing.fps), loop=0)
        return [folder]
    written = []
    for i in range(timing.frames):
        renderer.set_time(scene, start + speed * i / timing.fps)
        target = folder / f"{scene.name}_{i:04d}.png"
        write_png(target, renderer.render().image)
        written.append(target)
    return written


def _render_one(renderer, path: Path, output: str | None, several: bool, options: FrameOptions,
                aovs: list[_Aov], reference: dict, timing: _Timing = _Timing(),
                legend: bool = True) -> list[Path]:
    from kurv.engine.output import write_npy, write_png
    from kurv.engine.reference.reference_ao import ReferenceSettings
    from kurv.engine.scene.scene_file import SceneFile

    scene = SceneFile.load(path, pipeline())
    renderer.configure(scene, overrides=options.overrides, time=timing.time, **options.settings)
    for warning in renderer.load_model(scene.model).warnings:
        print(f"kurv: warning: {scene.model}: {warning}", file=sys.stderr)
    if timing.frames is not None:
        return _render_frames(renderer, scene, output, timing)
    result = renderer.render(exports=[a.name for a in aovs if a.name != REFERENCE])
    if any(a.name == REFERENCE for a in aovs):
        from kurv.tools.reference import reference_radius, trace_reference

        settings = ReferenceSettings(reference_radius(renderer, reference["radius"]),
                                     reference["spp"])
        result.arrays[REFERENCE] = trace_reference(renderer, settings,
                                                   progress=reference["progress"]).ao
    image = result.image
    if legend:
        from kurv.tools.legend import with_legend

        image = with_legend(renderer, image)  # the colour bar of a depth or curvature view
    png = _output_path(scene, output, several)
    written = []
    for aov in aovs:  # everything is rendered before anything is written
        target = aov.path_for(scene.name)
        write_npy(target, result.arrays[aov.name])
        written.append(target)
    write_png(png, image)
    written.append(png)
    return written
