"""The camera from the command line and the scene file: --camera, --orbit, --camera-from-file
and [camera] orbit / from_file, each checked by where known points of the analytic plane (the
square z = 0 of side 8, engine/scene/analytic.py; for the file's camera the same square in a
glTF with cameras) land in the image; and the three-quarter view of the fitted camera."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from paths import SCENES

from kurv.engine.scene.camera import THREE_QUARTER
from kurv.tools.cli import main

PLANE = SCENES / "plane.toml"
W, H = 160, 120
CORNERS = np.array([[-4, -4, 0], [4, -4, 0], [4, 4, 0], [-4, 4, 0]], float)


def pixel(point, eye, target, up=(0, 1, 0), fov=45.0):
    """Where a world point lands, in continuous pixel coordinates (x right, y down from the top
    edge): a pinhole camera looking from `eye` at `target`, written out here independently of
    kurv's matrices."""
    eye, target, up = (np.asarray(v, float) for v in (eye, target, up))
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    p = np.asarray(point, float) - eye
    x, y, z = p @ right, p @ true_up, p @ forward
    tan = math.tan(math.radians(fov) / 2)
    return np.array([(x / (z * tan * W / H) + 1) / 2 * W, (1 - y / (z * tan)) / 2 * H])


def render_depth(tmp_path, *args, scene=PLANE):
    """The depth array `kurv render` exports with these options."""
    path = tmp_path / "depth.npy"
    assert main(["render", str(scene), "--size", f"{W}x{H}", "-o", str(tmp_path / "p.png"),
                 "--aov", f"depth={path}", *map(str, args)]) == 0
    return np.load(path)


def covered_box(depth):
    """The pixel-edge bounding box (x0, y0, x1, y1) of the covered pixels."""
    rows, cols = np.nonzero(depth > 0)
    return np.array([cols.min(), rows.min(), cols.max() + 1, rows.max() + 1], float)


def expected_box(eye, target, up=(0, 1, 0), fov=45.0):
    corners = np.array([pixel(c, eye, target, up, fov) for c in CORNERS])
    return np.array([*corners.min(axis=0), *corners.max(axis=0)])


@pytest.mark.parametrize("eye, target, up, fov", [
    ((0, 0, 14), (0, 0, 0), (0, 1, 0), 45),  # straight on: the square in the middle
    ((3, -2, 16), (1, 0.5, 0), (0, 1, 0), 40),  # off axis
    ((0, 0, 16), (0, 0, 0), (1, 1, 0), 45),  # rolled 45 degrees: a diamond
])
def test_camera_puts_the_corners_where_a_pinhole_camera_does(tmp_path, gl_context, eye, target,
                                                             up, fov):
    depth = render_depth(tmp_path, "--camera", "eye=" + ",".join(map(str, eye)),
                         "target=" + ",".join(map(str, target)),
                         "up=" + ",".join(map(str, up)), f"fov={fov}")
    np.testing.assert_allclose(covered_box(depth), expected_box(eye, target, up, fov), atol=1.0)
    # the target is at the image centre, its depth there its distance from the eye
    centre = depth[H // 2 - 1:H // 2 + 1, W // 2 - 1:W // 2 + 1]
    np.testing.assert_allclose(centre, np.linalg.norm(np.subtract(target, eye)), rtol=0.02)


def test_camera_fov_alone_changes_the_scenes_camera(tmp_path, gl_context):
    # An explicit camera 30 from the square: a narrower fov on top of it.
    scene = tmp_path / "far.toml"
    scene.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\neffect = "none"\n'
                     "[camera]\neye = [0.0, 0.0, 30.0]\ntarget = [0.0, 0.0, 0.0]\nfov = 45.0\n")
    depth = render_depth(tmp_path, "--camera", "fov=20", scene=scene)
    np.testing.assert_allclose(covered_box(depth), expected_box((0, 0, 30), (0, 0, 0), fov=20),
                               atol=1.0)


@pytest.mark.parametrize("azimuth, elevation", [(0, 0), (30, 20), (-120, 45), (200, -30)])
def test_orbit_looks_at_the_fitted_target_from_the_angles(tmp_path, gl_context, azimuth,
                                                          elevation):
    depth = render_depth(tmp_path, f"--orbit={azimuth},{elevation}")
    # The fitted target is the plane's centre, at the image centre; its depth there is the
    # eye's distance D, and the eye is D along (cos el sin az, sin el, cos el cos az).
    distance = float(depth[H // 2 - 1:H // 2 + 1, W // 2 - 1:W // 2 + 1].mean())
    az, el = math.radians(azimuth), math.radians(elevation)
    direction = np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])
    eye = distance * direction  # from behind (|az| > 90) the two-sided square shows its back
    box = covered_box(depth)
    np.testing.assert_allclose(box, expected_box(eye, (0, 0, 0), fov=45.0), atol=1.0)
    # fitted: the square touches the frame's margin on one side or the other
    margins = [box[0], box[1], W - box[2], H - box[3]]
    assert min(margins) < 0.1 * W


def test_the_scene_file_says_the_same(tmp_path, gl_context):
    scene = tmp_path / "orbit.toml"
    scene.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\neffect = "none"\n'
                     "[camera]\norbit = [30.0, 20.0]\n")
    np.testing.assert_array_equal(render_depth(tmp_path, scene=scene),
                                  render_depth(tmp_path, "--orbit", "30,20"))


def test_the_fitted_camera_looks_from_a_three_quarter_view(tmp_path, gl_context):
    # A model file with no scene file: fitted from 45 degrees round and 25 up.
    model = SCENES / "assets/analytic/plane.glb"
    np.testing.assert_array_equal(render_depth(tmp_path, scene=model),
                                  render_depth(tmp_path, "--orbit", "45,25"))
    assert THREE_QUARTER == (45.0, 25.0)


def plane_with_cameras(path):
    """The analytic plane (the square z = 0, side 8) as a glTF with two cameras: node 1 a
    perspective camera at (1, 0.5, 15) turned 10 degrees about y (its -z looks at the plane),
    node 2 an orthographic one."""
    b = GltfBuilder()
    mesh = b.mesh(CORNERS.astype(np.float32), [[0, 1, 2], [0, 2, 3]],
                  NORMAL=b.accessor(np.tile([0.0, 0.0, 1.0], (4, 1))))
    b.add("cameras", {"type": "perspective",
                      "perspective": {"yfov": math.radians(40), "znear": 0.5, "zfar": 100}})
    b.add("cameras", {"type": "orthographic",
                      "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}})
    half = math.radians(10) / 2  # a quaternion (x, y, z, w) about +y
    b.scene(b.node(mesh=mesh),
            b.node(camera=0, translation=[1.0, 0.5, 15.0],
                   rotation=[0.0, math.sin(half), 0.0, math.cos(half)]),
            b.node(camera=1, translation=[0.0, 0.0, 5.0]))
    return b.write_gltf(path)


def test_camera_from_file_looks_through_the_files_camera(tmp_path, gl_context):
    model = plane_with_cameras(tmp_path / "plane.gltf")
    depth = render_depth(tmp_path, "--camera-from-file", "0", scene=model)
    eye = np.array([1.0, 0.5, 15.0])
    # the node's -z turned 10 degrees about +y: towards -x
    forward = np.array([-math.sin(math.radians(10)), 0.0, -math.cos(math.radians(10))])
    np.testing.assert_allclose(covered_box(depth), expected_box(eye, eye + forward, fov=40),
                               atol=1.0)


def test_the_scene_file_names_the_files_camera(tmp_path, gl_context):
    model = plane_with_cameras(tmp_path / "plane.gltf")
    scene = tmp_path / "scene.toml"
    scene.write_text('model = "plane.gltf"\neffect = "none"\n[camera]\nfrom_file = 0\n')
    np.testing.assert_array_equal(render_depth(tmp_path, scene=scene),
                                  render_depth(tmp_path, "--camera-from-file", "0", scene=model))


@pytest.mark.parametrize("index, message", [
    (2, "camera 2 of the model file does not exist: it has 2 (0 to 1)"),
    (1, "camera 1 of the model file cannot be used: orthographic cameras are not drawn"),
])
def test_a_camera_the_file_lacks_or_kurv_cannot_draw_is_one_line(tmp_path, capsys, gl_context,
                                                                 index, message):
    model = plane_with_cameras(tmp_path / "plane.gltf")
    png = tmp_path / "p.png"
    assert main(["render", str(model), "--camera-from-file", str(index), "-o", str(png)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kurv: {model}: {message}") and err.count("\n") == 1
    assert not png.exists()


def test_a_model_without_cameras_says_so(tmp_path, capsys, gl_context):
    png = tmp_path / "p.png"
    assert main(["render", str(PLANE), "--camera-from-file", "0", "-o", str(png)]) == 2
    assert "camera 0 of the model file does not exist: it has none" in capsys.readouterr().err
    assert not png.exists()


@pytest.mark.parametrize("args, message", [
    (["--camera", "eye=1,2"], "--camera: camera.eye: expected a list of 3 numbers"),
    (["--camera", "eye"], "--camera: 'eye' is not of the form KEY=VALUE"),
    (["--camera", "colour=1"], "--camera: unknown key 'colour'"),
    (["--camera", "fov=200"], "--camera: camera.fov: 200 is out of range [1, 170] degrees"),
    (["--camera", "eye=0,0,0", "target=0,0,0"], "--camera: eye and target are the same point"),
    (["--camera", "eye=0,5,0", "target=0,0,0"], "--camera: up is parallel to the viewing "
     "direction"),
    (["--orbit", "30"], "--orbit: '30' is not of the form AZIMUTH,ELEVATION"),
    (["--orbit", "30,90"], "--orbit: elevation 90 is out of range [-89, 89] degrees"),
    (["--orbit", "nan,10"], "--orbit: azimuth and elevation must be finite numbers"),
    (["--orbit", "30,10", "--camera", "eye=1,2,3"], "--orbit: cannot be combined"),
    (["--camera-from-file", "0", "--orbit", "1,2"], "--camera-from-file: cannot be combined"),
    (["--camera-from-file", "-1"], "--camera-from-file: -1 is not a camera's index"),
])
def test_bad_camera_options_fail_in_one_line(tmp_path, capsys, gl_context, args, message):
    png = tmp_path / "p.png"
    assert main(["render", str(SCENES / "default.toml"), "-o", str(png), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kurv: {message}") and err.count("\n") == 1
    assert not png.exists()


def test_eye_alone_on_a_fitted_scene_asks_for_the_target(tmp_path, capsys, gl_context):
    png = tmp_path / "p.png"
    assert main(["render", str(SCENES / "default.toml"), "-o", str(png),
                 "--camera", "eye=1,2,3"]) == 2
    assert capsys.readouterr().err == ("kurv: --camera: give target= too (the scene's camera "
                                       "is fitted)\n")
    assert not png.exists()


@pytest.mark.parametrize("table, message", [
    ("orbit = [30]", "camera.orbit: expected [azimuth, elevation] in degrees"),
    ("orbit = [30, 95]", "camera.orbit: elevation 95 is out of range [-89, 89] degrees"),
    ("orbit = [30, 20]\ndirection = [1, 0, 0]", "camera.orbit and camera.direction both"),
    ("orbit = [30, 20]\neye = [0, 0, 5]", "camera.eye cannot be combined with fit = true"),
    ("orbit = [30, 20]\nup = [0, 0, 0]", "camera.up must be a finite, non-zero vector"),
    ("from_file = -1", "camera.from_file must be a camera's index"),
    ("from_file = 0\nfov = 30", "camera.from_file cannot be combined with camera.fov"),
])
def test_bad_orbit_and_file_camera_tables_name_the_key(tmp_path, table, message):
    from kurv.effects import default_config
    from kurv.engine.errors import SceneError
    from kurv.engine.scene.scene_file import SceneFile

    path = tmp_path / "scene.toml"
    path.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\n[camera]\n{table}\n')
    with pytest.raises(SceneError) as err:
        SceneFile.load(path, default_config())
    assert message in str(err.value) and str(err.value).startswith(str(path))


def test_a_scene_with_an_orbit_writes_back_the_same_camera(tmp_path, gl):
    from kurv.effects import default_config
    from kurv.engine.scene.loader import load_model
    from kurv.engine.scene.scene_file import SceneFile

    path = tmp_path / "scene.toml"
    path.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\n'
                    "[camera]\norbit = [-60.0, 10.0]\nfov = 30.0\n")
    scene = SceneFile.load(path, default_config())
    again = tmp_path / "again.toml"
    again.write_text(scene.to_toml())
    model = load_model(scene.model)
    assert SceneFile.load(again, default_config()).resolve_camera(model, 1.5) == \
        scene.resolve_camera(model, 1.5)
