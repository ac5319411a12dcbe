"""Arguments and paths are checked before the heavy libraries load (issue 24, item 3).

A missing scene or model, an unknown file kind or a bad option is refused with its one line
before trimesh, scipy, embreex, the window libraries or the session (tools/api.py) are
imported: that import chain is what made a missing file take seconds to report. The time
itself is measured in docs/reliability.md (no timed unit tests); here the promise is the
import set, which decides it.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from paths import REPO
from refusal import refused

HEAVY = ("trimesh", "scipy", "embreex", "moderngl_window", "matplotlib", "imgui_bundle",
         "kurv.tools.api", "kurv.engine.scene.scene_file")

_PROBE = """
import contextlib, io, json, sys
from kurv.tools.cli import main
err = io.StringIO()
with contextlib.redirect_stderr(err):
    status = main(sys.argv[1:])
heavy = sorted(m for m in {heavy!r} if m in sys.modules)
print(json.dumps({{"status": status, "stderr": err.getvalue(), "heavy": heavy}}))
"""


def _probe(*argv: str) -> dict:
    run = subprocess.run([sys.executable, "-c", _PROBE.format(heavy=HEAVY), *argv],
                         cwd=REPO, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("command", ["render", "compare", "profile", "demo"])
def test_a_missing_model_is_refused_before_any_heavy_import(tmp_path, command):
    missing = tmp_path / "gone.glb"
    result = _probe(command, str(missing))
    refused(result["status"], result["stderr"], missing, "model file not found")
    assert result["heavy"] == []


@pytest.mark.parametrize("argv, names", [
    (["render", "notes.txt"], ["notes.txt", "not a scene file"]),
    (["render", "missing.toml"], ["missing.toml", "scene file not found"]),
    (["render", "--size", "9x"], ["--size"]),
    (["render", "--effect", "nope"], ["--effect"]),
    (["compare", "--set", "nope.radius=1"], ["nope"]),
])
def test_bad_arguments_are_refused_before_any_heavy_import(argv, names):
    result = _probe(*argv)
    refused(result["status"], result["stderr"], *names)
    assert result["heavy"] == []


def test_several_missing_scenes_are_each_named_before_any_heavy_import(tmp_path):
    a, b = tmp_path / "a.obj", tmp_path / "b.toml"
    result = _probe("render", str(a), str(b))
    assert result["status"] == 2 and result["heavy"] == []
    lines = result["stderr"].splitlines()
    assert lines == [f"kurv: {a}: model file not found", f"kurv: {b}: scene file not found",
                     "kurv: 2 of 2 scenes failed"]
