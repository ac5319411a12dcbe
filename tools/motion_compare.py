"""AO in motion for `kurv compare --motion`: effects scored frame by frame over a sequence.

A sequence is an orbit of the scene's camera (``orbit:FRAMES[:DEGREES]``, DEGREES per frame
about the camera's up axis through its target, 2 by default) or frames of an animated model's
clip (``clip:FRAMES[:FPS]``, from the scene's pose on, 24 frames per second by default). A
scene that looks through one of the glTF file's cameras (``[camera] from_file``) follows that
camera's node as the clip moves it: the camera path of the file. Every
frame has its own ray-traced reference (cached; the sizes are kept small by default, since each
frame costs the rays of a still). Each variant renders the whole sequence after a cut (a reset
history: frame 0 is what a camera cut shows), and is scored by engine/reference/sequence.py:
MAE per frame and over time, flicker, ghosting after disocclusions and the lag after the cut.
A variant that does not set ``accumulate`` runs twice, without and with temporal accumulation
(labelled ``+acc``), so the table says for each effect what accumulation buys and costs; the
``+acc`` run's lag is measured on its MAE relative to its twin's (the view and the pose change
both alike), and the twin, which has no history, has lag 0.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.table import Table

from kurv.effects import NO_AO
from kurv.engine.config import SETTINGS
from kurv.engine.errors import KurvError
from kurv.engine.params import Override
from kurv.engine.reference.budget import check_rays
from kurv.engine.reference.reference_ao import ReferenceSettings
from kurv.engine.reference.regions import classify
from kurv.engine.reference.sequence import Frame, relative_lag, sequence_scores
from kurv.engine.reference.temporal import orbit_cameras
from kurv.engine.render.offscreen import OffscreenRenderer, Stage
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.comparison import _overrides
from kurv.tools.printing import markup
from kurv.tools.reference import reference_radius, trace_reference
from kurv.tools.variants import Variant

KINDS = ("orbit", "clip")
DEFAULT_STEP = {"orbit": 2.0, "clip": 24.0}  # degrees per frame; frames per second
MAX_FRAMES = 256
DEFAULT_SIZE = (320, 240)  # `kurv compare --motion` without --size: a reference per frame
ACCUMULATED = " +acc"


@dataclass(frozen=True)
class MotionSequence:
    """What moves: ``kind`` orbit (``step`` degrees per frame) or clip (``step`` frames per
    second), ``frames`` frames."""

    kind: str
    frames: int
    step: float

    @classmethod
    def parse(cls, text: str) -> MotionSequence:
        """``orbit:16``, ``orbit:16:3``, ``clip:24``, ``clip:24:30``; KurvError naming
        --motion otherwise."""
        parts = text.strip().split(":")
        if parts[0] not in KINDS or not 2 <= len(parts) <= 3:
            raise KurvError(f"'{text}' is not orbit:FRAMES[:DEGREES] or clip:FRAMES[:FPS]",
                            "--motion")
        try:
            frames = int(parts[1])
            step = float(parts[2]) if len(parts) == 3 else DEFAULT_STEP[parts[0]]
        except ValueError:
            raise KurvError(f"'{text}': FRAMES must be a whole number and the step a number",
                            "--motion") from None
        if not 2 <= frames <= MAX_FRAMES:
            raise KurvError(f"{frames} frames is out of range (2 to {MAX_FRAMES})", "--motion")
        if not math.isfinite(step) or (parts[0] == "clip" and step <= 0) or abs(step) > 90:
            raise KurvError(f"'{text}': the step must be a finite number (degrees up to 90, or "
                            "frames per second above 0)", "--motion")
        return cls(parts[0], frames, step)

    def describe(self) -> str:
        if self.kind == "orbit":
            return f"an orbit of {self.frames} frames, {self.step:g} degrees apart"
        return f"{self.frames} frames of the clip at {self.step:g} frames per second"


@dataclass
class MotionComparison:
    """The sequence, the per-frame references' settings and every variant's scores."""

    scene: str
    size: tuple[int, int]
    sequence: MotionSequence
    settings: ReferenceSettings
    scores: dict[str, dict] = field(default_factory=dict)  # label -> sequence_scores
    errors: dict[str, list[np.ndarray]] = field(default_factory=dict)  # label -> A - R
    scored: list[np.ndarray] = field(default_factory=list)

    def to_json(self) -> dict:
        """The JSON document of `--json`."""
        s = self.settings
        return {"scene": self.scene, "size": list(self.size), "radius": s.radius,
                "spp": s.spp, "weighting": s.weighting,
                "sequence": dataclasses.asdict(self.sequence), "effects": self.scores}


def expand(variants: Sequence[Variant]) -> list[Variant]:
    """Each variant as given and, unless it sets ``accumulate`` (or is ``none``), with it on."""
    out = []
    for v in variants:
        out.append(v)
        if v.effect != NO_AO and not v.sets("accumulate"):
            out.append(Variant(v.name + ACCUMULATED, v.effect,
                               (*v.overrides, Override(v.effect, "accumulate", True))))
    return out


def sequence_views(stage: Stage, sequence: MotionSequence
                   ) -> tuple[int | str | None, list[float], list[Camera]]:
    """The clip, the clip times and the camera of every frame of `sequence` from `stage` (its
    model, its camera and its size)."""
    scene, model, start = stage.scene, stage.model, stage.camera
    clip, t0 = scene.pose(model, None)
    if sequence.kind == "clip" and clip is None:
        clip = 0
    speed = scene.animation.speed if scene.animation is not None else 1.0
    times = [t0 + speed * k / sequence.step for k in range(sequence.frames)]
    if sequence.kind == "orbit":
        return clip, times, orbit_cameras(start, sequence.frames, sequence.step)
    if scene.file_camera is None:
        return clip, times, [start] * sequence.frames
    w, h = stage.size  # the file's camera, where the clip puts its node
    cameras = [scene.resolve_camera(stage.with_pose(clip, t).posed(), w / h) for t in times]
    return clip, times, cameras


def compare_motion(offscreen: OffscreenRenderer, scene: SceneFile, variants: list[Variant],
                   sequence: MotionSequence, *, size: tuple[int, int] | None = None,
                   radius: float | None = None, spp: int = 64, weighting: str = "cosine",
                   overrides: Sequence[Override] = (), workers: int | None = None,
                   cache: bool = True, progress: bool = True) -> MotionComparison:
    """Trace every frame's reference, render every variant's sequence and score it."""
    own = offscreen.stage(scene, size=size, overrides=overrides)  # the scene's effect: its radius
    radius = reference_radius(own, radius)
    settings = ReferenceSettings(radius, spp, weighting)
    settings.check()
    check_rays(own.size, spp, sequence.frames, workers)  # every frame's reference
    variants = expand(variants)
    runs = {v.name: _overrides(v, overrides, radius) for v in variants}
    base = own.with_config(offscreen.check(
        own.config.with_layer([Override(SETTINGS, "effect", NO_AO)]), own.camera, scene.source))
    if sequence.kind == "clip" and base.model.animation is None:
        raise KurvError("--motion clip needs an animated glTF model", scene.source)
    # Every variant's configuration, as a value: its sequence below renders it.
    configs = {v.name: offscreen.check(v.config(base.config, runs[v.name]),
                                       base.camera, scene.source) for v in variants}
    clip, times, cameras = sequence_views(base, sequence)
    # Frame k of the sequence: the model at its time (a clip), seen by its camera.
    stages = [(base.with_pose(clip, times[k]) if sequence.kind == "clip" else base)
              .with_camera(cameras[k]) for k in range(sequence.frames)]
    references = []
    for k, stage in enumerate(stages):
        depth = offscreen.render(stage, ("depth",)).arrays["depth"]
        reference = trace_reference(stage, settings, workers=workers, cache=cache,
                                    progress=progress)
        labels = classify(reference.hits, cameras[k], base.size, radius)
        references.append((reference.ao, reference.hits.mask & (depth > 0) & (labels > 0)))
    result = MotionComparison(scene.name, base.size, sequence, settings,
                              scored=[s for _, s in references])
    for v in variants:
        offscreen.reset_history()  # frame 0 is a cut
        frames = []
        for k, stage in enumerate(stages):
            arrays = offscreen.render(stage.with_config(configs[v.name]),
                                      ("ao", "depth", "motion")).arrays
            ao_ref, scored = references[k]
            frames.append(Frame(arrays["ao"], ao_ref, scored, arrays["depth"], arrays["motion"]))
        result.scores[v.name] = sequence_scores(frames)
        result.errors[v.name] = [f.estimate - f.reference for f in frames]
    for v in variants:  # an accumulating twin's lag, net of the view's and pose's drift
        twin = result.scores.get(v.name.removesuffix(ACCUMULATED))
        if v.name.endswith(ACCUMULATED) and twin is not None:
            scores = result.scores[v.name]
            scores["lag"] = relative_lag(scores["mae"], twin["mae"])
            twin["lag"] = 0  # no history: nothing to fill after the cut
    return result


def motion_table(result: MotionComparison) -> Table:
    """The scores as one rich table, one row per variant."""
    s = result.settings
    table = Table(
        title=f"{markup(result.scene)} {result.size[0]}x{result.size[1]} in motion: "
        f"{result.sequence.describe()} (radius {s.radius:g}, {s.spp} spp per frame)",
        caption="MAE: mean over the frames of each frame's MAE (last: the last frame's); "
        "flicker: RMS change of A at a surface point between frames (after the first 8; no "
        "reference in it); temporal: the same of the error A - reference (its floor: the "
        "reference's noise); ghosting: MAE on pixels disoccluded in the last 4 frames; lag: "
        "frames after the cut until a frame's MAE (an accumulating one's: relative to the same "
        "effect's without accumulation) is within 10 % of the later frames' mean.")
    table.add_column("effect", style="bold", no_wrap=True)
    for column in ("MAE", "last", "flicker", "temporal", "ghosting", "lag"):
        table.add_column(column, justify="right")
    for label, m in result.scores.items():
        table.add_row(markup(label), _fmt(m["mean_mae"]), _fmt(m["mae"][-1]),
                      _fmt(m["flicker"]), _fmt(m["temporal_error"]), _fmt(m["ghosting"]),
                      "-" if m["lag"] is None else str(m["lag"]))
    return table


def write_error_gif(result: MotionComparison, path: Path, frame_ms: float = 125.0) -> Path:
    """An animated GIF of the signed error A - R, one column per variant, one GIF frame per
    frame (blue: too little occlusion, red: too much, ±0.25 at full colour)."""
    from PIL import Image, ImageDraw

    from kurv.effects.colormaps import lookup
    from kurv.engine.output import write_gif

    frames = []
    for k in range(result.sequence.frames):
        tiles = []
        for label in result.scores:
            e = result.errors[label][k]
            rgb = lookup("RdBu_r", np.clip(0.5 + 2.0 * e, 0.0, 1.0))
            rgb[~result.scored[k]] = 0.5
            tile = Image.fromarray((np.clip(rgb, 0, 1) * 255).astype(np.uint8))
            ImageDraw.Draw(tile).text((4, 2), f"{label}  frame {k}", fill=(0, 0, 0))
            tiles.append(np.asarray(tile))
            tiles.append(np.full((e.shape[0], 4, 3), 255, np.uint8))
        frames.append(np.concatenate(tiles[:-1], axis=1))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_gif(path, frames, frame_ms)
    return path


def _fmt(value: float | None) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.4f}"


def report(result: MotionComparison) -> None:
    """Print the table (to stdout, at a width that fits files too)."""
    from rich.console import Console

    Console(width=None if sys.stdout.isatty() else 120).print(motion_table(result))
