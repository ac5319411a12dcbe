"""Motion vectors, history resources and temporal accumulation (docs/motion.md).

Closed forms: the motion of a plane under a known camera move and of a morphed or skinned
vertex moved by a known amount; the history a static view reprojects is last frame's AO at the
same pixel; a newly uncovered pixel takes the current value; a reset, a resize or a cut starts
the history again; accumulated GTAO converges toward the same effect with many more slices.
"""

from __future__ import annotations

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from paths import SCENES

from kurv.effects import default_config, pipeline
from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.params import Override
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile

SIZE = (160, 120)


def _scene(name: str) -> SceneFile:
    return SceneFile.load(SCENES / name, default_config())


def _pixel_of(camera: Camera, size, points: np.ndarray) -> np.ndarray:
    """Window coordinates (x right, y up, pixel centres at .5) of world `points`."""
    w, h = size
    m = camera.projection64(w / h) @ camera.view_matrix64()
    clip = np.c_[points, np.ones(len(points))] @ m.T
    ndc = clip[:, :2] / clip[:, 3:4]
    return (ndc * 0.5 + 0.5) * np.array([w, h])


def _world_points(camera: Camera, size, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The world point under every pixel centre with geometry (depth > 0), and its window
    coordinates. `depth` is an exported array (row 0 at the top)."""
    w, h = size
    rows, cols = np.nonzero(depth > 0)
    x = cols + 0.5
    y = (h - 1 - rows) + 0.5  # window y is up
    proj = camera.projection64(w / h)
    d = depth[rows, cols].astype(np.float64)
    ndc = np.stack([x / w * 2 - 1, y / h * 2 - 1], axis=1)
    view = np.stack([(ndc[:, 0] + proj[0, 2]) / proj[0, 0] * d,
                     (ndc[:, 1] + proj[1, 2]) / proj[1, 1] * d, -d], axis=1)
    inv_view = np.linalg.inv(camera.view_matrix64())
    world = np.c_[view, np.ones(len(view))] @ inv_view.T
    return world[:, :3], np.stack([x, y], axis=1)


# -- history resources in the graph ------------------------------------------------------------


# (the graph's side of history resources is tested in tests/test_graph.py)


# -- motion vectors ------------------------------------------------------------------------------


def test_motion_vectors_of_a_plane_under_a_known_camera_move(offscreen, gl):
    scene = _scene("plane.toml")
    a = Camera(eye=(0.0, 0.0, 2.0), target=(0.0, 0.0, 0.0), fov=45.0, near=0.1, far=10.0)
    # a translation and a turn: the eye moves right and up, and looks at another point
    b = Camera(eye=(0.15, 0.1, 2.2), target=(0.05, -0.02, 0.0), fov=45.0, near=0.1, far=10.0)
    stage = offscreen.stage(scene, size=SIZE, camera=a)
    offscreen.reset_history()
    first = offscreen.render(stage, ("motion", "depth")).arrays
    assert np.abs(first["motion"][..., :2]).max() < 1e-4  # frame 0: nothing moved (float rounding)
    stage = stage.with_camera(b)
    now = offscreen.render(stage, ("motion", "depth")).arrays
    world, px = _world_points(b, SIZE, now["depth"])
    expected = px - _pixel_of(a, SIZE, world)
    rows, cols = np.nonzero(now["depth"] > 0)
    got = now["motion"][rows, cols, :2]
    assert len(got) > 0.9 * SIZE[0] * SIZE[1]
    assert np.abs(expected).max() > 5  # a real move, several pixels
    np.testing.assert_allclose(got, expected, atol=2e-3)
    # z: the depth each point had in camera a
    view_a = np.c_[world, np.ones(len(world))] @ a.view_matrix64().T
    np.testing.assert_allclose(now["motion"][rows, cols, 2], -view_a[:, 2], rtol=1e-5)


def _morph_plane(path, shift):
    """A unit quad at z = 0 with one morph target moving every vertex by `shift` and an
    animation of its weight from 0 at t = 0 to 1 at t = 1 (LINEAR)."""
    b = GltfBuilder()
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    prim = {"attributes": {"POSITION": b.accessor(quad),
                           "NORMAL": b.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32))},
            "indices": b.accessor(np.array([[0, 1, 2], [0, 2, 3]], np.uint32).reshape(-1, 1),
                                  "u4"),
            "targets": [{"POSITION": b.accessor(np.tile(shift, (4, 1)).astype(np.float32))}]}
    b.add("meshes", {"primitives": [prim], "weights": [0.0]})
    b.scene(b.node(mesh=0))
    b.add("animations", {"samplers": [{"input": b.accessor(np.array([[0], [1]], np.float32)),
                                       "output": b.accessor(np.array([[0], [1]], np.float32))}],
                         "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]})
    return b.write_gltf(path)


def test_motion_vectors_of_a_morphed_surface_moved_by_a_known_amount(offscreen, gl, tmp_path):
    shift = np.array([0.3, -0.2, 0.0])
    path = _morph_plane(tmp_path / "morph.gltf", shift)
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fov=45.0, near=0.1, far=10.0)
    config = FrameConfig.defaults(pipeline()).with_layer([Override(SETTINGS, "size", tuple(SIZE))])
    scene = SceneFile(path=None, model=path, config=config, camera=None,
                      animation=None)
    stage = offscreen.stage(scene, camera=camera, time=0.25)
    offscreen.reset_history()
    offscreen.render(stage, ("motion",))
    stage = stage.with_pose(0, 0.75)  # the weight goes 0.25 -> 0.75: half the shift
    now = offscreen.render(stage, ("motion", "depth")).arrays
    world, px = _world_points(camera, SIZE, now["depth"])
    expected = px - _pixel_of(camera, SIZE, world - 0.5 * shift)
    rows, cols = np.nonzero(now["depth"] > 0)
    # the closed form: a shift parallel to the image plane at depth 3 moves every point by
    # shift x focal / 3 pixels
    focal = 0.5 * SIZE[1] / np.tan(np.radians(45.0) / 2)
    np.testing.assert_allclose(expected, np.tile(0.5 * shift[:2] * focal / 3, (len(rows), 1)),
                               atol=1e-6)
    np.testing.assert_allclose(now["motion"][rows, cols, :2], expected, atol=2e-3)
    # the pose held: no motion
    still = offscreen.render(stage, ("motion",)).arrays["motion"][..., :2]
    assert np.abs(still).max() < 1e-4


def _skinned_plane(path, translation):
    """A unit quad at z = 0 skinned wholly to one joint, whose translation is animated from 0
    at t = 0 to `translation` at t = 1 (LINEAR); the bind pose is the identity."""
    b = GltfBuilder()
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    prim = {"attributes": {"POSITION": b.accessor(quad),
                           "NORMAL": b.accessor(np.tile([0, 0, 1], (4, 1)).astype(np.float32)),
                           "JOINTS_0": b.accessor(np.zeros((4, 4), np.uint8), "u1", "VEC4"),
                           "WEIGHTS_0": b.accessor(np.tile([1, 0, 0, 0], (4, 1))
                                                   .astype(np.float32))},
            "indices": b.accessor(np.array([[0, 1, 2], [0, 2, 3]], np.uint32).reshape(-1, 1),
                                  "u4")}
    b.add("meshes", {"primitives": [prim]})
    ibm = np.eye(4, dtype=np.float32).reshape(1, 16)
    b.add("skins", {"joints": [1], "inverseBindMatrices": b.accessor(ibm, type_="MAT4")})
    root = b.node(mesh=0, skin=0)
    joint = b.node(translation=[0, 0, 0])
    b.scene(root, joint)
    keys = np.array([[0, 0, 0], translation], np.float32)
    b.add("animations", {"samplers": [{"input": b.accessor(np.array([[0], [1]], np.float32)),
                                       "output": b.accessor(keys)}],
                         "channels": [{"sampler": 0,
                                       "target": {"node": joint, "path": "translation"}}]})
    return b.write_gltf(path)


def test_motion_vectors_of_a_skinned_surface_moved_by_its_joint(offscreen, gl, tmp_path):
    translation = np.array([-0.4, 0.3, 0.5])  # towards the camera too: depth changes
    path = _skinned_plane(tmp_path / "skin.gltf", translation)
    camera = Camera(eye=(0.3, 0.2, 3.0), target=(0.0, 0.0, 0.0), fov=45.0, near=0.1, far=10.0)
    config = FrameConfig.defaults(pipeline()).with_layer([Override(SETTINGS, "size", tuple(SIZE))])
    scene = SceneFile(path=None, model=path, config=config, camera=None, animation=None)
    stage = offscreen.stage(scene, camera=camera, time=0.2)
    offscreen.reset_history()
    offscreen.render(stage)
    stage = stage.with_pose(0, 0.6)  # the joint moves 0.4 x translation
    now = offscreen.render(stage, ("motion", "depth")).arrays
    world, px = _world_points(camera, SIZE, now["depth"])
    expected = px - _pixel_of(camera, SIZE, world - 0.4 * translation)
    rows, cols = np.nonzero(now["depth"] > 0)
    assert np.abs(expected).max() > 3
    np.testing.assert_allclose(now["motion"][rows, cols, :2], expected, atol=2e-3)


# -- temporal accumulation ---------------------------------------------------------------------


def _accumulating(effect: str, **params) -> list[Override]:
    return [Override(effect, "accumulate", True), Override(effect, "blur", False),
            *(Override(effect, k, v) for k, v in params.items())]


def test_frame_zero_of_an_accumulation_is_the_effect_itself(offscreen, gl):
    scene = _scene("default.toml")
    for effect in ("ssao", "hbao", "gtao", "curvature_ao"):
        stage = offscreen.stage(scene, size=SIZE, effect=effect,
                                overrides=[Override(effect, "blur", False)])
        plain = offscreen.render(stage, ("ao",)).arrays["ao"]
        stage = offscreen.stage(scene, size=SIZE, effect=effect, overrides=_accumulating(effect))
        offscreen.reset_history()
        first = offscreen.render(stage, ("ao",)).arrays["ao"]
        np.testing.assert_array_equal(first, plain)


def _previous_depths(camera_prev: Camera, camera: Camera, depth: np.ndarray) -> np.ndarray:
    """The linear depth in `camera_prev` of the point under each pixel of `camera`'s frame
    (0 on the background): the motion buffer's z, which the export leaves out."""
    world, _ = _world_points(camera, SIZE, depth)
    view = np.c_[world, np.ones(len(world))] @ camera_prev.view_matrix64().T
    out = np.zeros_like(depth)
    out[depth > 0] = -view[:, 2]
    return out


def _taps(motion: np.ndarray, depth: np.ndarray):
    """The four bilinear taps of the history at each covered pixel's reprojected position:
    (rows, cols of the pixels, inside (bool), [(row, col, weight)] per tap)."""
    h, w = depth.shape
    rows, cols = np.nonzero(depth > 0)
    x = cols + 0.5 - motion[rows, cols, 0] - 0.5  # texel-index coordinates, y up
    y = (h - 1 - rows) + 0.5 - motion[rows, cols, 1] - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    inside = (x0 >= 0) & (y0 >= 0) & (x0 + 1 < w) & (y0 + 1 < h)
    x0, y0 = np.where(inside, x0, 0), np.where(inside, y0, 0)
    taps = [(h - 1 - (y0 + j), x0 + i, (fx if i else 1 - fx) * (fy if j else 1 - fy))
            for j in (0, 1) for i in (0, 1)]
    return rows, cols, inside, taps


def _world_normals(camera: Camera, normal: np.ndarray) -> np.ndarray:
    return normal @ camera.view_matrix64()[:3, :3]  # the inverse of a rotation: its transpose


def _bilinear_history(prev: dict, now: dict, camera_prev: Camera, camera: Camera):
    """What the accumulation reads as history, computed here: last frame's AO (``prev``'s
    exported ao_raw) bilinearly at each pixel's reprojected position, for the pixels whose four
    taps all show the same surface (depth within 1 % of where the point was, normals within
    25 degrees); (mask, values)."""
    depth = now["depth"]
    expected_depth = _previous_depths(camera_prev, camera, depth)
    rows, cols, ok, taps = _taps(now["motion"], depth)
    z = expected_depth[rows, cols]
    n = _world_normals(camera, now["normal"])[rows, cols]
    n_prev = _world_normals(camera_prev, prev["normal"])
    value = np.zeros(len(rows))
    for r, c, weight in taps:
        ok &= np.abs(prev["depth"][r, c] - z) < 0.01 * z
        ok &= np.sum(n_prev[r, c] * n, axis=1) > 0.9
        value += weight * prev["ao_raw"][r, c]
    mask = np.zeros_like(depth, dtype=bool)
    mask[rows[ok], cols[ok]] = True
    out = np.zeros_like(depth)
    out[rows, cols] = value
    return mask, out


ORBIT_A = Camera(eye=(1.2, 0.6, 2.0), target=(0.0, 0.1, 0.0), fov=40.0, near=0.05, far=20.0)


def _turned(camera: Camera, degrees: float) -> Camera:
    from kurv.engine.reference.temporal import orbit_cameras

    return orbit_cameras(camera, 2, degrees)[1]


def _fitted(offscreen, scene) -> Camera:
    """The scene's own camera, fitted for SIZE."""
    return scene.resolve_camera(offscreen.load_model(scene.model), SIZE[0] / SIZE[1])


def _plain(offscreen, scene, effect: str, cameras: dict[str, Camera],
           exports: tuple[str, ...]) -> dict[str, dict[str, np.ndarray]]:
    """Each named camera's frame of `effect` without any history: its `exports`."""
    return {name: offscreen.render(offscreen.stage(scene, size=SIZE, effect=effect,
                                                   camera=camera), exports).arrays
            for name, camera in cameras.items()}


def test_a_static_scene_under_camera_motion_reprojects_the_previous_ao(offscreen, gl):
    # Curvature AO is deterministic: frame 1's own estimate is the plain render from camera b,
    # and with the plain mean (blend below 1/2) and no clamp the output is (history + A_1) / 2.
    scene = _scene("default.toml")
    effect = "curvature_ao"
    a = _fitted(offscreen, scene)
    b = _turned(a, 4.0)
    plain = _plain(offscreen, scene, effect, {"a": a, "b": b}, ("ao_raw", "depth", "normal"))
    stage = offscreen.stage(scene, size=SIZE, effect=effect, camera=a, overrides=[
        *_accumulating(effect), Override("temporal", "clamp", False)])
    offscreen.reset_history()
    offscreen.render(stage, ("ao_raw",))
    stage = stage.with_camera(b)
    out = offscreen.render(stage, ("ao_raw", "motion", "depth", "normal")).arrays
    history = 2.0 * out["ao_raw"] - plain["b"]["ao_raw"]
    mask, expected = _bilinear_history(plain["a"], out, a, b)
    assert mask.sum() > 0.5 * np.count_nonzero(out["depth"])
    assert np.abs(out["motion"][mask, :2]).max() > 2  # the view really turned
    # half floats in the history: A to about 5e-4, twice that after the subtraction
    np.testing.assert_allclose(history[mask], expected[mask], atol=3e-3)


def test_the_cameras_motion_from_the_depth_is_the_g_buffers(offscreen, gl):
    # A static scene's accumulation computes the camera's motion itself (MOTION_FROM_DEPTH);
    # exporting the motion makes the G-buffer write it and the pass read it instead.
    scene = _scene("default.toml")
    effect = "gtao"
    a = _fitted(offscreen, scene)
    results = []
    for exports in ((), ("motion",)):
        stage = offscreen.stage(scene, size=SIZE, effect=effect, camera=a,
                                overrides=_accumulating(effect, slices=1, steps=2))
        offscreen.reset_history()
        for k in range(4):
            stage = stage.with_camera(_turned(a, 2.0 * k))
            out = offscreen.render(stage, ("ao_raw", *exports)).arrays["ao_raw"]
        passes = [p.name for p in offscreen.renderer.last_graph.passes]
        results.append(out)
        assert "temporal" in passes
    # the two motions differ by float rounding only; a tap on the edge of the depth test may
    # flip, so compare the bulk
    differ = np.abs(results[0] - results[1]) > 2e-3
    assert differ.mean() < 0.002
    assert np.abs(results[0] - results[1]).max() < 0.5


def test_a_newly_uncovered_pixel_takes_the_current_value(offscreen, gl, tmp_path):
    # The dragon turned 12 degrees: its nearer parts uncover farther ones.
    scene = _scene("default.toml")
    effect = "curvature_ao"
    a = _fitted(offscreen, scene)
    b = _turned(a, 12.0)
    plain = _plain(offscreen, scene, effect, {"a": a, "b": b}, ("ao_raw", "depth"))
    stage = offscreen.stage(scene, size=SIZE, effect=effect, camera=a,
                            overrides=_accumulating(effect))
    offscreen.reset_history()
    offscreen.render(stage)
    stage = stage.with_camera(b)
    out = offscreen.render(stage, ("ao_raw", "motion", "depth")).arrays
    # pixels whose point was hidden in view a: all four taps show the background or something
    # nearer than the widest tolerance the pass allows (1 % + 1.5 x 8 pixel footprints)
    rows, cols, inside, taps = _taps(out["motion"], out["depth"])
    z = _previous_depths(a, b, out["depth"])[rows, cols]
    focal = 0.5 * SIZE[1] / np.tan(np.radians(a.fov) / 2)
    hidden = inside.copy()
    for r, c, _ in taps:
        seen = plain["a"]["depth"][r, c]
        hidden &= seen < z * (1 - 0.01 - 1.5 * 8 / focal)
    assert hidden.sum() > 15
    rr, cc = rows[hidden], cols[hidden]
    np.testing.assert_array_equal(out["ao_raw"][rr, cc], plain["b"]["ao_raw"][rr, cc])
    # and where the point was visible, the history took part (the result differs somewhere)
    assert not np.array_equal(out["ao_raw"], plain["b"]["ao_raw"])


def test_a_reset_a_resize_or_a_new_configuration_starts_the_history_again(offscreen, gl):
    scene = _scene("default.toml")
    effect = "gtao"
    overrides = _accumulating(effect, slices=1, steps=2)

    def stage_of(size):
        return offscreen.stage(scene, size=size, effect=effect, overrides=overrides)

    def ao(stage):
        return offscreen.render(stage, ("ao_raw",)).arrays["ao_raw"]

    stage = stage_of(SIZE)
    offscreen.reset_history()
    fresh = ao(stage)
    later = [ao(stage) for _ in range(3)][-1]
    assert np.abs(later - fresh).max() > 0.05  # three more frames accumulated
    offscreen.reset_history()  # a cut
    np.testing.assert_array_equal(ao(stage), fresh)
    offscreen.render(stage)
    small = stage_of((120, 90))
    other = ao(small)
    offscreen.render(stage)
    np.testing.assert_array_equal(ao(small), other)  # a resize
    assert offscreen.renderer.frame_index == 1
    # Another configuration, as a value, starts a new sequence; a moved camera continues one.
    ao(stage)
    assert offscreen.renderer.frame_index == 1
    turned = stage.with_camera(_turned(stage.camera, 1.0))
    ao(turned)
    assert offscreen.renderer.frame_index == 2
    blended = turned.with_config(turned.config.with_layer([Override("temporal", "blend", 0.5)]))
    ao(blended)
    assert offscreen.renderer.frame_index == 1
    # a frame drawn through the Renderer by another (the profiler's) breaks the sequence too
    from kurv.engine.render.offscreen import HeadlessTarget

    target = HeadlessTarget(offscreen.ctx, SIZE)
    offscreen.renderer.render(target.framebuffer, SIZE, blended.camera, blended.config)
    target.release()
    ao(blended)
    assert offscreen.renderer.frame_index == 1


def test_accumulated_gtao_converges_toward_many_slices(offscreen, gl):
    scene = _scene("default.toml")
    effect = "gtao"
    stage = offscreen.stage(scene, size=SIZE, effect=effect,
                            overrides=[Override(effect, "blur", False),
                                       Override(effect, "slices", 16),
                                       Override(effect, "steps", 2)])
    many = offscreen.render(stage, ("ao_raw",)).arrays["ao_raw"]
    stage = offscreen.stage(scene, size=SIZE, effect=effect,
                            overrides=[*_accumulating(effect, slices=1, steps=2),
                                       Override("temporal", "blend", 0.02)])
    offscreen.reset_history()
    frames = [offscreen.render(stage, ("ao_raw",)).arrays["ao_raw"] for _ in range(32)]
    covered = many > 0
    error = [float(np.abs(f - many)[covered].mean()) for f in frames]
    assert error[-1] < 0.35 * error[0]
    assert error[7] < 0.6 * error[0]


def test_no_gl_object_leaks_across_frames_with_history(offscreen, gl):
    from gl_objects import count_gl_objects

    scene = _scene("default.toml")
    sizes = ((64, 48), (80, 60))
    configs = [(e, s) for e in ("gtao", "ssao", "hbao") for s in sizes]

    def run():
        for effect, size in configs:
            stage = offscreen.stage(scene, size=size, effect=effect,
                                    overrides=_accumulating(effect))
            for _ in range(3):
                offscreen.render(stage, ("ao", "motion"))
            stage = offscreen.stage(scene, size=size, effect=effect,
                                    overrides=[Override(effect, "accumulate", False)])
            offscreen.render(stage)

    run()
    before = count_gl_objects(gl)
    run()
    run()
    assert count_gl_objects(gl) == before


def test_a_clip_follows_the_files_animated_camera(offscreen, gl, tmp_path):
    # A static quad seen through the file's camera, whose node the clip moves 0.5 along x per
    # second: `kurv compare --motion clip:...` renders each frame from where the clip put it.
    from kurv.tools.motion_compare import MotionSequence, sequence_views

    b = GltfBuilder()
    quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    b.mesh(quad, np.array([[0, 1, 2], [0, 2, 3]], np.uint32).reshape(-1, 1))
    b.add("cameras", {"type": "perspective",
                      "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 20.0}})
    b.node(mesh=0)
    b.node(camera=0, translation=[0, 0, 3])
    b.scene(0, 1)
    keys = np.array([[0, 0, 3], [0.5, 0, 3]], np.float32)
    b.add("animations", {"samplers": [{"input": b.accessor(np.array([[0], [1]], np.float32)),
                                       "output": b.accessor(keys)}],
                         "channels": [{"sampler": 0, "target": {"node": 1,
                                                                 "path": "translation"}}]})
    path = b.write_gltf(tmp_path / "camera_path.gltf")
    (tmp_path / "path.toml").write_text(f'model = "{path.name}"\nsize = [160, 120]\n\n'
                                        "[camera]\nfrom_file = 0\n")
    scene = SceneFile.load(tmp_path / "path.toml", default_config())
    stage = offscreen.stage(scene)
    _, times, cameras = sequence_views(stage, MotionSequence.parse("clip:3:4"))
    assert times == pytest.approx([0.0, 0.25, 0.5])
    assert [c.eye[0] for c in cameras] == pytest.approx([0.0, 0.125, 0.25])
