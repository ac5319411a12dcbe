"""Soak (issue 15 item 5): 2,000 frames switching effect, view, parameters and size every few
frames leak nothing: GL objects, resident memory and the texture pool stay bounded.

Headless through the OffscreenRenderer, and in the demo's own window under Xvfb (tests/soak.py
run as a script). Bounded means: after a warm-up in which every shader variant and size has
been seen, no GL object is ever dropped without a release, the number of live GL objects and
the pool's textures in the second half never exceed what the first half (with the warm-up)
reached, and resident memory grows by less than `RSS_SLACK_MIB` over the second half.
Marked slow (CI runs them).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from paths import REPO, SCENES
from soak import WARM_UP, Switcher, Usage

FRAMES = 2000
SEEDS = (11, 20260101)  # the second was not used while writing the test
RSS_SLACK_MIB = 48  # allocator noise over 800 frames; a leak of one texture a switch is more
VARIANT_SLACK = 8  # programs of shader variants first seen in the second half


def _assert_bounded(usage: Usage) -> None:
    middle = WARM_UP + (FRAMES - WARM_UP) // 2
    frames = usage.column(0, after=0)
    assert np.count_nonzero(frames >= WARM_UP) >= 10, usage.samples
    before, second = frames < middle, frames >= middle  # before: the warm-up included
    objects, leaked = usage.column(1, after=0), usage.column(2, after=0)
    rss, textures, pool_bytes = (usage.column(i, after=0) for i in (3, 4, 5))
    assert leaked.max() == 0, usage.samples  # nothing dropped without a release
    # A shader variant seen for the first time late adds a program or two; a leak adds one
    # object (or more) per switch, hundreds over the second half.
    assert objects[second].max() <= objects[before].max() + VARIANT_SLACK, usage.samples
    assert textures[second].max() <= textures[before].max(), usage.samples
    assert pool_bytes.max() < 64 << 20, usage.samples  # a few frames' worth at <= 128x96
    assert rss[second].max() - rss[second].min() < RSS_SLACK_MIB, usage.samples


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_two_thousand_headless_frames_stay_bounded(gl_context, seed):
    from kurv.effects import pipeline
    from kurv.engine.params import Override
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.engine.scene.scene_file import SceneFile

    mode = gl_context.gc_mode
    gl_context.gc_mode = "context_gc"  # a wrapper dropped unreleased is queued, not leaked
    try:
        with OffscreenRenderer(pipeline(), gl_context) as renderer:
            scene = SceneFile.load(SCENES / "box_corner.toml", pipeline())
            switcher, usage = Switcher(pipeline(), seed), Usage()
            for frame in range(FRAMES):
                step = switcher.next(frame)
                if step is not None:
                    effect, view, overrides, size = step
                    renderer.configure(scene, overrides=[Override.parse(t) for t in overrides],
                                       effect=effect, view=view, size=size)
                renderer.render()
                if frame % 50 == 49:
                    usage.sample(frame + 1, gl_context, renderer.renderer.pool)
        _assert_bounded(usage)
    finally:
        gl_context.objects.clear()
        gl_context.gc_mode = mode


@pytest.fixture(scope="module")
def xvfb():
    """A private X server; yields its DISPLAY value."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write), "-screen", "0", "1024x768x24",
                             "-nolisten", "tcp"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=10)


@pytest.mark.slow
def test_two_thousand_demo_frames_under_xvfb_stay_bounded(xvfb):
    env = {**os.environ, "DISPLAY": xvfb}
    env.pop("MODERNGL_WINDOW", None)
    run = subprocess.run([sys.executable, str(REPO / "tests" / "soak.py"),
                          str(SCENES / "box_corner.toml"), str(FRAMES), str(SEEDS[1])],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    usage = Usage([tuple(s) for s in json.loads(run.stdout.strip().splitlines()[-1])["samples"]])
    _assert_bounded(usage)
