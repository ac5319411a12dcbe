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
