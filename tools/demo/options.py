"""How `kurv demo` was asked to run: the options, apart from the window and the session (so that
`kurv demo --help` and the argument checks load no GL code)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from kurv.engine.params import Override

WINDOW_BACKENDS = ("glfw", "pyglet", "headless")  # moderngl-window backends the demo runs on


@dataclass
class DemoOptions:
    """How `kurv demo` was asked to run (see tools/demo/__init__.py).

    Attributes:
        scene: the scene file (or model file) to show.
        size: window size in pixels, or None for the scene's size.
        effect: AO effect overriding the scene's, or None.
        view: view overriding the scene's, or None.
        radius: the frame's AO radius overriding the scene's ("auto" or world units), or None.
        camera: ``[camera]`` keys over the scene's (--camera, --orbit, --camera-from-file).
        overrides: ``--set`` values, applied over the scene's parameters (also on reload).
        frames: stop after this many frames (scripted runs), or None to run until closed.
        screenshot: write the last frame (with the panel) here before exiting.
        ui: show the ImGui panel at the start (H shows or hides it).
        vsync: wait for the display's refresh.
        window: moderngl-window backend: "glfw", "pyglet" or "headless".
        shot_dir: where the screenshot button writes its PNG and scene file.
    """

    scene: Path
    size: tuple[int, int] | None = None
    effect: str | None = None
    view: str | None = None
    radius: float | str | None = None
    camera: dict = field(default_factory=dict)
    overrides: list[Override] = field(default_factory=list)
    frames: int | None = None
    screenshot: Path | None = None
    ui: bool = True
    vsync: bool = True
    window: str = "glfw"
    shot_dir: Path = Path("kurv-out")
