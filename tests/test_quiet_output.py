"""What a command prints besides its results (issue 24, items 2 and 4): nothing on stderr for
a clean run, progress bars only on a terminal.

The PyGLM import warning that moderngl-window raises on every demo start is filtered where it
arises (tools/demo/app.py), so a clean demo run prints nothing on stderr; real library
warnings still reach the user (tests/test_reliability.py, the overflow warning).
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from paths import REPO

pytestmark = pytest.mark.gl


def _kurv(*argv: str, cwd=REPO) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "PYTHONWARNINGS")}
    return subprocess.run([sys.executable, "-m", "kurv.tools", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_a_headless_demo_run_prints_nothing_on_stderr():
    run = _kurv("demo", "--frames", "2", "--window", "headless")
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""


def _on_a_terminal(*argv: str, cwd) -> tuple[int, str, str]:
    """Run kurv with stderr on a pseudo-terminal (stdout a pipe); status, stdout and what the
    terminal received."""
    import pty

    master, slave = pty.openpty()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "PYTHONWARNINGS")}
    env.update(TERM="xterm-256color", COLUMNS="120", LINES="40")
    proc = subprocess.Popen([sys.executable, "-m", "kurv.tools", *argv], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    received = bytearray()
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child closed its end
            break
        if not chunk:
            break
        received += chunk
    out = proc.stdout.read()
    status = proc.wait(timeout=300)
    os.close(master)
    return status, out, received.decode("utf-8", "replace")


@pytest.mark.parametrize("argv, shown", [
    (["--turntable", "12", "-o", "turn.gif"], "default: views"),
    (["--turntable", "4", "-o", "views"], "default: views"),
    ([str(REPO / "scenes" / "cesium_man.toml"), "--frames", "6", "-o", "clip"],
     "cesium_man: frames"),
])
def test_turntables_and_sequences_show_progress_on_a_terminal_only(tmp_path, argv, shown):
    args = ["render", "--size", "96x72", *argv]
    status, out, terminal = _on_a_terminal(*args, cwd=tmp_path)
    assert status == 0 and "wrote" in out, terminal
    assert shown in terminal and "/" in terminal.split(shown, 1)[1][:80], terminal
    piped = _kurv(*args, cwd=tmp_path)  # the same command piped: results only
    assert piped.returncode == 0 and piped.stderr == ""
    assert piped.stdout.splitlines()[0].startswith("wrote")


def test_profile_shows_its_round_on_a_terminal_and_prints_tables_of_80_columns(tmp_path):
    # The longest default variant name, and every number of the JSON on the screen too.
    effects = "curvature_ao[pipeline=two_pass],ssao,hbao[directions=4,steps=4]"
    status, out, terminal = _on_a_terminal(
        "profile", str(REPO / "scenes" / "sphere_outside.toml"), "--effects", effects,
        "--frames", "3", "--warmup", "0", "--size", "64x48", "--timer", "fenced",
        "--json", "p.json", cwd=tmp_path)
    assert status == 0, terminal
    assert "profile: " in terminal, terminal  # the bar (which line it shows depends on timing)
    lines = out.splitlines()
    assert max(len(line) for line in lines) <= 80 and "…" not in out
    import json

    doc = json.loads((tmp_path / "p.json").read_text())
    assert list(doc["effects"]) == ["none", *effects.replace(",hbao", ";hbao").replace(
        ",ssao", ";ssao").split(";")]
    # the parameters without effect are marked (engine/params.py Applies)
    assert doc["effects"]["none"]["inapplicable_params"] == ["radius", "blur"]
    assert doc["effects"]["curvature_ao[pipeline=two_pass]"]["inapplicable_params"][:2] == [
        "placement", "normal"]  # the radius scales' (then the area estimator's knobs)
    for name, e in doc["effects"].items():
        rows = [line for line in lines if line.startswith(f"│ {name} ")]
        assert len(rows) == 4, (name, rows)  # the passes table and the three summary tables
        for key in ("ao_cost_ms", "frame_ms", "ao_ms"):
            assert f"{e[key]:.2f}" in out, (name, key)
        assert f"{e['ao_ratio']:.2f}" in out and f"{e['pool_bytes'] / 2**20:.1f}" in out


def test_profile_progress_names_the_variant_and_the_round(gl_context, monkeypatch):
    # What the bar is told, recorded in-process: every warm-up and every round, by variant.
    import contextlib

    import kurv
    import kurv.tools.profile_run as profile

    told: list[tuple[int, str | None]] = []

    @contextlib.contextmanager
    def recording(description, total, *, enabled=None):
        told.append((total, description))
        yield lambda steps=1, description=None: told.append((steps, description))

    monkeypatch.setattr(profile, "progress_bar", recording)
    # A session of its own (its own context): a profile leaves the context's debug groups as
    # issue 22 item 6 describes, which the shared test context must not inherit.
    with kurv.open(REPO / "scenes" / "sphere_outside.toml", size=(32, 24)) as scene:
        scene.render()
        scene.profile(["ssao"], frames=2, warmup=1, timer="fenced", progress=True)
    descriptions = [d for _, d in told if d]
    assert descriptions[0] == "profile: calibrating the timer" and told[0][0] == 2 * (1 + 1 + 2)
    assert descriptions[1:] == ["profile: warming up none", "profile: warming up ssao",
                                "profile: round 1/2, none", "profile: round 1/2, ssao",
                                "profile: round 2/2, none", "profile: round 2/2, ssao"]
    assert sum(steps for steps, d in told[1:] if d is None) == 2 * (1 + 1 + 2)  # every frame
