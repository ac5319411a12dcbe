"""AO at half resolution (``ao_resolution = half``, effects/half_resolution.py): one frame
setting for every AO effect, the half-size passes between a downsample and a depth-aware
upsample, and AO values that stay those of full resolution where they are known."""

from __future__ import annotations

import numpy as np
import pytest
from ao_helpers import render_ao
from paths import SCENES

from kurv.effects import ao_effect_names, default_config, pipeline, registry
from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import parse_override
from kurv.tools.variants import parse_variants

AO_EFFECTS = [name for name in ao_effect_names() if name != "none"]


def test_ao_resolution_is_declared_once_for_every_layer(tmp_path):
    scene = tmp_path / "half.toml"
    scene.write_text(f'model = "{SCENES / "assets/analytic/plane.glb"}"\nao_resolution = "half"\n')
    config = SceneFile.load(scene, default_config()).config
    assert config.settings.ao_resolution == "half"
    assert config.to_dict()["settings"]["ao_resolution"] == "half"  # JSON and scene files
    defaults = FrameConfig.defaults(pipeline())
    assert defaults.settings.ao_resolution == "full"
    with pytest.raises(ParamError, match="ao_resolution"):
        defaults.with_layer([Override(SETTINGS, "ao_resolution", "quarter")])
    variant, = parse_variants("ssao[ao_resolution=half,samples=8]", registry())
    assert variant.settings == (("ao_resolution", "half"),)
    assert [o.name for o in variant.overrides] == ["samples"]
    with pytest.raises(KurvError, match="ao_resolution"):
        parse_variants("ssao[ao_resolution=third]", registry())


def _live(offscreen, effect, *settings, exports=()):
    stage = offscreen.stage(SceneFile.load(SCENES / "plane.toml", default_config()),
                            effect=effect, size=(64, 48), ao_resolution="half",
                            overrides=[parse_override(s) for s in settings])
    config = stage.config
    graph = offscreen.renderer.declare(None, (64, 48), stage.camera, config, exports)
    return graph, {p.name: p for p in graph.compile().live}


def test_the_ao_passes_run_at_half_size_between_downsample_and_upsample(offscreen, gl):
    graph, passes = _live(offscreen, "ssao", "ssao.blur=true")
    names = list(passes)
    assert names == ["gbuffer", "ao_downsample", "ssao", "blur_h", "blur_v", "upsample_ao_full",
                     "composite"]  # the raw AO's upsample is culled: nothing reads it
    size = graph.size
    for name in ("ssao", "blur_h", "blur_v"):
        for desc in passes[name].writes.values():
            assert desc.resolve(size) == (32, 24)
    assert passes["ssao"].depth_test == "zbuffer_half"
    assert passes["upsample_ao_full"].writes["ao_full"].resolve(size) == (64, 48)
    assert passes["upsample_ao_full"].depth_test == "zbuffer"
    assert passes["composite"].reads["u_ao"] == "ao_full"
    # Shown or exported, the raw AO gets its own upsample.
    _, passes = _live(offscreen, "ssao", "ssao.blur=true", exports=("ao_raw",))
    assert "upsample_ao_raw_full" in passes
    # The passes are the AO effect's: its cost in `kurv profile`.
    assert {passes[n].owner for n in ("ao_downsample", "upsample_ao_full")} == {"ssao"}


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_open_surfaces_stay_open_at_half_resolution(render, effect):
    result = render_ao(render, "plane.toml", effect, exports=("ao", "depth"), radius=0.5,
                       blur=False)
    geometry = result.arrays["depth"] > 0
    full = result.arrays["ao"][geometry].max()
    render_half = _half(render)
    half = render_ao(render_half, "plane.toml", effect, exports=("ao",), radius=0.5,
                     blur=False).arrays["ao"][geometry].max()
    assert half < max(0.02, 1.5 * full)


@pytest.mark.parametrize("effect", AO_EFFECTS)
def test_inside_a_sphere_half_resolution_matches_full_resolution(render, effect):
    # A constant closed-form occlusion: the half-size image must give the same numbers.
    full = render_ao(render, "sphere_inside.toml", effect, exports=("ao", "depth"), radius=0.5,
                     blur=False)
    half = render_ao(_half(render), "sphere_inside.toml", effect, exports=("ao",), radius=0.5,
                     blur=False)
    geometry = full.arrays["depth"] > 0
    difference = np.abs(full.arrays["ao"] - half.arrays["ao"])[geometry]
    assert np.mean(difference) < 0.02


def test_the_upsample_does_not_bleed_across_silhouettes(render):
    # A sphere against the background: the upsample takes no tap from the background (depth 0)
    # and none from a far surface, so along the outline the half-resolution AO stays what the
    # full-resolution frame has there, and the background stays empty.
    full = render_ao(render, "sphere_outside.toml", "curvature_ao", exports=("ao", "depth"),
                     radius=0.5)
    half = render_ao(_half(render), "sphere_outside.toml", "curvature_ao", exports=("ao",),
                     radius=0.5)
    depth = full.arrays["depth"]
    geometry = depth > 0
    # the pixels of the sphere next to the background
    edge = geometry & ~(np.roll(geometry, 1, 0) & np.roll(geometry, -1, 0)
                        & np.roll(geometry, 1, 1) & np.roll(geometry, -1, 1))
    assert edge.sum() > 100
    assert np.all(half.arrays["ao"][~geometry] == 0)  # nothing leaks onto the background
    assert np.abs(full.arrays["ao"] - half.arrays["ao"])[edge].mean() < 0.05


def _half(render):
    """`render` with ao_resolution = half."""
    def render_half(scene, exports=(), **kwargs):
        return render(scene, exports, ao_resolution="half", **kwargs)
    return render_half


def test_profile_times_a_half_resolution_variant_beside_full_resolution(gl):
    import kurv

    with kurv.open(SCENES / "box_corner.toml", ctx=gl, size=(64, 48)) as scene:
        report = scene.profile(["ssao", "ssao[ao_resolution=half]"], frames=2, warmup=0,
                               timer="fenced").report
        full, half = report["effects"]["ssao"], report["effects"]["ssao[ao_resolution=half]"]
        assert full["ao_passes"] == ["ssao"]
        # The downsample and the upsample are the effect's work: in its AO passes and cost.
        assert half["ao_passes"] == ["ao_downsample", "ssao", "upsample_ao_full"]
        assert half["textures"]["ao_raw"]["format"] == "32x24 R f2"
        # The cost is paired frame by frame against the frame without AO: two frames of a
        # 64x48 image on a busy machine can come out below it, so only its presence and
        # finiteness are checked here (its size belongs in benchmarks, not in a unit test).
        assert np.isfinite(half["ao_cost_ms"]) and np.isfinite(full["ao_cost_ms"])


def test_the_composites_extras_keep_the_ao_at_half_resolution(offscreen, gl):
    # The baked-AO term has the G-buffer write the surface target, which only the composite
    # reads: the AO still runs at half resolution. Only the AO effect's own extras (the gbuffer
    # pipeline's curvature, made while rasterising at full size) keep it at full resolution.
    _, passes = _live(offscreen, "curvature_ao", "composite.baked_ao=0.5")
    assert "ao_downsample" in passes and "u_surface" in passes["composite"].reads
    assert passes["curvature_ao_area"].depth_test == "zbuffer_half"
    _, passes = _live(offscreen, "curvature_ao", "curvature_ao.pipeline=gbuffer")
    assert "ao_downsample" not in passes and "gbuffer" in passes
