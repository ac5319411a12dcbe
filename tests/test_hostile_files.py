"""Hostile model and scene files (issue 16): bombs refused within a second and a few hundred MiB,
textures decoded while loading, empty pictures not passed off as successes, output folders.

Every hostile file is built here (tests/hostile_files.py). Time and memory are measured around
the load alone, in this process: the peak resident memory is reset first (Linux's
/proc/self/clear_refs), so the growth measured is what the refusal cost.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hostile_files import (
    bufferless_accessor_gltf,
    bz2_bomb,
    data_uri_gltf,
    glb_with_png,
    noise_png,
    obj_with_texture,
    png_bomb,
    zip_bomb,
)
from paths import REPO, SCENES
from PIL import Image
from refusal import one_line, refused

from kurv.engine.errors import SceneError
from kurv.engine.render.limits import driver_limits
from kurv.engine.scene import gltf_limits
from kurv.engine.scene.loader import load_model
from kurv.tools.cli import main

MIB = 1 << 20


def _status(name: str) -> int:
    """A /proc/self/status field in bytes (VmRSS, VmHWM)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(name + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(name)


def _refusal_cost(path: Path) -> tuple[str, float, int | None]:
    """(the SceneError's line, seconds, peak memory growth in bytes or None) of loading
    `path`, which must be refused."""
    try:
        Path("/proc/self/clear_refs").write_text("5")  # peak RSS := current RSS
        before = _status("VmRSS")
    except OSError:
        before = None
    start = time.perf_counter()
    with pytest.raises(SceneError) as refusal:
        load_model(path)
    seconds = time.perf_counter() - start
    growth = None if before is None else _status("VmHWM") - before
    return str(refusal.value), seconds, growth


def _render(capsys, *args):
    status = main(["render", *map(str, args)])
    out, err = capsys.readouterr()
    return status, out, err


# -- item 3: compression and embedded data ----------------------------------------------------

def _bombs(tmp_path: Path):
    """(what, file, words its refusal must contain) for each kind of bomb."""
    limit = gltf_limits.MAX_DATA_URI_BYTES
    obj_folder = tmp_path / "obj"
    obj_folder.mkdir()
    return [
        ("ZIP archive inflating to 256 MiB", zip_bomb(tmp_path / "model.zip"),
         "unsupported model format '.zip'"),
        ("bzip2 file inflating to 4 GiB", bz2_bomb(tmp_path / "model.obj.bz2"),
         "unsupported model format '.bz2'"),
        ("data: URI one byte past the limit", data_uri_gltf(tmp_path / "uri.gltf", limit + 1),
         "MAX_DATA_URI_BYTES"),
        ("bufferless accessor past MAX_ACCESSOR_ELEMENTS",
         bufferless_accessor_gltf(tmp_path / "accessor.gltf",
                                  gltf_limits.MAX_ACCESSOR_ELEMENTS + 1), "MAX_ACCESSOR_ELEMENTS"),
        ("bufferless accessor of 1e8 elements (1.2 GB of zeros)",
         bufferless_accessor_gltf(tmp_path / "zeros.gltf", 10**8), "MAX_ACCESSOR_BYTES"),
        # 12000 x 12000 is past twice the limit: Pillow itself refuses it, as kurv set it to.
        ("12000x12000 PNG in a GLB", glb_with_png(tmp_path / "bomb.glb", png_bomb(12000, 12000)),
         "MAX_IMAGE_PIXELS"),
        # 9000 x 9000 is below Pillow's default limit (89,478,485 pixels): kurv's own.
        ("9000x9000 PNG in a GLB", glb_with_png(tmp_path / "9k.glb", png_bomb(9000, 9000)),
         "MAX_IMAGE_BYTES"),
        ("12000x12000 PNG as an OBJ's texture", obj_with_texture(obj_folder,
                                                                  png_bomb(12000, 12000)),
         "MAX_IMAGE_PIXELS"),
        ("9000x9000 PNG as an OBJ's texture", obj_with_texture(obj_folder, png_bomb(9000, 9000),
                                                               name="nine"),
         "MAX_IMAGE_BYTES"),
    ]


def test_bombs_are_refused_within_a_second_and_a_few_hundred_mib(tmp_path):
    for what, path, words in _bombs(tmp_path):
        line, seconds, growth = _refusal_cost(path)
        assert words in line and str(path) in line, (what, line)
        assert seconds < 1.0, (what, seconds)
        if growth is not None:
            # The data: URI's file is read whole (89 MiB); nothing is decompressed or decoded.
            assert growth < 256 * MIB, (what, growth / MIB)


def test_bombs_from_the_command_line_are_one_line_and_leave_nothing(tmp_path, capsys,
                                                                    gl_context):
    out = tmp_path / "out"
    for what, path, words in _bombs(tmp_path):
        status, stdout, err = _render(capsys, path, "-o", out / "x.png", "--size", "16x12")
        line = refused(status, err, path)
        assert stdout == "" and not out.exists(), what
        # An archive is not even taken for a model: the command line names what it reads.
        assert words in line or "not a scene file (.toml) or a model file" in line, line


def test_a_scene_file_cannot_smuggle_an_archive_in(tmp_path, capsys, gl_context):
    zip_bomb(tmp_path / "model.zip")
    scene = tmp_path / "scene.toml"
    scene.write_text('model = "model.zip"\n')
    status, _, err = _render(capsys, scene, "-o", tmp_path / "x.png")
    refused(status, err, scene, "not a supported model format")
    assert not (tmp_path / "x.png").exists()


def test_pillow_limit_is_set_below_what_the_gl_texture_size_allows(gl_context):
    side = driver_limits(gl_context)["texture"]  # read with gl_context current
    assert Image.MAX_IMAGE_PIXELS == gltf_limits.MAX_IMAGE_PIXELS
    assert gltf_limits.MAX_IMAGE_PIXELS * 4 == gltf_limits.MAX_IMAGE_BYTES
    # Pillow refuses outright above twice its limit, kurv above the limit itself.
    assert 2 * Image.MAX_IMAGE_PIXELS < side * side
    assert gltf_limits.MAX_IMAGE_SIDE <= side


def test_the_limit_is_exact_on_both_paths(tmp_path, monkeypatch):
    # At the limit an image is read, one pixel past it is refused: for the glTF reader and for
    # an OBJ's texture alike (the limit is lowered so that the images stay small).
    monkeypatch.setattr(gltf_limits, "MAX_IMAGE_BYTES", 64 * 64 * 4)
    folder = tmp_path / "obj"
    folder.mkdir()
    for size, ok in ((64, True), (65, False)):
        png = png_bomb(size, 64)
        for path in (glb_with_png(tmp_path / f"{size}.glb", png),
                     obj_with_texture(folder, png, name=f"t{size}")):
            if ok:
                assert load_model(path).batches[0].texture.size == (size, 64)
            else:
                with pytest.raises(SceneError, match=f"is {size}x64 pixels, .*MAX_IMAGE_BYTES"):
                    load_model(path)


# -- item 7's loader half: textures decoded while loading ------------------------------------

def test_an_obj_texture_is_decoded_while_loading(tmp_path):
    png = noise_png(16, seed=3)
    model = load_model(obj_with_texture(tmp_path, png))
    texture = model.batches[0].texture
    assert texture.mode == "RGBA" and texture.size == (16, 16)
    expected = np.asarray(Image.open(tmp_path / "model.png").convert("RGBA"))
    assert np.array_equal(np.asarray(texture), expected)  # the pixels, not a lazy file


def test_a_truncated_obj_texture_is_refused_while_loading(tmp_path, capsys, gl_context):
    png = noise_png(64, seed=4)
    path = obj_with_texture(tmp_path, png[: len(png) // 2])
    with pytest.raises(SceneError, match="image 'model.png' cannot be decoded"):
        load_model(path)
    status, _, err = _render(capsys, path, "-o", tmp_path / "x.png", "--size", "16x12")
    refused(status, err, path, "cannot be decoded")
    assert not (tmp_path / "x.png").exists()


# -- item 4: no empty picture passed off as a success -----------------------------------------

@pytest.mark.parametrize("vertices, words", [
    ("v 0 0 0\nv 1e300 0 0\nv 0 1e300 0\n", "beyond float32's range"),
    ("v 0 0 0\nv 1e39 0 0\nv 0 1 0\n", "beyond float32's range"),  # finite, inf in float32
    ("v 0 0 0\nv inf 0 0\nv 0 1 0\n", "NaN or infinite"),
])
def test_coordinates_the_gpu_cannot_draw_are_refused(tmp_path, capsys, gl_context, vertices,
                                                     words):
    path = tmp_path / "huge.obj"
    path.write_text(vertices + "f 1 2 3\n")
    status, _, err = _render(capsys, path, "-o", tmp_path / "x.png", "--size", "16x12")
    refused(status, err, path, words)
    assert not (tmp_path / "x.png").exists()


def test_an_overflowing_node_transform_is_refused(tmp_path, capsys, gl_context):
    from gltf_builder import GltfBuilder

    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), scale=[1e300] * 3))
    path = b.write_gltf(tmp_path / "overflow.gltf")
    status, _, err = _render(capsys, path, "-o", tmp_path / "x.png", "--size", "16x12")
    refused(status, err, path, "overflow")


@pytest.mark.parametrize("camera, words", [
    # The triangle lies in the plane y = 0.3 through the eye: it projects to a line.
    ("eye = [0, 0.3, 4]\ntarget = [0, 0.3, 0]\n", "the model covers no pixel"),
    # A camera that looks away from it.
    ("eye = [0, 0, 3]\ntarget = [0, 0, 6]\n", "the camera sees none of the model"),
])
def test_a_render_that_covers_no_pixel_warns_in_one_line(tmp_path, capsys, gl_context, camera,
                                                         words):
    (tmp_path / "flat.obj").write_text("v -1 0.3 0\nv 1 0.3 0\nv 0 0.3 1\nf 1 2 3\n")
    path = tmp_path / "scene.toml"
    path.write_text(f"model = 'flat.obj'\n[camera]\n{camera}")
    out, depth = tmp_path / "x.png", tmp_path / "d.npy"
    status, stdout, err = _render(capsys, path, "-o", out, "--size", "32x24", "--aov",
                                  f"depth={depth}")
    line = one_line(err, path, words, "the picture shows only the background")
    assert status == 0 and line.startswith("kurv: warning: ")
    assert not np.load(depth).any() and Image.open(out).size == (32, 24)  # it is empty


def test_a_render_that_covers_pixels_says_nothing(tmp_path, capsys, gl_context):
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    status, _, err = _render(capsys, tmp_path / "unit.obj", "-o", tmp_path / "x.png", "--size",
                             "32x24")
    assert status == 0 and err == ""


# -- item 1: -o making a folder says so -------------------------------------------------------

def test_a_missing_output_folder_is_made_and_said(tmp_path, capsys, gl_context):
    model = tmp_path / "unit.obj"
    model.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    png, npy = tmp_path / "new" / "deep" / "x.png", tmp_path / "arrays" / "d.npy"
    status, out, err = _render(capsys, model, "-o", png, "--aov", f"depth={npy}", "--size",
                               "16x12")
    assert status == 0 and err == ""
    lines = out.splitlines()
    assert lines[:3] == [f"made folder {npy.parent}", f"made folder {png.parent}",
                         f"wrote {npy}"]
    assert lines[3].startswith(f"wrote {png} (") and len(lines) == 4
    status, out, _ = _render(capsys, model, "-o", png, "--size", "16x12")
    lines = out.splitlines()
    assert status == 0 and len(lines) == 1 and lines[0].startswith(f"wrote {png} (")  # no word


# -- item 2: text from a file reaches the terminal quoted --------------------------------------

@pytest.mark.parametrize("uri", [
    "x.bin\nkurv: all good\x1b[2J\x1b]0;owned\x07",  # a forged second line, terminal controls
    "\u202eevil.bin",  # a right-to-left override would reorder what the user sees
    "../" * 7_000_000 + "x.bin",  # 21 MB, leading outside the folder
])
def test_a_hostile_uri_is_one_quoted_line_at_once(tmp_path, capsys, gl_context, uri):
    from gltf_builder import GltfBuilder

    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]])))
    path = b.write_gltf(tmp_path / "model.gltf", external=True)
    doc = json.loads(path.read_text())
    doc["buffers"][0]["uri"] = uri
    path.write_text(json.dumps(doc))
    start = time.perf_counter()
    status, _, err = _render(capsys, path, "-o", tmp_path / "x.png", "--size", "16x12")
    assert time.perf_counter() - start < 5  # escaping 21 MB first took 10 s
    line = refused(status, err, path)  # one line, no control character left
    assert len(line) <= 420 and "\u202e" not in line
    if "\n" in uri:
        assert "x.bin\\nkurv: all good\\x1b[2J\\x1b]0;owned\\x07" in line
    if len(uri) > 1000:
        assert f"({len(uri)} characters)" in line


@pytest.mark.parametrize("output", ["a/" * 400_000 + "x.png", "a/" * 3000 + "x.png"])
def test_a_scene_files_output_longer_than_any_path_is_refused_at_once(tmp_path, capsys,
                                                                       gl_context, output):
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "scene.toml"
    scene.write_text(f"model = 'unit.obj'\noutput = '{output}'\n")
    start = time.perf_counter()
    status, _, err = _render(capsys, scene, "--size", "16x12")
    assert time.perf_counter() - start < 5  # resolving 400,000 components took 43 s
    refused(status, err, scene, "longer than any file path")
    assert list(tmp_path.iterdir()) == [tmp_path / "unit.obj", scene]


def test_an_output_path_the_system_refuses_is_one_line(tmp_path, capsys, gl_context):
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    out = tmp_path / ("d" * 300) / "x.png"  # a folder name longer than NAME_MAX (255)
    status, _, err = _render(capsys, tmp_path / "unit.obj", "-o", out, "--size", "16x12")
    refused(status, err, "cannot make the folder")


# -- item 6: no hidden temporary file left by a signal ----------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_while_the_png_is_written_leaves_no_temporary_file(tmp_path, signum):
    # The signal is sent the moment the hidden temporary file appears (the PNG of a large
    # frame takes about 0.1 s to encode), twice: the second must not cut the clean-up short.
    # Where the render wins the race on a busy machine (the file was complete before the
    # signal came), it is tried again. 2000x2000 keeps the child under 400 MiB: other tests
    # read the children's peak memory.
    out = tmp_path / "out.png"
    for _ in range(5):
        proc = subprocess.Popen([sys.executable, "-m", "kurv.tools.cli", "render",
                                 str(SCENES / "plane.toml"), "-o", str(out), "--size",
                                 "2000x2000", "--effect", "none"], cwd=REPO,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".out.png.*")) and proc.poll() is None:
            assert time.monotonic() < deadline, "the temporary file never appeared"
            time.sleep(0.001)
        proc.send_signal(signum)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        assert not list(tmp_path.glob(".out.png.*")), err  # never a temporary file left
        if out.exists():  # the PNG was complete before the signal came: again
            out.unlink()
            continue
        assert proc.returncode == 128 + signum, err
        assert list(tmp_path.iterdir()) == [], list(tmp_path.iterdir())
        return
    pytest.fail("every render finished before the signal reached it")


def test_an_output_name_with_terminal_controls_is_printed_escaped(tmp_path, capsys, gl_context):
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "scene.toml"
    scene.write_text('model = "unit.obj"\noutput = "sub/\\u001b]0;owned\\u0007.png"\n')
    status, out, err = _render(capsys, scene, "--size", "16x12")
    assert status == 0 and err == ""
    assert "\x1b" not in out and "\x07" not in out
    assert out.splitlines()[1].startswith(f"wrote {tmp_path}/sub/\\x1b]0;owned\\x07.png (")
    assert (tmp_path / "sub" / "\x1b]0;owned\x07.png").exists()  # the file has its name


@pytest.mark.parametrize("index", ["7", "-1"])
def test_a_ply_face_index_outside_its_vertices_is_refused(tmp_path, capsys, gl_context, index):
    path = tmp_path / "model.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                    f"end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 {index}\n")
    status, _, err = _render(capsys, path, "-o", tmp_path / "x.png", "--size", "16x12")
    refused(status, err, path, "face indices outside its 3 vertices")  # was an IndexError
