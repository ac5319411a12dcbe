"""`kurv demo`: the interactive window with the orbit camera, the ImGui panel and the profiler."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from kurv.engine.errors import KurvError
from kurv.tools.demo.options import WINDOW_BACKENDS, DemoOptions
from kurv.tools.options import (
    add_frame_options,
    default_scene,
    parse_frame_options,
    scene_argument,
)

DEFAULT_SHOT_DIR = Path("kurv-out")
SCREENSHOT_FRAMES = 5  # frames before a --screenshot without --frames (the panel lays out)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv demo`."""
    p.description = (
        "Open a window showing a scene file (or model file) with the AO effect, "
        "view and parameters live in an ImGui panel, and the per-pass profiler. With no scene, "
        "shows the bundled default scene. Needs a display: without one, use 'kurv render', or "
        "run under Xvfb (xvfb-run kurv demo). Scripted runs (--frames, --screenshot) render a "
        "number of frames, write the last one and exit."
    )
    p.add_argument("scene", nargs="?", metavar="SCENE",
                   help="scene file or model file (default: the bundled dragon scene)")
    p.add_argument("--frames", type=int, metavar="N",
                   help="render N frames, then exit (scripted runs)")
    p.add_argument("--screenshot", metavar="PATH.png",
                   help="write the last frame, panel included, to PATH.png, print 'wrote PATH' "
                   f"and exit (after --frames frames, default {SCREENSHOT_FRAMES})")
    p.add_argument("--no-ui", dest="ui", action="store_false",
                   help="start with the ImGui panel hidden (H shows it)")
    p.add_argument("--no-vsync", dest="vsync", action="store_false",
                   help="do not wait for the display's refresh (also a panel switch)")
    p.add_argument("--window", choices=WINDOW_BACKENDS, default="glfw",
                   help="window backend (default glfw; 'headless' renders offscreen through EGL, "
                   "for scripted screenshots without a display)")
    p.add_argument("--shot-dir", metavar="DIR", default=str(DEFAULT_SHOT_DIR),
                   help="where the screenshot button (P) writes its PNG and scene file "
                   f"(default ./{DEFAULT_SHOT_DIR})")
    add_frame_options(p)


def options_from_args(args: argparse.Namespace) -> DemoOptions:
    """Check the arguments and build the DemoOptions (no window is opened)."""
    scene = scene_argument(args.scene)
    frame = parse_frame_options(args)
    if args.frames is not None and args.frames < 1:
        raise KurvError(f"{args.frames} is not a positive number of frames", "--frames")
    screenshot = Path(args.screenshot) if args.screenshot else None
    if screenshot is not None and screenshot.suffix.lower() != ".png":
        raise KurvError(f"'{screenshot}' must be a .png file", "--screenshot")
    frames = args.frames
    if screenshot is not None and frames is None:
        frames = SCREENSHOT_FRAMES
    if args.window == "headless" and frames is None:
        raise KurvError("a headless window cannot be closed: give --frames or --screenshot",
                        "--window")
    return DemoOptions(scene=scene or default_scene(),
                       size=frame.settings.get("size"), effect=frame.settings.get("effect"),
                       view=frame.settings.get("view"), radius=frame.settings.get("radius"),
                       camera=frame.camera, overrides=list(frame.overrides),
                       frames=frames,
                       screenshot=screenshot, ui=args.ui, vsync=args.vsync, window=args.window,
                       shot_dir=Path(args.shot_dir))


def display_problem(window: str) -> str | None:
    """Why no window can open here (no X or Wayland display on Linux), or None."""
    if window == "headless" or not sys.platform.startswith("linux"):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("no display to open a window on (DISPLAY is not set): use 'kurv render' for "
            "headless images, 'kurv demo --window headless --screenshot PATH.png' for a "
            "scripted frame of the demo, or run it under Xvfb, e.g. xvfb-run -s '-screen 0 "
            "1600x1200x24' kurv demo")


def run(args: argparse.Namespace) -> int:
    """Open the demo window and run it until it is closed (or the frames are done)."""
    options = options_from_args(args)
    problem = display_problem(options.window)
    if problem:
        raise KurvError(problem)
    from kurv.tools.demo.app import run_demo  # window libraries only once there can be a window

    return run_demo(options)
