"""`kurv` in a fresh process with its own peak memory (tests/test_reliability.py and
tests/test_request_limits.py).

The peak is the child's VmHWM, read as it exits: RUSAGE_CHILDREN's ru_maxrss would count the
memory of the pytest process it was forked from (Linux carries the parent's peak over the
exec), so it grew with whatever tests ran before.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from paths import REPO

# Runs `kurv` and, at its exit, writes its own peak resident memory (VmHWM, KiB) to argv[1].
_LAUNCHER = """
import atexit, runpy, sys
report = sys.argv.pop(1)
def peak():
    with open('/proc/self/status') as status, open(report, 'w') as out:
        out.write(next(line.split()[1] for line in status if line.startswith('VmHWM:')))
atexit.register(peak)
runpy.run_module('kurv.tools.cli', run_name='__main__')
"""


def run_kurv(*args, timeout=120, **kwargs):
    """`kurv ARGS` in a fresh process: (completed process, its own peak resident MiB, seconds)."""
    with tempfile.TemporaryDirectory() as folder:
        report = Path(folder) / "peak"
        start = time.monotonic()
        proc = subprocess.run([sys.executable, "-c", _LAUNCHER, str(report), *map(str, args)],
                              cwd=REPO, capture_output=True, text=True, timeout=timeout,
                              **kwargs)
        return proc, int(report.read_text()) / 1024, time.monotonic() - start
