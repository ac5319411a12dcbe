"""Work bounded by the request (engine/reference/budget.py, the profile and temporal caps, the
frame-size checks): every request here is accepted by the older, per-value limits, and each is
refused in one line naming the option at fault, before the work it would cost starts."""

from __future__ import annotations

import pytest
from child_memory import run_kurv
from paths import SCENES
from refusal import refused

import kurv
from kurv.engine.errors import KurvError
from kurv.engine.reference import MAX_TEMPORAL_VIEWS
from kurv.engine.reference.budget import (
    MAX_REFERENCE_BYTES,
    check_memory,
    check_rays,
    reference_bytes,
)
from kurv.tools.cli import main
from kurv.tools.profile_run import MAX_PROFILE_FRAMES, MAX_PROFILE_WARMUP

PLANE = SCENES / "plane.toml"



def _kurv(*args):
    """`kurv` in a fresh process: (completed process, its peak resident MiB, seconds)."""
    return run_kurv(*args)


@pytest.mark.parametrize("args, names", [
    # 5300x5000 at the default 256 spp: 6.8e9 rays, about 13 minutes here (hours elsewhere).
    (["--size", "5300x5000"], ["--spp", "MAX_REFERENCE_RAYS", "minutes of tracing"]),
    # 1 spp, but 16 million pixels: 6.6 GB of reference (6.9 GB and a 1.9 GB cache entry before).
    (["--size", "4000x4000", "--spp", "1"], ["--size", "MAX_REFERENCE_BYTES"]),
    # 16 views of a 2000x1500 reference at 256 spp.
    (["--size", "2000x1500", "--temporal", "16"], ["--spp", "16 views"]),
])
def test_a_comparison_past_its_budget_is_refused_before_it_starts(tmp_path, args, names):
    proc, peak, seconds = _kurv("compare", PLANE, "--effects", "ssao", "--json",
                                tmp_path / "x.json", *args)
    refused(proc.returncode, proc.stderr, *names)
    assert peak < 700 and seconds < 60, (peak, seconds)  # imports and a frame check only
    assert list(tmp_path.iterdir()) == []


def test_a_reference_aov_past_its_budget_is_refused_before_the_render(tmp_path):
    proc, peak, seconds = _kurv("render", PLANE, "--size", "2048x2048", "-o", tmp_path / "x.png",
                                "--aov", f"reference={tmp_path / 'r.npy'}",
                                "--reference-spp", "4096")
    refused(proc.returncode, proc.stderr, "--reference-spp", "rays")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args, names", [
    (["--temporal", str(MAX_TEMPORAL_VIEWS + 1)], ["--temporal", "MAX_TEMPORAL_VIEWS"]),
    (["--temporal", "1"], ["--temporal"]),
    (["--spp", "0"], ["--spp"]),
    (["--spp", "65536"], ["--spp"]),
    (["--radius", "1e300"], ["--radius", "MAX_RADIUS_SCALE"]),
    (["--size", "16384x16384"], ["--size", "MAX_FRAME_BYTES"]),
])
def test_compare_options_out_of_range_name_themselves(tmp_path, capsys, args, names):
    status = main(["compare", str(PLANE), "--effects", "ssao", *args])
    refused(status, capsys.readouterr().err, *names)


@pytest.mark.parametrize("args, names", [
    (["--frames", str(MAX_PROFILE_FRAMES + 1)], ["--frames", "MAX_PROFILE_FRAMES"]),
    (["--warmup", str(MAX_PROFILE_WARMUP + 1)], ["--warmup", "MAX_PROFILE_WARMUP"]),
    (["--frames", "0"], ["--frames"]),
    (["--size", "16384x16384"], ["--size", "MAX_FRAME_BYTES"]),
])
def test_profile_options_out_of_range_name_themselves(capsys, args, names):
    status = main(["profile", str(PLANE), "--effects", "ssao", *args])
    refused(status, capsys.readouterr().err, *names)


@pytest.mark.parametrize("args, names", [
    (["--size", "16384x16384"], ["--size", "MAX_FRAME_BYTES"]),
    (["--aov", "reference=r.npy", "--reference-spp", "0"], ["--reference-spp"]),
    (["--aov", "reference=r.npy", "--reference-radius", "1e300"], ["--reference-radius"]),
])
def test_render_options_out_of_range_name_themselves(tmp_path, capsys, monkeypatch, args,
                                                     names):
    monkeypatch.chdir(tmp_path)
    status = main(["render", str(PLANE), "-o", "x.png", *args])
    refused(status, capsys.readouterr().err, *names)
    assert list(tmp_path.iterdir()) == []


def test_the_api_names_its_own_keywords(gl, tmp_path, monkeypatch):
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path))
    with pytest.raises(KurvError) as size:
        kurv.open(PLANE, size=(16384, 16384), ctx=gl)
    assert size.value.source == "size" and "MAX_FRAME_BYTES" in str(size.value)
    with kurv.open(PLANE, size=(32, 24), ctx=gl) as scene:
        expected = scene.render().array
        for call, source in [
            (lambda: scene.compare(["ssao"], orbit=MAX_TEMPORAL_VIEWS + 1), "orbit"),
            (lambda: scene.compare(["ssao"], spp=0), "spp"),
            (lambda: scene.render("reference", spp=0), "spp"),
            (lambda: scene.render("reference", reference_radius=1e300), "reference_radius"),
            (lambda: scene.profile(["ssao"], frames=MAX_PROFILE_FRAMES + 1), "frames"),
            (lambda: scene.profile(["ssao"], warmup=-1), "warmup"),
            (lambda: scene.set(size=(16384, 16384)), "size"),
        ]:
            with pytest.raises(KurvError) as err:
                call()
            assert err.value.source == source, (source, str(err.value))
        assert (scene.render().array == expected).all()  # nothing changed by the refusals
    assert list(tmp_path.iterdir()) == []  # and nothing traced or cached


def test_the_budgets_are_what_they_say():
    check_rays((4096, 4096), 256)  # 4.3e9 rays: exactly the bound
    with pytest.raises(KurvError, match="MAX_REFERENCE_RAYS"):
        check_rays((4096, 4096), 257)
    check_rays((2048, 2048), 128, views=8)  # 2^32 too
    with pytest.raises(KurvError, match="9 views"):
        check_rays((2048, 2048), 128, views=9)
    # Memory: the peak of one view's primary rays, and what every view keeps.
    assert reference_bytes((1000, 1000), views=2, kept_per_pixel=10) == \
        1_000_000 * (352 + 2 * (69 + 10))
    side = int((MAX_REFERENCE_BYTES / (352 + 69)) ** 0.5)
    check_memory((side, side))
    with pytest.raises(KurvError, match="MAX_REFERENCE_BYTES"):
        check_memory((side + 1, side + 1))
