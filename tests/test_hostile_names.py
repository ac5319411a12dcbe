"""Every line kurv prints, fed a hostile name: a newline, ESC, the C1 CSI (U+009B) and U+202E
(right-to-left override) in the folder, the scene file, the model and every output's name, run
through each command (render, compare, profile, demo, params, the error paths). No printed line
may hold a control character, and none may be forged (a line that starts inside a name)."""

from __future__ import annotations

import shutil
import unicodedata

import pytest
from paths import SCENES

from kurv.tools.cli import main

HOSTILE = "n\nFORGED\x1b[2J\x9b31m\u202eX"  # each one of the ways a name attacked a terminal


def _toml(text: str) -> str:
    """`text` as a TOML basic string (its control characters as \\u escapes)."""
    return '"' + "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                         for c in text) + '"'


def _check(out: str, err: str, command: str) -> list[str]:
    lines = (out + err).splitlines()
    for line in lines:
        bad = [c for c in line if unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp")]
        assert not bad, (command, repr(line))
        assert not line.lstrip("│┃ ").startswith("FORGED"), (command, line)  # no forged line
    return lines


@pytest.fixture
def hostile(tmp_path, monkeypatch):
    folder = tmp_path / f"dir{HOSTILE}"
    folder.mkdir()
    model = folder / f"m{HOSTILE}.glb"
    shutil.copy(SCENES / "assets" / "analytic" / "box_corner.glb", model)
    scene = folder / f"s{HOSTILE}.toml"
    scene.write_text(f"model = {_toml(model.name)}\nsize = [32, 24]\n"
                     f"output = {_toml(f'sub{HOSTILE}/x{HOSTILE}.png')}\n")
    tiny = folder / f"tiny{HOSTILE}.toml"
    tiny.write_text(f"model = {_toml(model.name)}\nradius = 1e-9\n")
    away = folder / f"away{HOSTILE}.toml"
    away.write_text(f"model = {_toml(model.name)}\n[camera]\neye = [0, 0, 9]\n"
                    "target = [0, 0, 20]\n")
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    return folder, scene, tiny, away


def _run(capsys, *args):
    try:
        status = main([str(a) for a in args])
    except SystemExit as exit_:  # argparse's usage errors
        status = exit_.code
    out, err = capsys.readouterr()
    return status, out, err


def test_every_render_line_is_escaped(hostile, capsys, gl_context):
    folder, scene, tiny, away = hostile
    runs = {
        "render -o --aov": ["render", scene, "-o", folder / f"o{HOSTILE}.png", "--aov",
                            f"depth={folder}/d{HOSTILE}.npy"],
        "render (scene's output, a new folder)": ["render", scene],
        "render (tiny radius)": ["render", tiny, "--size", "16x12", "-o", folder / "t.png"],
        "render (camera away)": ["render", away, "--size", "16x12", "-o", folder / "a.png"],
        "render (missing model)": ["render", folder / f"missing{HOSTILE}.glb"],
        "render (several)": ["render", scene, folder / f"missing{HOSTILE}.glb", "-o",
                             folder / f"many{HOSTILE}"],
        "render (bad option)": ["render", scene, f"--bogus{HOSTILE}"],
        "render (bad --set)": ["render", scene, "--set", f"ssao.{HOSTILE}=1"],
    }
    for command, args in runs.items():
        status, out, err = _run(capsys, *args)
        lines = _check(out, err, command)
        assert lines and any("\\x1b" in line for line in lines), (command, lines)
    assert (folder / f"sub{HOSTILE}" / f"x{HOSTILE}.png").is_file()  # names kept on disk


def test_every_compare_and_profile_line_is_escaped(hostile, capsys, gl_context):
    folder, scene, tiny, away = hostile
    runs = {
        "compare": ["compare", scene, "--effects", "ssao", "--size", "24x18", "--spp", "4",
                    "--json", folder / f"j{HOSTILE}.json", "--out", folder / f"out{HOSTILE}"],
        "compare (bad variant)": ["compare", scene, "--effects", f"ssao[{HOSTILE}=1]"],
        "profile": ["profile", scene, "--effects", "ssao", "--size", "24x18", "--frames", "1",
                    "--warmup", "0", "--timer", "elapsed",
                    "--json", folder / f"p{HOSTILE}.json", "--csv", folder / f"p{HOSTILE}.csv",
                    "--trace", folder / f"t{HOSTILE}.json", "--plot", folder / f"p{HOSTILE}.png"],
        "params": ["params"],
        "params (unknown)": ["params", f"x{HOSTILE}"],
    }
    for command, args in runs.items():
        status, out, err = _run(capsys, *args)
        lines = _check(out, err, command)
        assert lines, command
        if command != "params":
            assert any("\\x1b" in line for line in lines), (command, lines)
        if command in ("compare", "profile"):  # the report's headers name the scene, escaped
            assert status == 0 and sum("\\u202e" in line for line in lines) >= 2, lines


def test_the_demo_and_the_internal_error_lines_are_escaped(hostile, capsys, monkeypatch,
                                                          gl_context):
    folder, scene, tiny, away = hostile
    status, out, err = _run(capsys, "demo", scene, "--window", "headless", "--size", "64x48",
                            "--screenshot", folder / f"shot{HOSTILE}.png")
    assert status == 0, err
    assert any(line.startswith("wrote ") and "\\x9b" in line
               for line in _check(out, err, "demo"))
    from kurv.engine.scene import scene_file

    def broken(cls, path, pipeline):
        return [][1]  # a bug, as the last-resort catch sees one

    monkeypatch.setattr(scene_file.SceneFile, "load", classmethod(broken))
    status, out, err = _run(capsys, "render", scene)
    (line,) = _check(out, err, "internal error")
    assert status == 70 and "internal error" in line and "\\u202e" in line
