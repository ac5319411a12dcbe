"""`kurv render`: render scene files (or model files) headless into PNGs and .npy buffers."""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kurv.effects import pipeline
from kurv.engine.errors import MAX_QUOTED_CHARS, KurvError, named_as, printable, say, working_on
from kurv.engine.reference import DEFAULT_SPP
from kurv.tools.options import (
    TURNTABLE_SECONDS,
    add_frame_options,
    default_scene,
    parse_frame_options,
)

DEFAULT_OUT_DIR = Path("kurv-out")
MAX_FRAMES = 10_000
REFERENCE = "reference"  # the ray-traced reference AO (tools/reference.py), not a GL buffer
MAX_TURNTABLE = 3600  # views of --turntable (one every 0.1 degree)
MOVIE_SUFFIXES = (".gif", ".mp4")  # -o NAME.gif or NAME.mp4: one file holds every frame
# The API's names of what the command line's options give (errors name the option).
OPTION_NAMES = {"spp": "--reference-spp", "reference_radius": "--reference-radius",
                "size": "--size"}


def exportable_buffers() -> list[str]:
    """Buffer names `--aov` accepts: what a frame can hand back, and ``reference``."""
    return [*pipeline().exports, REFERENCE]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv render`."""
    from kurv.engine.scene.formats import supported_suffixes

    p.description = (
        "Render scene files (.toml) or model files ("
        + ", ".join(sorted(supported_suffixes())) + ") headless. With no scene, renders the "
        "bundled default scene (the Stanford dragon with curvature AO) into "
        f"./{DEFAULT_OUT_DIR}/. Exit status 0 only if every scene rendered."
    )
    p.add_argument("scenes", nargs="*", metavar="SCENE",
                   help="scene files or model files (default: the bundled dragon scene)")
    p.add_argument("-o", "--output", metavar="PATH",
                   help="output PNG (one scene) or folder (any number of scenes), or with "
                   "--turntable and --frames NAME.gif or NAME.mp4; default: the scene's 'output' "
                   f"key, else ./{DEFAULT_OUT_DIR}/NAME.png")
    add_frame_options(p)
    p.add_argument(
        "--aov", metavar="NAME=PATH.npy", action="append", default=[],
        help="also write buffer NAME as a float32 .npy array (repeatable): "
        + ", ".join(exportable_buffers())
        + "; with several scenes PATH must contain {scene}, replaced by each scene's name")
    p.add_argument("--turntable", type=int, metavar="N",
                   help="render N views one turn around the model (about the camera's up axis "
                   f"through its target) into the folder -o names (default ./{DEFAULT_OUT_DIR}/)"
                   f" as NAME_0000.png, ..., or into -o NAME.gif or NAME.mp4 (one turn in "
                   f"{TURNTABLE_SECONDS} s; MP4 needs the video extra)")
    p.add_argument("--time", type=float, metavar="T",
                   help="pose an animated glTF model at T seconds of its clip (the scene's "
                   "[animation] clip, else the first); default: the scene's [animation] time, "
                   "else the rest pose")
    p.add_argument("--frames", type=int, metavar="N",
                   help=f"render N frames of the animation (1 to {MAX_FRAMES}) into the folder "
                   "-o names, as NAME_0000.png, NAME_0001.png, ..., or into -o NAME.gif or "
                   "NAME.mp4 (the video extra)")
    p.add_argument("--fps", type=float, default=24.0, metavar="F",
                   help="frames per second of --frames (default 24): frame i is at "
                   "time + speed * i / F; --aov motion runs from the frame 1 / F earlier")
    p.add_argument("--reference-radius", type=float, metavar="R",
                   help="ray length of --aov reference, world units (default: the radius the "
                   "AO effect runs with)")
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
    _check_file_names(args)
    if several and args.output and Path(args.output).suffix.lower() == ".png":
        raise KurvError("give a folder, not a .png file, when rendering several scenes", "-o")
    options = parse_frame_options(args)
    aovs = _parse_aovs(args.aov, several)
    timing = _parse_timing(args)
    turntable = _parse_turntable(args, several)
    if not _any_scene_there(paths):  # said before GL, trimesh and the models are imported
        return 2

    from kurv.tools.api import Session  # GL once the arguments are fine
    from kurv.tools.progress import progress_bar, shows_progress

    failures = 0
    inner = shows_progress() and not several  # one bar at a time: the scenes', or the views'
    with Session() as session, progress_bar("scenes", len(paths),
                                            enabled=several and shows_progress()) as advance:
        session.set(time=timing.time, **options.session_args())
        for path in paths:
            try:
                with working_on(path), named_as(OPTION_NAMES):
                    session.open(path)
                    if turntable is not None:
                        _warn_if_the_camera_sees_nothing(session)
                        written = _render_turntable(session, args.output, turntable, inner)
                    elif timing.frames is not None:
                        _warn_if_the_camera_sees_nothing(session)
                        written = _render_frames(session, args.output, timing, inner)
                    else:  # warns from the frame's depth buffer, which knows exactly
                        if any(a.name == "motion" for a in aovs):
                            session.previous_frame(args.fps)  # what the motion runs from
                        written = _render_one(session, args.output, several, aovs,
                                              reference_options(args, several),
                                              legend=getattr(args, "legend", True))
                for w, note in written:  # a scene file may name it: no terminal controls
                    say(f"wrote {w}" + (f" ({note})" if note else ""))
            except KurvError as err:
                failures += 1
                say(f"kurv: {err}", stderr=True)
            advance()
    if several and failures:
        say(f"kurv: {failures} of {len(paths)} scenes failed", stderr=True)
    return 2 if failures else 0


def _check_file_names(args: argparse.Namespace) -> None:
    """An output named like a file but ending with '/' (``-o x.png/``) is a folder's name:
    refused, before anything renders (Path() would drop the slash and write the file)."""
    for text, option in [(args.output, "-o"), *((a.partition("=")[2], "--aov") for a in args.aov)]:
        if text and text.rstrip().endswith("/") and \
                Path(text).suffix.lower() in (".png", ".gif", ".npy"):
            raise KurvError(f"'{text}' ends with '/', a folder's name, but names a "
                            f"{Path(text).suffix} file; drop the '/' (or name a folder)", option)


def _any_scene_there(paths: list[Path]) -> bool:
    """Whether any of `paths` may render; when none can (each missing or of an unknown kind),
    each has had its one line. Light: the paths are checked before the renderer is imported."""
    from kurv.engine.scene.formats import check_scene_path

    problems = []
    for path in paths:
        try:
            check_scene_path(path)
        except KurvError as err:
            problems.append(err)
    if len(problems) < len(paths):
        return True  # the render loop reports the bad ones in their turn
    for problem in problems:
        say(f"kurv: {problem}", stderr=True)
    if len(paths) > 1:
        say(f"kurv: {len(paths)} of {len(paths)} scenes failed", stderr=True)
    return False


def _sees_model(session) -> bool:
    """Whether the camera may see any of the model's bounding box (a test before rendering)."""
    stage = session.stage
    w, h = stage.size
    return stage.camera.sees_box(stage.posed().bounds, w / h)


def _warn_if_the_camera_sees_nothing(session) -> None:
    """One warning line when the model's box lies wholly outside the view (an empty picture)."""
    if not _sees_model(session):
        say(f"kurv: warning: {_empty_picture(session)}", stderr=True)


def _blended_in_view(session) -> bool:
    """Whether a vertex of the model's alpha BLEND surfaces projects into the picture: they are
    drawn after the G-buffer, so the depth buffer (0 where no opaque surface was drawn) does not
    see them (a model of glass alone covers pixels with an empty depth buffer)."""
    import numpy as np

    stage = session.stage
    blended = [b.vertices[:, :3] for b in stage.posed().batches if b.blend]
    if not blended:
        return False
    w, h = stage.size
    camera = stage.camera
    points = np.concatenate(blended).astype(np.float64)
    with np.errstate(all="ignore"):
        clip = (np.c_[points, np.ones(len(points))]
                @ (camera.projection64(w / h) @ camera.view_matrix64()).T)
    inside = (clip[:, 3] > 0) & np.all(np.abs(clip[:, :3]) <= clip[:, 3:4], axis=1)
    return bool(inside.any())


def _empty_picture(session) -> KurvError:
    """The warning (one line) for a picture in which the model covers no pixel, with why."""
    why = ("the camera sees none of the model" if not _sees_model(session) else
           "the model covers no pixel (too small, too far or edge-on to be seen)")
    return KurvError(f"{why}: the picture shows only the background", session.scene.source)


def _make_folders(targets: list[Path]) -> None:
    """Make the folders `targets` go into, saying which ones had to be made."""
    from kurv.engine.output import make_folder

    for folder in dict.fromkeys(Path(t).parent for t in targets):
        if make_folder(folder):
            say(f"made folder {folder}")


def reference_options(args: argparse.Namespace, several: bool) -> dict:
    """How `--aov reference` is traced: ray length (None: the effect's radius), spp and
    whether to show a progress bar (not inside the several-scenes bar)."""
    return {"reference_radius": args.reference_radius, "spp": args.reference_spp,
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
                            "or -o NAME.gif or NAME.mp4", "--frames")
        if args.aov:
            raise KurvError("--aov cannot be combined with --frames", "--frames")
        _check_movie(Path(args.output))
    return _Timing(time, frames, fps)


def _check_movie(out: Path) -> None:
    """-o NAME.mp4 without the video extra: refused before anything renders."""
    if out.suffix.lower() == ".mp4":
        from kurv.engine.output import video_problem

        problem = video_problem()
        if problem:
            raise KurvError(problem, "-o")


def _render_frames(session, output: str | None, timing: _Timing,
                   progress: bool) -> list[tuple[Path, str]]:
    """A numbered sequence: frame i at time + speed * i / fps of the scene's clip."""
    assert output is not None and timing.frames is not None  # _parse_timing checked both
    return _write_shots(session.animation_shots(timing.frames, timing.fps), Path(output),
                        session.scene.name, timing.frames, "frames", 1000 / timing.fps,
                        progress)


def _write_shots(shots, out: Path, name: str, count: int, unit: str, frame_ms: float,
                 progress: bool) -> list[tuple[Path, str]]:
    """Shots as one animated GIF or MP4 at `out`, or as NAME_0000.png, ... in the folder
    `out`, each written as it is rendered (memory holds a frame or two, whatever the count; a GIF
    or MP4 appears complete or not at all); a progress bar when `progress`. What was written,
    with a note."""
    from kurv.engine.output import write_gif, write_mp4, write_png
    from kurv.tools.progress import tracked

    shots = tracked(shots, f"{printable(name, MAX_QUOTED_CHARS)}: {unit}", count, enabled=progress)
    first: list = []  # the first shot, for the note (its camera, effect and radius)

    def images():
        for shot in shots:
            if not first:
                first.append(shot)
            yield shot.image.array

    suffix = out.suffix.lower()
    if suffix in MOVIE_SUFFIXES:
        _make_folders([out])
        if suffix == ".gif":
            write_gif(out, images(), frame_ms)
        else:
            write_mp4(out, images(), 1000 / frame_ms)
        return [(out, f"{count} {unit}, {first[0].describe()}")]
    written = []
    for i, shot in enumerate(shots):
        target = out / f"{name}_{i:04d}.png"
        _make_folders([target])
        write_png(target, shot.image.array)
        written.append((target, shot.describe() if i == 0 else ""))
    return written


def _parse_turntable(args: argparse.Namespace, several: bool) -> int | None:
    """--turntable N: checked with the outputs it writes; None when not given."""
    views = args.turntable
    if views is None:
        return None
    if args.frames is not None:
        raise KurvError("--frames cannot be combined with --turntable", "--turntable")
    if not 1 <= views <= MAX_TURNTABLE:
        raise KurvError(f"{views} is out of range (1 to {MAX_TURNTABLE} views)", "--turntable")
    if args.aov:
        raise KurvError("--aov cannot be combined with --turntable", "--turntable")
    out = Path(args.output) if args.output else None
    if out is not None and out.suffix.lower() == ".png":
        raise KurvError("a turntable writes several images: give -o FOLDER (NAME_0000.png, "
                        "...) or -o NAME.gif or NAME.mp4", "--turntable")
    if out is not None and out.suffix.lower() in MOVIE_SUFFIXES and several:
        raise KurvError(f"one {out.suffix.lower()[1:].upper()} holds one scene: give a folder "
                        "when rendering several scenes", "-o")
    if out is not None:
        _check_movie(out)
    return views


def _render_turntable(session, output: str | None, views: int,
                      progress: bool) -> list[tuple[Path, str]]:
    """N views around the model: NAME_0000.png ... in a folder, or one animated GIF or MP4."""
    out = Path(output) if output else DEFAULT_OUT_DIR
    return _write_shots(session.turntable_shots(views), out, session.scene.name, views,
                        "views", TURNTABLE_SECONDS * 1000 / views, progress)


def _render_one(session, output: str | None, several: bool, aovs: list[_Aov],
                reference: dict, legend: bool = True) -> list[tuple[Path, str]]:
    from kurv.engine.output import OutputBatch, write_npy, write_png

    scene = session.scene
    names = list(dict.fromkeys(a.name for a in aovs))
    shot = session.shot(*names, *([] if "depth" in names else ["depth"]), **reference)
    if not shot.arrays["depth"].any() and not _blended_in_view(session):
        say(f"kurv: warning: {_empty_picture(session)}", stderr=True)
    image = shot.image.array
    if legend:
        from kurv.tools.legend import with_legend

        # the colour bar of depth or curvature
        image = with_legend(session.offscreen, session.stage, image)
    png = _output_path(scene, output, several)
    targets = [aov.path_for(scene.name) for aov in aovs]
    _make_folders([*targets, png])
    # A scene file's own output is written inside its folder, checked on the folder handle the
    # file is written through (engine/output.py), not only when the scene file was read.
    within = scene.path.parent if output is None and scene.output is not None else None
    written = []
    with OutputBatch() as batch:  # all rendered before any is written; all or none in place
        for aov, target in zip(aovs, targets, strict=True):
            write_npy(target, shot.arrays[aov.name], batch=batch)
            written.append((target, ""))
        write_png(png, image, within=within, batch=batch)
        written.append((png, shot.describe()))
    return written
