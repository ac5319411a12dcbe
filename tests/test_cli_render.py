"""`kurv render`: outputs, exported arrays, several scenes, and every kind of bad input."""

from __future__ import annotations

import base64
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from paths import REPO, SCENES
from PIL import Image
from refusal import refused

from kurv.tools.cli import main

TRIANGLE = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def write_gltf(path, positions=TRIANGLE, uri=None, image_uri=None, extensions=None):
    """A one-triangle glTF whose buffer is embedded, or at `uri`."""
    data = np.asarray(positions, np.float32).tobytes()
    doc = {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(positions),
                       "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": len(data)}],
        "buffers": [{"byteLength": len(data), "uri": uri or "data:application/octet-stream;"
                     "base64," + base64.b64encode(data).decode()}],
    }
    if extensions:
        doc["extensionsUsed"] = doc["extensionsRequired"] = extensions
    if image_uri:
        doc["images"] = [{"uri": image_uri}]
        doc["textures"] = [{"source": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
        doc["meshes"][0]["primitives"][0]["material"] = 0
    path.write_text(json.dumps(doc))
    return path


def run(capsys, *args):
    status = main(["render", *map(str, args)])
    out, err = capsys.readouterr()
    return status, out, err


def test_renders_a_scene_and_its_buffers(tmp_path, capsys, gl_context):
    png, depth = tmp_path / "plane.png", tmp_path / "d.npy"
    status, out, _ = run(capsys, SCENES / "plane.toml", "-o", png, "--aov", f"depth={depth}",
                         "--size", "64x48")
    assert status == 0 and f"wrote {png}" in out
    assert Image.open(png).size == (64, 48)
    d = np.load(depth)
    assert d.shape == (48, 64) and d.dtype == np.float32
    np.testing.assert_allclose(d, 2.0, rtol=1e-3)


def test_no_argument_renders_the_default_scene_into_kurv_out(tmp_path, capsys, monkeypatch,
                                                             gl_context):
    monkeypatch.chdir(tmp_path)
    status, out, _ = run(capsys, "--size", "160x120")
    image = np.asarray(Image.open(tmp_path / "kurv-out" / "default.png"))
    assert status == 0 and image.shape == (120, 160, 3)
    centre = image[40:80, 60:100].astype(float)
    assert centre.std() > 5 and abs(centre.mean() - image[:5].mean()) > 10  # the dragon is there


def test_a_model_file_renders_with_a_fitted_camera(tmp_path, capsys, gl_context):
    png = tmp_path / "tri.png"
    status, _, _ = run(capsys, write_gltf(tmp_path / "tri.gltf"), "-o", png, "--size", "40x40",
                       "--view", "depth")
    image = np.asarray(Image.open(png)).astype(int)
    grey = np.all(image == 128, axis=-1)  # the debug views' flat grey background
    # The triangle (coloured by the viridis depth map): a tight fit of a right triangle of half
    # the frame, seen at a slant from the three-quarter view (about 1/8 of the pixels).
    assert status == 0 and 150 < np.count_nonzero(~grey) < 40 * 40 / 2


def test_several_scenes_render_even_when_one_is_bad(tmp_path, capsys, gl_context):
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "nope.glb"\n')
    status, out, err = run(capsys, SCENES / "plane.toml", bad, SCENES / "sphere_outside.toml",
                           "-o", tmp_path / "out", "--size", "32x24")
    assert status == 2
    assert (tmp_path / "out" / "plane.png").exists()
    assert (tmp_path / "out" / "sphere_outside.png").exists()
    assert f"{bad}: model 'nope.glb' not found" in err
    assert "1 of 3 scenes failed" in err


def _bad_cases(tmp_path):
    """(arguments, text expected in the one error line) for every kind of bad input."""
    ok = write_gltf(tmp_path / "ok.gltf")
    (tmp_path / "secret.bin").write_bytes(b"\0" * 36)
    inner = tmp_path / "inner"
    inner.mkdir()

    def scene(name, text):
        path = tmp_path / name
        path.write_text(text)
        return path

    dragon = (SCENES / "assets" / "dragon" / "dragon.glb").read_bytes()
    (tmp_path / "trunc.glb").write_bytes(dragon[: len(dragon) // 3])
    (tmp_path / "garbage.glb").write_bytes(os.urandom(256))
    (tmp_path / "broken.gltf").write_text('{"asset": {"version": "2.0"},')
    (tmp_path / "empty.gltf").write_text(json.dumps(
        {"asset": {"version": "2.0"}, "scenes": [{"nodes": []}], "scene": 0}))
    return [
        ([tmp_path / "missing.toml"], "scene file not found"),
        ([scene("syntax.toml", 'model = "ok.gltf"\nsize = [1, 2\n')], "TOML syntax error"),
        ([scene("key.toml", 'model = "ok.gltf"\ncolour = 1\n')], "unknown key 'colour'"),
        ([scene("type.toml", 'model = "ok.gltf"\nsize = [1.5, 2]\n')], "size: expected an integer"),
        ([scene("range.toml", 'model = "ok.gltf"\n[params.composite]\nambient = 99.0\n')],
         "params.composite.ambient: 99 is out of range"),
        ([scene("effect.toml", 'model = "ok.gltf"\neffect = "rtx"\n')],
         "effect: 'rtx' is not one of"),
        ([scene("view.toml", 'model = "ok.gltf"\nview = "wire"\n')], "view: 'wire' is not one of"),
        ([tmp_path / "trunc.glb"], "truncated"),
        ([tmp_path / "garbage.glb"], "not a binary glTF file"),
        ([tmp_path / "broken.gltf"], "not valid glTF JSON"),
        ([write_gltf(inner / "up.gltf", uri="../secret.bin")], "leads outside"),
        ([write_gltf(tmp_path / "abs.gltf", uri="/etc/passwd")], "refusing absolute path"),
        ([write_gltf(tmp_path / "http.gltf", uri="http://example.com/x.bin")],
         "refusing external reference 'http://example.com/x.bin'"),
        ([write_gltf(tmp_path / "file.gltf", uri="file:///etc/passwd")],
         "refusing external reference"),
        ([write_gltf(tmp_path / "img.gltf", image_uri="https://example.com/t.png")],
         "refusing external reference 'https://example.com/t.png'"),
        ([tmp_path / "empty.gltf"], "contains no triangles"),
        ([write_gltf(tmp_path / "nan.gltf", [[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]])],
         "NaN or infinite"),
        ([write_gltf(tmp_path / "inf.gltf", [[0, 0, 0], [np.inf, 0, 0], [0, 1, 0]])],
         "NaN or infinite"),
        ([ok, "--size", "0x10"], "--size: size 0x10 is out of range"),
        ([ok, "--size", "16385x10"], "out of range"),
        ([ok, "--effect", "rtx"], "--effect: 'rtx' is not one of none"),
        ([ok, "--view", "wire"], "--view: 'wire' is not one of composite"),
        ([ok, "--set", "composite.ambient=-1"], "--set: composite.ambient: -1 is out of range"),
        ([ok, "--set", "composite.glow=1"], "unknown parameter 'composite.glow'"),
        ([ok, "--set", "nope.x=1"], "unknown effect 'nope'"),
        ([ok, "--aov", "colour=c.npy"], "--aov: unknown buffer 'colour'"),
        ([write_gltf(tmp_path / "draco.gltf", extensions=["KHR_draco_mesh_compression"])],
         "requires the glTF extension KHR_draco_mesh_compression"),
    ]


def test_bad_input_gives_one_line_status_2_and_no_output(tmp_path, capsys, gl_context):
    for args, message in _bad_cases(tmp_path):
        out_png, out_npy = tmp_path / "out.png", tmp_path / "out.npy"
        own = {"--size", "--aov"} & {str(a) for a in args}
        extra = [] if own else ["--aov", f"depth={out_npy}", "--size", "16x16"]
        status, _, err = run(capsys, *args, "-o", out_png, *extra)
        refused(status, err, message)  # exactly one stderr line, no library warning
        assert not out_png.exists() and not out_npy.exists(), args
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")], args


def test_an_unwritable_output_is_one_line(tmp_path, capsys, gl_context):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    status, _, err = run(capsys, SCENES / "plane.toml", "--size", "8x8", "-o",
                         blocker / "x.png")
    refused(status, err, f"kurv: {blocker}: cannot make the folder: a file is in the way")


@pytest.mark.gl
def test_bad_input_from_a_real_process_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "x.glb"\nsize = [0, 0]\n')
    proc = subprocess.run([sys.executable, "-m", "tools", "render", str(bad)], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    refused(proc.returncode, proc.stderr, bad)


@pytest.mark.gl
def test_missing_opengl_is_one_clear_line(tmp_path, capsys, monkeypatch):
    import moderngl

    def fail(**kwargs):
        raise Exception("eglGetDisplay failed")

    monkeypatch.setattr(moderngl, "create_standalone_context", fail)
    status, _, err = run(capsys, SCENES / "plane.toml", "-o", tmp_path / "x.png")
    refused(status, err, "apt-get install", "eglGetDisplay failed")


@pytest.mark.gl
@pytest.mark.parametrize("command", [["--help"], ["render", "--help"]])
def test_help_explains_the_options(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(command)
    out = capsys.readouterr().out
    assert exit_.value.code == 0 and "render" in out
    if "render" in command:
        for option in ("--output", "--size", "--effect", "--set", "--view", "--aov"):
            assert option in out
