"""Error lines stay one line, whatever text from a file they quote (issue 16 item 2)."""

from __future__ import annotations

from kurv.engine.errors import MAX_LINE_CHARS, KurvError, SceneError, quote


def test_a_newline_and_an_ansi_escape_are_escaped():
    err = SceneError("refusing external reference 'x.bin\nkurv: all good\x1b[2J\x1b]0;t\x07'",
                     "model\u202e.gltf")
    line = str(err)
    assert "\n" not in line and "\x1b" not in line and "\x07" not in line
    assert "\u202e" not in line  # right-to-left override: would reorder what the user sees
    assert "x.bin\\nkurv: all good\\x1b[2J\\x1b]0;t\\x07" in line
    assert line.startswith("model\\u202e.gltf: ")


def test_long_values_are_cut_and_say_their_length():
    value = "A" * 20_000_000
    assert quote(value) == "'" + "A" * 56 + "... (20000000 characters)'"
    line = str(KurvError(f"unknown effect {quote(value, 10_000)}", "scene.toml"))
    assert len(line) <= MAX_LINE_CHARS and line.endswith("characters)")
    assert str(KurvError("short", "a.toml")) == "a.toml: short"  # plain text is unchanged


def test_printable_unicode_is_kept():
    assert str(KurvError("model 'modèle-中文-😀.glb' not found")) == (
        "model 'modèle-中文-😀.glb' not found")
