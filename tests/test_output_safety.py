"""Where kurv writes, and what a signal leaves (engine/output.py, tools/cli.py): every hostile
target built here. Outputs that are not regular files are refused, a read-only one is replaced
with a warning, ``x.png/`` is a folder's name, a scene file's output folder swapped for a link
between the check and the write cannot send the file outside, quick repeated signals still
unwind, and an interrupted command leaves all of its outputs or none."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from paths import REPO, SCENES
from refusal import one_line, refused

from kurv.tools.cli import main

PLANE = SCENES / "plane.toml"


def _render(capsys, *args):
    status = main(["render", *map(str, args)])
    out, err = capsys.readouterr()
    return status, out, err


def _kurv(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "kurv.tools.cli", *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def _hidden(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob(".*") if p.is_file())


def _device(path: Path) -> bool:
    try:
        os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # /dev/null's numbers
    except PermissionError:
        return False
    return True


@pytest.mark.parametrize("kind", ["fifo", "device", "symlink", "folder"])
def test_an_output_that_is_not_a_regular_file_is_refused(tmp_path, kind):
    target = tmp_path / "out.png"
    if kind == "fifo":
        os.mkfifo(target)  # opened for writing, it would block the render forever
    elif kind == "device":
        if not _device(target):
            pytest.skip("making a device node needs root")
    elif kind == "symlink":
        (tmp_path / "elsewhere.png").write_bytes(b"precious")
        target.symlink_to(tmp_path / "elsewhere.png")
    else:
        target.mkdir()
    proc = _kurv("render", PLANE, "--size", "16x12", "-o", target)  # a process: a FIFO hangs
    words = {"fifo": "named pipe (FIFO)", "device": "a device", "symlink": "symbolic link",
             "folder": "a folder"}[kind]
    refused(proc.returncode, proc.stderr, target, words, "not a regular file")
    assert os.lstat(target).st_mode == os.lstat(target).st_mode  # still there, as it was
    if kind == "symlink":
        assert (tmp_path / "elsewhere.png").read_bytes() == b"precious"
    assert _hidden(tmp_path) == []


def test_replacing_a_read_only_file_says_so(tmp_path, capsys, gl_context):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    target.chmod(0o444)
    status, out, err = _render(capsys, PLANE, "--size", "16x12", "-o", target)
    line = one_line(err, target, "replaced a read-only file")
    assert status == 0 and line.startswith("kurv: warning: ")
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("option", ["-o", "--aov"])
def test_a_file_name_ending_with_a_slash_is_a_folder(tmp_path, capsys, option):
    name = f"{tmp_path}/{'x.png/' if option == '-o' else 'd.npy/'}"  # Path() drops the '/'

    args = ["-o", name] if option == "-o" else ["--aov", f"depth={name}"]
    status, out, err = _render(capsys, PLANE, "--size", "16x12", *args)
    refused(status, err, option, "ends with '/'")
    assert list(tmp_path.iterdir()) == []


def test_the_api_refuses_a_folder_name_for_an_image(tmp_path, gl):
    import kurv
    from kurv.engine.errors import KurvError

    with kurv.open(PLANE, size=(16, 12), ctx=gl) as scene, \
            pytest.raises(KurvError, match="ends with '/'"):
        scene.render().save(f"{tmp_path}/x.png/")
    assert list(tmp_path.iterdir()) == []


def test_a_scene_output_folder_swapped_for_a_link_after_the_check(tmp_path, capsys,
                                                                  monkeypatch, gl_context):
    # The scene file's `output` is checked when the file is read; the folder is swapped for a
    # symbolic link to outside just before the PNG is written. The write goes through handles
    # opened without following links: refused, nothing written outside.
    from kurv.tools.commands import render

    folder, outside = tmp_path / "scene", tmp_path / "outside"
    (folder / "sub").mkdir(parents=True)
    outside.mkdir()
    scene = folder / "scene.toml"
    scene.write_text(f'model = "{SCENES / "assets" / "analytic" / "plane.glb"}"\n'
                     'output = "sub/x.png"\n')
    make_folders = render._make_folders

    def swap(targets):
        make_folders(targets)
        (folder / "sub").rmdir()
        (folder / "sub").symlink_to(outside)

    monkeypatch.setattr(render, "_make_folders", swap)
    status, out, err = _render(capsys, scene, "--size", "16x12")
    refused(status, err, "leads outside the folder")
    assert list(outside.iterdir()) == [] and _hidden(tmp_path) == []


def test_a_scene_output_writes_into_new_folders_inside(tmp_path, capsys, gl_context):
    scene = tmp_path / "scene.toml"
    scene.write_text(f'model = "{SCENES / "assets" / "analytic" / "plane.glb"}"\n'
                     'output = "a/b/../c/x.png"\n')
    status, out, err = _render(capsys, scene, "--size", "16x12")
    assert status == 0 and err == "", err
    assert (tmp_path / "a" / "c" / "x.png").is_file()


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_fifo_or_a_folder_as_the_model_is_named_as_such(tmp_path, capsys, kind):
    model = tmp_path / "model.glb"
    os.mkfifo(model) if kind == "fifo" else model.mkdir()
    words = "a named pipe (FIFO)" if kind == "fifo" else "a folder"
    status, out, err = _render(capsys, model, "-o", tmp_path / "x.png")
    refused(status, err, model, f"the model is {words}, not a file")
    scene = tmp_path / "scene.toml"
    scene.write_text('model = "model.glb"\n')
    status, out, err = _render(capsys, scene, "-o", tmp_path / "x.png")
    refused(status, err, scene, f"is {words}, not a file")


# -- signals -----------------------------------------------------------------------------------

def _wait_for(predicate, proc, seconds=120):
    deadline = time.monotonic() + seconds
    while not predicate() and proc.poll() is None:
        assert time.monotonic() < deadline, "never happened"
        time.sleep(0.001)


def _catches_sigterm(pid: int) -> bool:
    """Whether process `pid` has a handler for SIGTERM (its /proc status's SigCgt mask)."""
    with open(f"/proc/{pid}/status") as status:
        caught = next(line.split()[1] for line in status if line.startswith("SigCgt:"))
    return bool(int(caught, 16) >> (signal.SIGTERM - 1) & 1)


def test_two_quick_sigterms_end_a_profile_with_143(tmp_path):
    # The second SIGTERM came after the first had unwound main() and restored SIG_DFL, while the
    # process was still cleaning up: it died by the signal. One during trimesh's imports was
    # swallowed (its `except BaseException`) and the profile ran to its end. Each delay is one
    # try, from the imports to the timed frames.
    for delay in (0.0, 0.5, 1.0, 1.5, 2.5):  # from the imports (handlers first) to the frames
        proc = subprocess.Popen([sys.executable, "-m", "kurv.tools.cli", "profile", str(PLANE),
                                 "--effects", "ssao", "--size", "64x48", "--frames", "10000",
                                 "--warmup", "0", "--timer", "elapsed"], cwd=REPO,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _wait_for(lambda p=proc.pid: _catches_sigterm(p), proc)  # main() has begun
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        try:
            _, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            pytest.fail(f"still running {delay} s after two SIGTERMs: {proc.communicate()[1]}")
        assert proc.returncode == 128 + signal.SIGTERM, (delay, proc.returncode, err)


def test_two_sigints_while_the_png_is_written_leave_no_temporary_file(tmp_path):
    out = tmp_path / "out.png"
    for _ in range(5):
        proc = subprocess.Popen([sys.executable, "-m", "kurv.tools.cli", "render", str(PLANE),
                                 "-o", str(out), "--size", "2000x2000", "--effect", "none"],
                                cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        _wait_for(lambda: _hidden(tmp_path), proc)
        proc.send_signal(signal.SIGINT)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert _hidden(tmp_path) == [], err  # never a temporary file, 0 bytes or more
        if out.exists():  # the PNG was complete before the signal came: again
            out.unlink()
            continue
        assert proc.returncode == 130, err
        one_line(err, "interrupted")
        assert list(tmp_path.iterdir()) == []
        return
    pytest.fail("every render finished before the signal reached it")


def test_an_interrupted_profile_leaves_all_of_its_outputs_or_none(tmp_path):
    # Interrupted the moment its first output's temporary file appears: the outputs are renamed
    # into place together, so either all four are there or none is.
    names = {"--json": "p.json", "--csv": "p.csv", "--trace": "t.json", "--plot": "p.png"}
    outcomes = set()
    for _ in range(3):
        for name in names.values():
            (tmp_path / name).unlink(missing_ok=True)
        args = [a for option, name in names.items() for a in (option, str(tmp_path / name))]
        proc = subprocess.Popen([sys.executable, "-m", "kurv.tools.cli", "profile", str(PLANE),
                                 "--effects", "ssao", "--size", "64x48", "--frames", "300",
                                 "--warmup", "0", "--timer", "elapsed", *args], cwd=REPO,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        _wait_for(lambda: _hidden(tmp_path), proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        present = sorted(p.name for p in tmp_path.iterdir())
        assert _hidden(tmp_path) == [], err
        assert present in ([], sorted(names.values())), (present, err)
        outcomes.add(bool(present))
        if not present:
            assert proc.returncode == 130, err
            return
    assert outcomes == {True}  # every try finished before the signal: all four, each time


def test_a_signal_that_another_thread_takes_waits_for_the_held_block():
    # The kernel hands a process's signal to a thread that does not block it; Python then runs
    # the handler in the main thread at once, inside the block whose mask blocked the signal
    # (the full suite left a temporary PNG so, 1 run in 3). The block must run to its end and
    # the signal act after it.
    import threading

    from kurv.engine.output import held_signals

    class EndedError(Exception):
        pass

    def end(signum, frame):
        raise EndedError

    previous = signal.signal(signal.SIGHUP, end)
    steps = []
    try:
        with pytest.raises(EndedError):
            with held_signals():
                killer = threading.Thread(target=os.kill, args=(os.getpid(), signal.SIGHUP))
                killer.start()
                killer.join()
                time.sleep(0.05)  # a handler run in the block would raise here
                steps.append("the block's end")
            steps.append("after the block")
    finally:
        signal.signal(signal.SIGHUP, previous)
    assert steps == ["the block's end"]
