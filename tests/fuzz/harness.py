"""Running fuzz cases through ``kurv render`` and classifying how each one ended.

Isolation: every case runs in its own process, with its own time-out, memory watch, working
folder and captured stdout and stderr, so a hang, a crash or a leak ends that case alone. Two
ways to start that process (`MODES`):

* ``fork`` (the default of `run_many`): each worker imports what ``kurv render`` needs once
  (numpy, trimesh, Pillow, moderngl, scipy, matplotlib, kurv's subcommands: about 1.5 s), then
  forks a child per case, which calls the ``kurv`` console script's entry point with the case's
  arguments. No GL context exists before the fork (each child makes its own), and the child ends
  with ``os._exit``: the status, stdout and stderr are those a real ``kurv`` process would give
  (Python's exit status 1 and traceback for an uncaught exception). A case costs about 0.2 to
  0.5 s instead of 2 s.
* ``subprocess``: the installed ``kurv`` script itself, for replaying a case exactly as a user
  would run it (and for checking that the fork mode agrees).

Both find kurv through its console-script entry point, so the harness works on any layout of
the package.

Outcomes (`classify`), OK first: ``rendered`` (exit 0, a valid PNG, nothing on
stderr but ``kurv: warning`` lines of kurv's own), ``clean_error`` (exit 2, exactly one stderr line
that starts with ``kurv:`` and names a file of the case, no output file, no temporary file).
Failures: ``timeout``, ``memory`` (peak resident memory over `MEMORY_LIMIT_MIB`, or over
`REFUSAL_MEMORY_MIB` for a refusal), ``crash``
(killed by a signal), ``traceback``, ``internal_error`` (the last-resort catch, exit 70),
``exit_1``, ``bad_exit`` (any other status), ``noisy_error`` (exit 2 but not one line),
``unnamed_error`` (one line that names no file of the case), ``noisy_render`` (exit 0 with
other stderr lines), ``no_output`` (exit 0 without a valid PNG), ``output_left`` (an error that
left an output or a temporary file behind).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from .mutations import build_case, draw_case

MODES = ("fork", "subprocess")
TIMEOUT_S = 30.0  # per case; kurv must refuse or render any case well within this
# Peak resident memory of the process, imports (about 200 MiB) included: a render may take
# 2 GiB (a model of a few million vertices: the reader needs several hundred bytes a vertex
# while it flattens the scene), a refusal a few hundred MiB.
MEMORY_LIMIT_MIB = 2048
REFUSAL_MEMORY_MIB = 640
KILL_MIB = 3072  # the watch kills a case at this resident size (protects a shared machine)
ADDRESS_SPACE_GIB = 8  # RLIMIT_AS of a case (llvmpipe reserves about 1 GiB of address space)
INTERNAL_ERROR_STATUS = 70  # sysexits' EX_SOFTWARE: kurv's last-resort catch
OK_OUTCOMES = ("rendered", "clean_error")
FAILURES = ("timeout", "memory", "crash", "traceback", "internal_error", "exit_1", "bad_exit",
            "noisy_error", "unnamed_error", "noisy_render", "no_output", "output_left")
OUTPUT = "out.png"

# Modules a render imports, loaded once per worker before forking (only an optimisation: a
# child imports whatever is missing itself).
_WARM_MODULES = ("numpy", "scipy.stats", "scipy.spatial", "trimesh", "PIL.Image",
                 "PIL.PngImagePlugin", "PIL.JpegImagePlugin", "moderngl", "glcontext",
                 "matplotlib.figure", "rich.progress", "tomllib", "tomli_w",
                 "embreex.rtcore_scene", "skimage")


@dataclass
class Result:
    """How one case ended."""

    seed: int
    index: int
    family: str
    source: str
    note: str
    outcome: str
    status: int | None
    seconds: float
    peak_mib: float
    stderr: str
    cause: str = ""
    files_left: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.outcome in OK_OUTCOMES


def kurv_main():
    """The ``kurv`` console script's entry point (whatever module the package puts it in)."""
    from importlib.metadata import entry_points

    (point,) = entry_points(group="console_scripts", name="kurv")
    return point.load()


def kurv_executable() -> str:
    """The installed ``kurv`` script: next to this Python, else on PATH."""
    beside = Path(sys.executable).with_name("kurv")
    return str(beside) if beside.exists() else (shutil.which("kurv") or "kurv")


# -- one case ------------------------------------------------------------------------------

_MAIN = None


def _warm_up() -> None:
    """Import what a render needs (no GL context: a forked child makes its own)."""
    global _MAIN
    import importlib
    import warnings

    for name in _WARM_MODULES:
        with contextlib.suppress(ImportError), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            importlib.import_module(name)
    _MAIN = kurv_main()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        with contextlib.suppress(SystemExit):
            _MAIN(["render", "--help"])  # imports the subcommands' modules


def _limits() -> None:
    limit = ADDRESS_SPACE_GIB << 30
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def _child(argv: list[str], folder: Path, stdout: Path, stderr: Path) -> None:
    """In the forked child: run `kurv` like its console script would, then exit."""
    status = 1
    try:
        os.chdir(folder)
        _limits()
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        for fd, path in ((1, stdout), (2, stderr)):
            out = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(out, fd)
        sys.argv = ["kurv", *argv]
        try:
            status = _MAIN(argv)
            status = 0 if status is None else int(status)
        except SystemExit as exit_:  # as the interpreter turns SystemExit into a status
            code = exit_.code
            if code is None or isinstance(code, int):
                status = code or 0
            else:
                print(code, file=sys.stderr)
                status = 1
        except BaseException:  # what the interpreter does with an uncaught exception
            traceback.print_exc()
            status = 1
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(status & 0xFF)


def _rss_mib(pid: int) -> float:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def _watch(pid: int, timeout: float) -> tuple[int | None, int | None, float, float, str]:
    """Wait for `pid`, killing it past `timeout` or `KILL_MIB`.

    Returns (exit status or None, signal or None, seconds, peak MiB, "timeout"/"memory"/"").
    """
    start = time.monotonic()
    peak, killed, pause = 0.0, "", 0.005
    while True:
        wpid, status, usage = os.wait4(pid, os.WNOHANG)
        if wpid:
            break
        rss = _rss_mib(pid)
        peak = max(peak, rss)
        if not killed and rss > KILL_MIB:
            killed = "memory"
        elif not killed and time.monotonic() - start > timeout:
            killed = "timeout"
        if killed:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            _, status, usage = os.wait4(pid, 0)
            break
        time.sleep(pause)
        pause = min(pause * 1.5, 0.05)
    seconds = time.monotonic() - start
    peak = max(peak, usage.ru_maxrss / 1024)
    if os.WIFSIGNALED(status):
        return None, os.WTERMSIG(status), seconds, peak, killed
    return os.WEXITSTATUS(status), None, seconds, peak, killed


def run_case(case: dict, root: Path, mode: str = "subprocess", timeout: float = TIMEOUT_S,
             keep: bool = False) -> Result:
    """Build `case` in a fresh folder under `root`, run ``kurv render`` on it, classify it."""
    folder = Path(tempfile.mkdtemp(prefix=f"case-{case['index']}-", dir=root))
    try:
        return execute(case, folder, build_case(case, folder), mode, timeout)
    finally:
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)


def command(folder: Path, built: dict) -> list[str]:
    """The ``kurv`` arguments of a case built in `folder`."""
    return ["render", str(built["input"]), "-o", str(folder / OUTPUT), *built["argv"]]


def execute(case: dict, folder: Path, built: dict, mode: str = "subprocess",
            timeout: float = TIMEOUT_S) -> Result:
    """Run ``kurv render`` on a case already built in `folder`, and classify how it ended.

    Fork mode only from a process that has no GL context (a `run_many` worker, the replay
    command): a child forked from a process with llvmpipe's threads can hang in EGL.
    """
    argv = command(folder, built)
    stdout = folder.parent / f".{folder.name}.out"
    stderr = folder.parent / f".{folder.name}.err"
    if mode == "fork":
        if _MAIN is None:
            _warm_up()
        pid = os.fork()
        if pid == 0:
            _child(argv, folder, stdout, stderr)
        status, sig, seconds, peak, killed = _watch(pid, timeout)
    else:
        with open(stdout, "wb") as out, open(stderr, "wb") as err:
            proc = subprocess.Popen([kurv_executable(), *argv], cwd=folder,
                                    stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                    preexec_fn=_limits)
        status, sig, seconds, peak, killed = _watch(proc.pid, timeout)
        proc.returncode = status if status is not None else -sig
    error_text = stderr.read_bytes().decode("utf-8", "replace")
    stdout.unlink(missing_ok=True)
    stderr.unlink(missing_ok=True)
    outcome, cause, left = classify(status, sig, killed, peak, error_text, folder, built)
    return Result(case["seed"], case["index"], case["family"], case["source"], case["note"],
                  outcome, status if sig is None else -sig, round(seconds, 3), round(peak, 1),
                  error_text[-4000:], cause, left)


def classify(status, sig, killed, peak_mib, stderr: str, folder: Path, built: dict):
    """(outcome, cause, files left behind) of a finished case; see the module docstring."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    expected = set(built["expected"])
    present = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
    outputs = {OUTPUT, *built.get("outputs", [])}  # what a success writes
    extra = [p for p in present if p not in expected and (status != 0 or p not in outputs)
             and p != OUTPUT]
    png = folder / OUTPUT
    cause = _cause(lines)
    if killed == "timeout":
        return "timeout", cause or "no answer within the time-out", extra
    if killed == "memory" or peak_mib > MEMORY_LIMIT_MIB or (
            status == 2 and peak_mib > REFUSAL_MEMORY_MIB):
        return "memory", cause or f"peak {peak_mib:.0f} MiB (exit {status})", extra
    if sig is not None:
        return "crash", f"killed by signal {signal.Signals(sig).name}", extra
    if any(line.startswith("Traceback (most recent call last)") for line in lines):
        return "traceback", cause, extra
    if status == 0:
        if extra:
            return "output_left", f"success left {extra[0]}", extra
        if not _valid_png(png):
            return "no_output", "exit 0 without a valid PNG", extra
        # kurv's own warnings are fine; a library's warning summed up by kurv is not.
        noise = [line for line in lines if not line.startswith("kurv: warning")
                 or "library warning" in line]
        if noise:
            return "noisy_render", _normalise(noise[0]), extra
        return "rendered", "", extra
    if png.exists() or extra:
        return "output_left", f"exit {status} left {(extra or [OUTPUT])[0]}", extra
    if status == INTERNAL_ERROR_STATUS:
        return "internal_error", _normalise(lines[-1] if lines else ""), extra
    if status == 1:
        return "exit_1", _normalise(lines[-1] if lines else "(no message)"), extra
    if status != 2:
        return "bad_exit", f"exit status {status}", extra
    if len(lines) != 1:
        return "noisy_error", _normalise(lines[0] if lines else "(no message)"), extra
    line = lines[0]
    # An error may name an input of the case, the option at fault, or an output it could not
    # write (an --aov path, relative to the case folder).
    names = [*built["names"], str(folder), *built.get("outputs", [])]
    if not line.startswith("kurv: ") or not any(name in line for name in names):
        return "unnamed_error", _normalise(line), extra
    return "clean_error", _normalise(line.split(": ", 2)[-1]), extra


def _valid_png(path: Path) -> bool:
    from PIL import Image

    try:
        with Image.open(path) as image:
            image.load()
            return image.format == "PNG"
    except Exception:
        return False


_FRAME = re.compile(r'File "([^"]+)", line \d+, in (\S+)')


def _cause(lines: list[str]) -> str:
    """For a traceback: the exception line and the innermost frame, numbers left out."""
    frames = [m for line in lines if (m := _FRAME.search(line))]
    if not frames:
        return ""
    where = frames[-1]
    path = where.group(1)
    for marker in ("site-packages/", "wt-fuzz/", "/kurv/"):
        if marker in path:
            path = path.split(marker, 1)[1]
    last = next((line for line in reversed(lines) if not line.startswith(" ")), lines[-1])
    return f"{_normalise(last)} [{path}:{where.group(2)}]"


def _normalise(text: str) -> str:
    """Group similar messages: paths and numbers replaced, cut to 160 characters."""
    text = re.sub(r"/[^\s:'\"]*case-\d+-[^/\s:'\"]*", "CASE", text)
    text = re.sub(r"\d+(\.\d+)?(e[-+]?\d+)?", "N", text)
    return text[:160]


# -- many cases ----------------------------------------------------------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(root: str, mode: str, timeout: float) -> None:
    _WORKER.update(root=Path(root), mode=mode, timeout=timeout)
    if mode == "fork":
        _warm_up()


def _run_index(seed: int, index: int) -> Result:
    case = draw_case(seed, index)
    return run_case(case, _WORKER["root"], _WORKER["mode"], _WORKER["timeout"])


def _run_given(case: dict) -> Result:
    return run_case(case, _WORKER["root"], _WORKER["mode"], _WORKER["timeout"])


def run_many(cases, jobs: int = 2, mode: str = "fork", timeout: float = TIMEOUT_S,
             progress=None) -> list[Result]:
    """Run cases on `jobs` worker processes. `cases` is a list of (seed, index) or case dicts."""
    root = Path(tempfile.mkdtemp(prefix="kurv-fuzz-"))
    results = []
    try:
        with ProcessPoolExecutor(jobs, mp_context=get_context("spawn"), initializer=_init_worker,
                                 initargs=(str(root), mode, timeout)) as pool:
            futures = [pool.submit(_run_given, c) if isinstance(c, dict)
                       else pool.submit(_run_index, *c) for c in cases]
            for future in as_completed(futures):
                results.append(future.result())
                if progress:
                    progress(results[-1], len(results), len(futures))
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return sorted(results, key=lambda r: (r.seed, r.index))


# -- reports -------------------------------------------------------------------------------

_COLUMNS = ("rendered", "clean_error", "traceback", "timeout", "memory", "other")


def table(results: list[Result]) -> str:
    """The Markdown table of outcomes by family."""
    families: dict[str, dict[str, int]] = {}
    for r in results:
        row = families.setdefault(r.family, dict.fromkeys(_COLUMNS, 0))
        row[r.outcome if r.outcome in row else "other"] += 1
    lines = ["| family | cases | " + " | ".join(c.replace("_", " ") for c in _COLUMNS) + " |",
             "|---|---" + "|---" * len(_COLUMNS) + "|"]
    total = dict.fromkeys(_COLUMNS, 0)
    for family, row in sorted(families.items()):
        lines.append(f"| {family} | {sum(row.values())} | "
                     + " | ".join(str(row[c]) for c in _COLUMNS) + " |")
        for c in _COLUMNS:
            total[c] += row[c]
    lines.append(f"| all | {sum(total.values())} | "
                 + " | ".join(str(total[c]) for c in _COLUMNS) + " |")
    return "\n".join(lines)


def catalogue(results: list[Result]) -> str:
    """The failures grouped by outcome and cause, with one example case each."""
    groups: dict[tuple[str, str], list[Result]] = {}
    for r in results:
        if not r.ok:
            groups.setdefault((r.outcome, r.cause), []).append(r)
    lines = ["| outcome | cases | cause | example (seed index: what) |", "|---|---|---|---|"]
    for (outcome, cause), rs in sorted(groups.items(), key=lambda g: (-len(g[1]), g[0])):
        ex = rs[0]
        lines.append(f"| {outcome} | {len(rs)} | {cause.replace('|', '/')} | "
                     f"{ex.seed} {ex.index}: {ex.family} {ex.source}, "
                     f"{ex.note.replace('|', '/')} |")
    return "\n".join(lines)


def save_jsonl(results: list[Result], path: Path) -> None:
    with open(path, "w") as f:
        for r in results:
            f.write(json.dumps(asdict(r)) + "\n")


def summary_line(results: list[Result]) -> str:
    failures = [r for r in results if not r.ok]
    slowest = max((r.seconds for r in results), default=0)
    peak = max((r.peak_mib for r in results), default=0)
    return (f"{len(results)} cases, {len(failures)} failures; slowest case {slowest:.1f} s, "
            f"largest peak {peak:.0f} MiB")

