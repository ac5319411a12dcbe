"""glTF features as the G-buffer draws them, on small files the tests build: vertex colours,
texCoord 1, KHR_texture_transform, each wrap mode, alpha mask, single-sided culling, and
animated poses (`kurv render --time`, `--frames`)."""

from __future__ import annotations

import io

import numpy as np
import pytest
from gltf_builder import GltfBuilder
from paths import SCENES
from PIL import Image
from refusal import refused

from kurv.effects import default_config, pipeline
from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.errors import SceneError
from kurv.engine.params import Override
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import AnimationSettings, SceneFile
from kurv.tools.cli import main
from kurv.tools.options import parse_override

QUAD = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
QUAD_UV = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)  # v = 0 at the image's top
CAMERA = dict(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), fov=45.0, near=0.1, far=10.0)
SIZE = (48, 48)


def _png(pixels: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(np.asarray(pixels, np.uint8)).save(out, format="PNG")
    return out.getvalue()


def quad(b: GltfBuilder, material: dict | None = None, uv=QUAD_UV, image=None, sampler=None,
         flip=False, **attributes) -> GltfBuilder:
    """A 2 x 2 quad at z = 0 facing +z (the camera), or facing away with `flip`."""
    tris = [[0, 2, 1], [0, 3, 2]] if flip else [[0, 1, 2], [0, 2, 3]]
    prim = {"attributes": {"POSITION": b.accessor(QUAD), **attributes},
            "indices": b.accessor(np.array(tris, np.uint32).reshape(-1, 1), "u4")}
    if uv is not None:
        prim["attributes"]["TEXCOORD_0"] = b.accessor(uv)
    if image is not None:
        b.add("images", {"bufferView": b.view(_png(image)), "mimeType": "image/png"})
        texture = {"source": 0}
        if sampler is not None:
            texture["sampler"] = b.add("samplers", sampler)
        b.add("textures", texture)
    if material is not None:
        prim["material"] = b.add("materials", material)
    b.add("meshes", {"primitives": [prim]})
    b.scene(b.node(mesh=len(b.doc["meshes"]) - 1))
    return b


def scene_file(path, camera, size, animation=None) -> SceneFile:
    """A scene of the model at `path` with an explicit camera."""
    config = FrameConfig.defaults(pipeline()).with_layer([Override(SETTINGS, "size", size)])
    return SceneFile(path=None, model=path, config=config, camera=dict(camera),
                     animation=animation)


def draw(render, tmp_path, b: GltfBuilder, name="m.gltf", **kwargs):
    path = b.write_gltf(tmp_path / name)
    return render(scene_file(path, CAMERA, SIZE), exports=("depth", "albedo"), **kwargs)


def _column(result, x_fraction: float) -> np.ndarray:
    """Albedo RGB at the image's middle row, `x_fraction` across the quad (0 left, 1 right)."""
    depth = result.arrays["depth"]
    cols = np.flatnonzero(depth[SIZE[1] // 2] > 0)
    x = int(round(cols[0] + x_fraction * (cols[-1] - cols[0])))
    return result.arrays["albedo"][SIZE[1] // 2, x]


def test_vertex_colours_multiply_the_base_colour_factor(render, tmp_path):
    b = GltfBuilder()
    colours = np.array([[1, 0.5, 0.25, 1]] * 4, np.float32)
    quad(b, {"pbrMetallicRoughness": {"baseColorFactor": [0.5, 1.0, 0.8, 1.0]}}, uv=None,
         COLOR_0=b.accessor(colours))
    result = draw(render, tmp_path, b)
    centre = result.arrays["albedo"][SIZE[1] // 2, SIZE[0] // 2]
    np.testing.assert_allclose(centre, [0.5, 0.5, 0.2], atol=1 / 255)


def test_texcoord_1_and_the_texture_transform_pick_the_texels(render, tmp_path):
    # A 2 x 1 texture: red on the left, blue on the right; nearest filtering.
    image = np.array([[[255, 0, 0], [0, 0, 255]]])
    nearest = {"magFilter": 9728, "minFilter": 9728}
    b = GltfBuilder()
    garbage = np.zeros((4, 2), np.float32) + 0.25  # TEXCOORD_0 would be all red
    quad(b, {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}}},
         uv=garbage, image=image, sampler=nearest, TEXCOORD_1=b.accessor(QUAD_UV))
    result = draw(render, tmp_path, b)
    np.testing.assert_allclose(_column(result, 0.1), [1, 0, 0], atol=1 / 255)
    np.testing.assert_allclose(_column(result, 0.9), [0, 0, 1], atol=1 / 255)
    # offset 0.5 in u swaps the halves (the sampler repeats)
    b = GltfBuilder()
    transform = {"KHR_texture_transform": {"offset": [0.5, 0]}}
    quad(b, {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
                                                           "extensions": transform}}},
         image=image, sampler=nearest)
    b.doc["extensionsUsed"] = b.doc["extensionsRequired"] = ["KHR_texture_transform"]
    result = draw(render, tmp_path, b, name="t.gltf")
    np.testing.assert_allclose(_column(result, 0.1), [0, 0, 1], atol=1 / 255)
    np.testing.assert_allclose(_column(result, 0.9), [1, 0, 0], atol=1 / 255)


def test_the_texture_transform_follows_the_extensions_example():
    from kurv.engine.scene.gltf_materials import TextureRef

    # The extension's example: offset [0, 1], rotation pi/2, scale 0.5 uses the lower left
    # quadrant of the image (u in [0, 0.5], v in [0.5, 1], v down), turned 90 degrees.
    ref = TextureRef(0, None, offset=(0.0, 1.0), rotation=np.pi / 2, scale=(0.5, 0.5))
    uv = ref.transform_uv(np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float))
    np.testing.assert_allclose(uv, [[0, 1], [0, 0.5], [0.5, 1], [0.5, 0.5]], atol=1e-12)


@pytest.mark.parametrize(("wrap", "expected"), [
    # u runs from -1 to 2 over the quad; the texture is red | blue. At u = -0.75, 0.25, 1.25,
    # 1.75: REPEAT reads red, red, red, blue; CLAMP_TO_EDGE red, red, blue, blue;
    # MIRRORED_REPEAT blue (mirror of 0.75), red, blue (mirror of 0.75), red (0.25).
    (10497, ["r", "r", "r", "b"]),
    (33071, ["r", "r", "b", "b"]),
    (33648, ["b", "r", "b", "r"]),
])
def test_each_wrap_mode(render, tmp_path, wrap, expected):
    image = np.array([[[255, 0, 0], [0, 0, 255]]])
    uv = np.array([[-1, 1], [2, 1], [2, 0], [-1, 0]], np.float32)
    b = GltfBuilder()
    quad(b, {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}, uv=uv, image=image,
         sampler={"magFilter": 9728, "minFilter": 9728, "wrapS": wrap, "wrapT": 33071})
    result = draw(render, tmp_path, b)
    colours = {"r": [1, 0, 0], "b": [0, 0, 1]}
    for u, name in zip((-0.75, 0.25, 1.25, 1.75), expected, strict=True):
        np.testing.assert_allclose(_column(result, (u + 1) / 3), colours[name], atol=1 / 255,
                                   err_msg=f"u = {u}")


def test_alpha_mask_cuts_the_g_buffer_at_the_cutoff(render, tmp_path):
    # Alpha rises from 0 to 255 across 16 texels; cutoff 0.5: the right half is kept.
    alpha = np.linspace(0, 255, 16).round()
    image = np.zeros((1, 16, 4))
    image[..., :3] = 200
    image[..., 3] = alpha
    b = GltfBuilder()
    quad(b, {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "alphaMode": "MASK",
             "alphaCutoff": 0.5}, image=image, sampler={"magFilter": 9728, "minFilter": 9728})
    result = draw(render, tmp_path, b)
    opaque = {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}
    full = draw(render, tmp_path, quad(GltfBuilder(), opaque, image=image,
                                       sampler={"magFilter": 9728, "minFilter": 9728}), "o.gltf")
    covered, whole = result.arrays["depth"] > 0, full.arrays["depth"] > 0
    cols = np.flatnonzero(whole[SIZE[1] // 2])
    # texel k covers u in [k/16, (k+1)/16); alpha k*17/255 >= 0.5 from texel 8 on
    texel = ((np.arange(SIZE[0]) - cols[0] + 0.5) / (cols[-1] - cols[0] + 1) * 16).astype(int)
    kept = whole[SIZE[1] // 2] & (alpha[np.clip(texel, 0, 15)] / 255 >= 0.5)
    np.testing.assert_array_equal(covered[SIZE[1] // 2], kept)
    assert covered.sum() < whole.sum() * 0.55


@pytest.mark.parametrize("double", [False, True])
def test_single_sided_back_faces_are_culled(render, tmp_path, double):
    b = GltfBuilder()
    quad(b, {"doubleSided": double}, uv=None, flip=True)
    result = draw(render, tmp_path, b, name=f"s{double}.gltf")
    assert (result.arrays["depth"] > 0).any() == double


# --- animation --------------------------------------------------------------------------------

def _strip_scene(tmp_path):
    from test_gltf_model import _two_bone_strip

    b, verts, weights = _two_bone_strip(tmp_path)
    path = b.write_gltf(tmp_path / "strip.gltf")
    cam = dict(eye=(1.0, 0.5, 6.0), target=(1.0, 0.5, 0.0), fov=45.0, near=0.1, far=20.0)
    return path, cam


def test_the_g_buffer_draws_the_pose_at_the_scene_time(render, tmp_path):
    path, cam = _strip_scene(tmp_path)
    rest = render(scene_file(path, cam, (64, 64)), exports=("depth",))
    posed_scene = scene_file(path, cam, (64, 64), AnimationSettings(time=2.0))
    posed = render(posed_scene, exports=("depth",))
    model = load_model(path)
    model.set_pose(0, 2.0)
    # The strip's tip turned up 90 degrees: the covered pixels' top edge is where the posed
    # vertices project (y_max = 1.0 at depth 6; tan 22.5 deg * 6 = 2.485 half height).
    for result, top in ((rest, 0.2), (posed, float(model.bounds[1][1]))):
        rows = np.flatnonzero((result.arrays["depth"] > 0).any(axis=1))
        y_top = (0.5 - (top - 0.5) / (2 * 6 * np.tan(np.radians(22.5)))) * 64
        assert abs(rows[0] - y_top) <= 1.0, (rows[0], y_top)
    assert model.bounds[1][1] == pytest.approx(1.0, abs=1e-6)


def test_kurv_render_time_and_frames(tmp_path, capsys, gl_context):
    path, _ = _strip_scene(tmp_path)
    depth = {}
    for t in (0.0, 2.0):
        status = main(["render", str(path), "--time", str(t), "-o", str(tmp_path / f"{t}.png"),
                       "--size", "32x32", "--aov", f"depth={tmp_path / f'{t}.npy'}"])
        assert status == 0
        depth[t] = np.load(tmp_path / f"{t}.npy")
    assert (np.abs(depth[0.0] - depth[2.0]) > 1e-3).sum() > 20  # two different poses
    status = main(["render", str(path), "--frames", "10", "--fps", "5", "-o",
                   str(tmp_path / "seq"), "--size", "32x32"])
    assert status == 0
    files = sorted((tmp_path / "seq").iterdir())
    assert [f.name for f in files] == [f"strip_{i:04d}.png" for i in range(10)]
    first, last = (np.asarray(Image.open(f)) for f in (files[0], files[-1]))
    assert np.abs(first.astype(int) - last).max() > 50
    status = main(["render", str(path), "--frames", "4", "--fps", "10", "-o",
                   str(tmp_path / "walk.gif"), "--size", "32x32"])
    gif = Image.open(tmp_path / "walk.gif")
    assert status == 0 and gif.n_frames == 4 and gif.info["duration"] == 100
    capsys.readouterr()
    status = main(["render", str(path), "--frames", "3", "-o", str(tmp_path / "x.png")])
    refused(status, capsys.readouterr().err, "needs -o FOLDER")


def test_cesium_man_walks(render):
    scene = SceneFile.load(SCENES / "cesium_man.toml", default_config())
    assert scene.animation == AnimationSettings(None, 0.5, 1.0)
    model = load_model(scene.model)
    assert model.animation.clips[0][1] == pytest.approx(2.0, abs=0.05)
    model.set_pose(0, 0.3)
    a = np.concatenate([b.vertices[:, :3] for b in model.batches])
    model.set_pose(0, 1.1)
    c = np.concatenate([b.vertices[:, :3] for b in model.batches])
    moved = np.linalg.norm(a - c, axis=1)
    assert moved.max() > 0.2 and np.median(moved) > 0.01  # legs and arms swing


@pytest.mark.parametrize(("table", "message"), [
    ('[animation]\nclip = "run"\n', "no animation 'run'"),
    ("[animation]\ntime = -1.0\n", "animation.time must be a number at least 0"),
    ("[animation]\nloop = true\n", "unknown key 'animation.loop'"),
    ("[animation]\nspeed = 1e9\n", "animation.speed must be a number from -100 to 100"),
])
def test_bad_animation_tables_are_one_line(tmp_path, table, message, offscreen, gl):
    path, _ = _strip_scene(tmp_path)
    scene_path = tmp_path / "a.toml"
    scene_path.write_text(f'model = "{path.name}"\n{table}')
    with pytest.raises(SceneError, match=message):
        offscreen.stage(SceneFile.load(scene_path, default_config()))


@pytest.mark.parametrize("tangents", [None, [1, 0, 0, 1], [0, 1, 0, -1]])
def test_a_normal_texture_turns_the_g_buffer_normal(render, tmp_path, tangents):
    # One texel holding the tangent-space normal (sin 30, sin 20, ...) scaled by 0.5: the
    # normal leans towards T by x and towards B = cross(N, T) * w by y.
    theta = np.radians([30.0, 20.0])
    tn = np.array([np.sin(theta[0]), np.sin(theta[1]), 0.0])
    tn[2] = np.sqrt(1 - tn[0] ** 2 - tn[1] ** 2)
    texel = np.round((tn * 0.5 + 0.5) * 255)
    b = GltfBuilder()
    extra = {} if tangents is None else {"TANGENT": b.accessor(np.tile(np.array(
        tangents, np.float32), (4, 1)))}
    quad(b, {"normalTexture": {"index": 0, "scale": 0.5}}, image=texel.reshape(1, 1, 3),
         **extra)
    path = b.write_gltf(tmp_path / "n.gltf")
    # The normal target holds the mapped normal when the AO effect asks for it (by default it
    # holds the geometric one, test_ao_effects.py).
    result = render(scene_file(path, CAMERA, SIZE), exports=("normal",),
                    overrides=[parse_override("curvature_ao.normal_map=true")])
    n = result.arrays["normal"][SIZE[1] // 2, SIZE[0] // 2]
    decoded = texel / 255 * 2 - 1
    decoded[:2] *= 0.5
    # Without a TANGENT the generated one follows +u (world +x here: u runs left to right)
    # and, with v running down the image, the bitangent points up (+y): w = +1.
    t = np.array([1.0, 0, 0]) if tangents is None else np.array(tangents[:3], float)
    w = 1.0 if tangents is None else tangents[3]
    bt = np.cross([0, 0, 1.0], t) * w
    expected = decoded[0] * t + decoded[1] * bt + decoded[2] * np.array([0, 0, 1.0])
    np.testing.assert_allclose(n, expected / np.linalg.norm(expected), atol=2e-3)


def test_emissive_adds_to_the_lit_image_and_baked_occlusion_has_its_view(render, tmp_path):
    from kurv.engine.params import Override

    # Occlusion texel 102 / 255 = 0.4 at strength 0.5: baked = 1 + 0.5 (0.4 - 1) = 0.7.
    image = np.full((1, 1, 3), 102)
    b = GltfBuilder()
    quad(b, {"emissiveFactor": [0.2, 0.4, 0.6], "occlusionTexture": {"index": 0,
                                                                     "strength": 0.5},
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 1.5}}},
         image=image)
    path = b.write_gltf(tmp_path / "e.gltf")
    dark = [Override("composite", "ambient", 0.0), Override("composite", "key", 0.0)]
    lit = render(scene_file(path, CAMERA, SIZE), overrides=dark, effect="none")
    centre = lit.image[SIZE[1] // 2, SIZE[0] // 2].astype(float) / 255
    linear = np.array([0.3, 0.6, 0.9])  # emissive x strength 1.5
    srgb = np.where(linear <= 0.0031308, linear * 12.92, 1.055 * linear ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(centre, srgb, atol=1.5 / 255)
    baked = render(scene_file(path, CAMERA, SIZE), view="baked", effect="none")
    assert baked.image[SIZE[1] // 2, SIZE[0] // 2, 0] == pytest.approx(0.7 * 255, abs=1.5)
    # With baked_ao = 1 the ambient term is multiplied by 0.7 (albedo 1, no AO, no key).
    ambient = [Override("composite", "ambient", 0.5), Override("composite", "key", 0.0),
               Override("composite", "baked_ao", 1.0)]
    b = GltfBuilder()
    quad(b, {"occlusionTexture": {"index": 0, "strength": 0.5}}, image=image)
    path = b.write_gltf(tmp_path / "o.gltf")
    shaded = render(scene_file(path, CAMERA, SIZE), overrides=ambient, effect="none")
    value = shaded.image[SIZE[1] // 2, SIZE[0] // 2, 0] / 255
    expected = 0.5 * 0.7
    assert value == pytest.approx(1.055 * expected ** (1 / 2.4) - 0.055, abs=1.5 / 255)


def test_the_demo_plays_cesium_man_and_a_pauses_it(gl_context, tmp_path):
    from demo_driver import FRAME_TIME, DemoDriver

    from kurv.tools.demo.options import DemoOptions

    driver = DemoDriver(DemoOptions(scene=SCENES / "cesium_man.toml", size=(640, 480),
                                    vsync=False, ui=True, shot_dir=tmp_path))
    try:
        s = driver.session
        assert s.playing and s.clip == 0
        start = s.clip_time
        driver.frame(4)
        assert s.clip_time == pytest.approx(start + 4 * FRAME_TIME)  # speed 1
        assert s.model.pose_time == s.clip_time
        first = driver.image().copy()
        driver.frame(6)
        assert np.abs(driver.image().astype(int) - first).max() > 50  # he walked on
        driver.key("A")  # pause
        paused = s.clip_time
        driver.frame(3)
        assert not s.playing and s.clip_time == paused
        assert {"clip", "play", "clip_time"} <= set(driver.rects)  # the panel's scrubber
        s.set_clip_time(1.25)
        driver.frame()
        assert s.model.pose_time == 1.25 and not s.playing
        assert s.file_cameras() == []  # CesiumMan has none
        assert driver.app.gl_errors == []
    finally:
        driver.close()


def test_kurv_render_of_cesium_man_at_two_times_gives_two_poses(tmp_path, capsys, gl_context):
    depth = {}
    for t in ("0.3", "1.1"):
        status = main(["render", str(SCENES / "cesium_man.toml"), "--time", t, "--size",
                       "64x64", "-o", str(tmp_path / f"{t}.png"), "--effect", "none",
                       "--aov", f"depth={tmp_path / f'{t}.npy'}"])
        assert status == 0
        depth[t] = np.load(tmp_path / f"{t}.npy")
    changed = (depth["0.3"] > 0) != (depth["1.1"] > 0)
    assert changed.sum() > 30  # the silhouette moved: arms and legs swing


def test_alpha_blend_is_drawn_over_the_opaque_image_and_occludes_nothing(render, tmp_path):
    from kurv.engine.params import Override

    b = GltfBuilder()
    near = QUAD * [0.5, 0.5, 1] + [0, 0, 1]  # a smaller quad in front, at z = 1
    for positions, colour, mode in ((QUAD, [0, 0, 1, 1], "OPAQUE"),
                                    (near, [1, 0, 0, 0.25], "BLEND")):
        prim = {"attributes": {"POSITION": b.accessor(positions)},
                "indices": b.accessor(np.array([[0], [1], [2], [0], [2], [3]], np.uint32),
                                      "u4"),
                "material": b.add("materials", {"alphaMode": mode, "pbrMetallicRoughness": {
                    "baseColorFactor": colour}})}
        b.add("meshes", {"primitives": [prim]})
    b.scene(b.node(mesh=0), b.node(mesh=1))
    path = b.write_gltf(tmp_path / "blend.gltf")
    flat = [Override("composite", "ambient", 1.0), Override("composite", "key", 0.0)]
    result = render(scene_file(path, CAMERA, SIZE), exports=("depth",), overrides=flat,
                    effect="none")
    centre = result.image[SIZE[1] // 2, SIZE[0] // 2].astype(float) / 255
    linear = np.array([0.25, 0, 0.75])  # red x 0.25 over blue x 0.75
    srgb = np.where(linear <= 0.0031308, linear * 12.92, 1.055 * linear ** (1 / 2.4) - 0.055)
    np.testing.assert_allclose(centre, srgb, atol=1.5 / 255)
    # the G-buffer holds only the opaque quad: depth 3 at the centre, not 2
    assert result.arrays["depth"][SIZE[1] // 2, SIZE[0] // 2] == pytest.approx(3.0, rel=1e-3)
    edge = result.image[SIZE[1] // 2, 6].astype(float) / 255  # outside the small quad
    np.testing.assert_allclose(edge, [0, 0, 1], atol=1.5 / 255)


def test_blended_triangles_are_sorted_back_to_front(render, tmp_path):
    from kurv.engine.params import Override

    b = GltfBuilder()
    # One BLEND primitive: a green quad at z = 1 listed before a red one at z = 0.5 (file
    # order is front to back; drawn back to front, green ends up on top).
    quads = np.concatenate([QUAD * [0.5, 0.5, 1] + [0, 0, 1], QUAD * [0.5, 0.5, 1] + [0, 0, .5]])
    colours = np.repeat(np.array([[0, 1, 0, 0.5], [1, 0, 0, 0.5]], np.float32), 4, axis=0)
    tris = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], np.uint32).reshape(-1, 1)
    prim = {"attributes": {"POSITION": b.accessor(quads.astype(np.float32)),
                           "COLOR_0": b.accessor(colours)},
            "indices": b.accessor(tris, "u4"),
            "material": b.add("materials", {"alphaMode": "BLEND", "doubleSided": True})}
    b.add("meshes", {"primitives": [prim]})
    quad(b, {"pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1]}}, uv=None)  # mesh 1
    b.scene(b.node(mesh=1), b.node(mesh=0))  # the blue backdrop at z = 0 and the blend
    path = b.write_gltf(tmp_path / "sorted.gltf")
    flat = [Override("composite", "ambient", 1.0), Override("composite", "key", 0.0)]
    result = render(scene_file(path, CAMERA, SIZE), overrides=flat, effect="none")
    centre = result.image[SIZE[1] // 2, SIZE[0] // 2].astype(float) / 255
    linear = np.array([0.25, 0.5, 0.25])  # green over (red over blue)
    srgb = 1.055 * linear ** (1 / 2.4) - 0.055
    np.testing.assert_allclose(centre, srgb, atol=1.5 / 255)


def test_the_demo_looks_through_the_files_camera(gl_context, tmp_path):
    from demo_driver import DemoDriver

    from kurv.tools.demo.options import DemoOptions

    b = quad(GltfBuilder(), {}, uv=None)
    b.add("cameras", {"type": "perspective", "name": "front",
                      "perspective": {"yfov": 0.5, "znear": 0.1, "zfar": 20}})
    b.doc["scenes"][0]["nodes"].append(b.node(camera=0, translation=[0.5, 0.0, 6.0]))
    path = b.write_gltf(tmp_path / "cam.gltf")
    driver = DemoDriver(DemoOptions(scene=path, size=(320, 240), vsync=False, ui=True,
                                    shot_dir=tmp_path))
    try:
        s = driver.session
        driver.frame(3)  # the panel lays itself out
        (front,) = s.file_cameras()
        assert front.name == "front" and "file_camera" in driver.rects
        s.use_file_camera(0)
        camera = s.camera()
        np.testing.assert_allclose(camera.eye, [0.5, 0, 6], atol=1e-9)
        assert camera.fov == pytest.approx(np.degrees(0.5))
        driver.frame()
        assert driver.app.gl_errors == []
    finally:
        driver.close()
