"""`kurv profile`: effect variants, the summary maths, and the JSON, CSV and trace files."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import pytest
from paths import REPO, SCENES
from refusal import refused

from kurv.effects import ao_effect_names
from kurv.effects.base import AOEffect, AOParams
from kurv.effects.frame_settings import AUTO_RADIUS
from kurv.effects.none import NoAO
from kurv.engine.errors import KurvError
from kurv.engine.params import param
from kurv.engine.profiling.profiler import FrameSample, PassSample
from kurv.engine.render.effect import Effect
from kurv.tools.cli import main
from kurv.tools.profile_report import (
    EffectRun,
    ProfileRun,
    _stack_order,
    median_interval,
    summarise,
)
from kurv.tools.profile_run import overrides_for, with_reference
from kurv.tools.variants import PROFILE_EFFECTS, parse_variants


@dataclass(frozen=True)
class FakeParams(AOParams):
    taps: int = param(8, 1, 32, doc="Samples")
    mode: str = param("exact", choices=("exact", "paper"), doc="Mode")


class FakeAO(AOEffect[FakeParams]):
    name = "fake"
    presets = {"quick": {"taps": 2, "blur": False}}


REGISTRY = {"none": NoAO, "fake": FakeAO, "gbuffer": type("G", (Effect,), {"name": "gbuffer"})}


def test_variants_are_parsed_and_checked_against_the_declared_params():
    variants = parse_variants("fake, fake[taps=4,mode=paper], fake[quick], none", REGISTRY)
    assert [v.name for v in variants] == ["fake", "fake[taps=4,mode=paper]", "fake[quick]",
                                          "none"]
    params = FakeParams()
    for o in variants[2].overrides:
        params = o.apply(params)
    assert (params.taps, params.blur) == (2, False)
    assert variants[1].sets("mode") and not variants[1].sets("blur")


@pytest.mark.parametrize("text, message", [
    ("ssao9", "unknown AO effect 'ssao9' (known: none, fake)"),
    ("gbuffer", "unknown AO effect 'gbuffer'"),
    ("fake[taps=99]", "out of range"),
    ("fake[speed=1]", "unknown parameter 'fake.speed'"),
    ("fake[slow]", "fake[slow]: 'slow' is not a preset of fake (presets: quick)"),
    ("fake,fake", "listed twice"),
    ("fake[taps=4", "unbalanced brackets"),
    ("none[taps=4]", "takes no parameters"),
    ("", "no effects given"),
])
def test_bad_variants_name_the_problem(text, message):
    with pytest.raises(KurvError, match=message.replace("[", r"\[").replace("(", r"\(")
                       .replace(")", r"\)")) as err:
        parse_variants(text, REGISTRY)
    assert err.value.source == "--effects"


def test_the_default_comparison_matches_the_declared_params():
    from kurv.effects import registry

    effects = registry()
    for item in PROFILE_EFFECTS:
        parse_variants(item, effects)  # raises for a misspelled or out-of-range parameter


def test_blur_is_off_unless_asked_for():
    plain, own = parse_variants("fake,fake[blur=true]", REGISTRY)
    assert [(o.name, o.value) for o in overrides_for(plain, [])] == [("blur", False)]
    assert all(o.value is not False for o in overrides_for(own, []))
    from kurv.engine.params import Override

    given = [Override("fake", "blur", True)]
    assert overrides_for(plain, given) == given


def _frame(index, times):
    passes = tuple(PassSample(name, ms, 0.1, 0.0, None) for name, ms in times.items())
    return FrameSample(index, 0.0, 1.0, passes)


def _run(name, ao_passes, frames, changed=(), consumers=()):
    return EffectRun(name, name, {}, [_frame(i, t) for i, t in enumerate(frames)], [1.0] * 3,
                     ao_passes, {"depth": ("4x4 R f4", 64)}, (), 64, changed, consumers)


def test_summary_ao_cost_frame_total_and_ratio():
    # Three rounds; the composite reads ao in the AO frames (a consumer: reported, not counted),
    # the G-buffer writes an extra target for the third effect (changed: counted) and is noise
    # otherwise.
    none = _run("none", (), [{"gbuffer": 2, "composite": 1}, {"gbuffer": 3, "composite": 1},
                             {"gbuffer": 2, "composite": 1}])
    ssao = _run("ssao", ("ssao",), [{"gbuffer": 2, "ssao": 10, "composite": 1.5},
                                    {"gbuffer": 3.5, "ssao": 12, "composite": 1.5},
                                    {"gbuffer": 2, "ssao": 20, "composite": 2}], (), ("composite",))
    curv = _run("curvature_ao", ("curvature_ao",),
                [{"gbuffer": 4, "curvature_ao": 2, "composite": 1.5},
                 {"gbuffer": 5, "curvature_ao": 2, "composite": 1.5},
                 {"gbuffer": 4, "curvature_ao": 1, "composite": 1.5}], ("gbuffer",), ("composite",))
    doc = summarise(ProfileRun("s.toml", (4, 4), 3, 0, "fenced", "fenced", None, "dev", "v",
                               "gl", {}, ([], []), "ssao", [none, ssao, curv], "none"))
    n, s, c = (doc["effects"][k] for k in ("none", "ssao", "curvature_ao"))
    assert s["ao_ms"] == 12 and s["frame_ms"] == 17  # medians of the per-frame sums
    assert c["ao_ms"] == 2 and c["frame_ms"] == 7.5
    # AO cost: own passes + changed passes minus the reference's, per round.
    assert s["ao_cost_ms"] == 12 and s["changed_passes"] == {}  # rounds: 10, 12, 20
    assert s["consumer_passes"] == {"composite": 0.5}
    assert s["frame_delta_ms"] == 13  # with the composite's change and the G-buffer's noise
    assert c["ao_cost_ms"] == 4 and c["changed_passes"] == {"gbuffer": 2}  # 4, 4, 3
    assert c["consumer_passes"] == {"composite": 0.5} and c["frame_delta_ms"] == 4.5
    assert n["ao_cost_ms"] == 0 and n["frame_delta_ms"] == 0
    assert c["ao_ratio"] == pytest.approx(4 / 12) and s["ao_ratio"] == 1
    assert c["ao_passes_ratio"] == pytest.approx(2 / 12)
    assert c["frame_ratio"] == pytest.approx(7.5 / 17)
    assert c["ao_cost_ci_ms"] == [3, 4]  # 3 rounds: the interval is the range
    assert s["passes"]["ssao"]["p95_ms"] == pytest.approx(np.percentile([10, 12, 20], 95))
    assert s["passes"]["ssao"]["mean_ms"] == pytest.approx(14)
    assert doc["baseline"] == "ssao" and doc["reference"] == "none"


def test_without_a_reference_there_is_no_ao_cost():
    ssao = _run("ssao", ("ssao",), [{"gbuffer": 2, "ssao": 10, "composite": 1}])
    doc = summarise(ProfileRun("s.toml", (4, 4), 1, 0, "fenced", "fenced", None, "dev", "v",
                               "gl", {}, ([], []), "ssao", [ssao]))
    s = doc["effects"]["ssao"]
    assert s["ao_cost_ms"] is None and s["ao_ratio"] is None
    assert s["ao_passes_ratio"] == 1 and doc["reference"] is None


def test_median_interval_is_the_binomial_order_statistic():
    # n = 10: the 2nd and 9th values cover the median with probability 97.9 % (>= 95 %).
    assert median_interval(list(range(10, 0, -1))) == (2.0, 9.0)
    lo, hi = median_interval(list(np.random.default_rng(1).normal(size=400)))
    assert lo < 0 < hi and 0.18 < hi - lo < 0.32  # width about 2 x 1.96 x 1.2533 / sqrt(400)


def test_the_frame_without_ao_is_always_profiled():
    variants = parse_variants("fake,fake[quick]", REGISTRY)
    assert [v.name for v in with_reference(variants)] == ["none", "fake", "fake[quick]"]
    listed = parse_variants("fake,none", REGISTRY)
    assert with_reference(listed) == listed


def test_plot_stacks_passes_in_frame_order():
    frames = [["gbuffer", "ssao", "composite"], ["gbuffer", "curvature", "curvature_ao",
                                                  "composite"]]
    assert _stack_order(frames) == ["gbuffer", "curvature", "ssao", "curvature_ao", "composite"]


@pytest.mark.gl
def test_unknown_effect_fails_before_anything_renders(tmp_path, capsys):
    out = tmp_path / "p.json"
    refused(main(["profile", "--effects", "none,nope", "--json", str(out)]),
            capsys.readouterr().err, "--effects: unknown AO effect 'nope' (known: none")
    assert not out.exists()


def _format_bytes(fmt: str) -> int:
    """Bytes of a texture from its format text, e.g. ``160x120 RGBA f2`` or ``160x120 depth f4``."""
    size, channels, dtype = fmt.split()
    w, h = map(int, size.split("x"))
    per_channel = int(dtype[1])
    return w * h * per_channel * (1 if channels in ("R", "depth") else len(channels))


@pytest.mark.slow
def test_profile_writes_the_documented_json_csv_and_trace(gl_context, tmp_path):
    variants = ["none", *[v for v in ("curvature_ao[mode=paper]", "curvature_ao[pipeline=gbuffer]",
                                      "ssao", "hbao[directions=4,steps=4]")
                          if v.split("[")[0] in ao_effect_names()]]
    paths = {k: tmp_path / f"p.{k}.{ext}" for k, ext in
             (("json", "json"), ("csv", "csv"), ("trace", "json"), ("plot", "png"))}
    # A process of its own, as a user runs it (and its GL context stays out of this one's).
    done = subprocess.run(
        [sys.executable, "-m", "kurv.tools.cli", "profile", str(SCENES / "sphere_outside.toml"),
         "--effects", ",".join(variants), "--frames", "5", "--warmup", "1", "--size", "160x120",
         *[a for k, p in paths.items() for a in (f"--{k}", str(p))]],
        cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "gbuffer" in done.stdout and "AO cost" in done.stdout and "timer:" in done.stdout

    doc = json.loads(paths["json"].read_text())
    assert doc["timer"] in ("elapsed", "timestamp", "fenced")
    assert doc["size"] == [160, 120] and doc["frames"] == 5
    assert doc["scene"].endswith("sphere_outside.toml")
    assert doc["device"] == gl_context.info["GL_RENDERER"]
    assert isinstance(doc["gl_version"], str) and list(doc["effects"]) == variants

    rows = list(csv.DictReader(paths["csv"].open()))
    per_frame = defaultdict(lambda: defaultdict(float))
    for r in rows:
        per_frame[r["effect"]][int(r["frame"])] += float(r["gpu_ms"])
    for name, e in doc["effects"].items():
        assert set(e) >= {"params", "passes", "ao_ms", "frame_ms", "texture_bytes"}
        assert {"gbuffer", "composite"} <= set(e["passes"])
        for p in e["passes"].values():
            assert set(p) == {"median_ms", "p95_ms", "mean_ms", "cpu_ms"}
            assert 0 < p["median_ms"] <= p["p95_ms"]
        frames = per_frame[name]
        assert sorted(frames) == list(range(5))
        assert e["frame_ms"] == pytest.approx(np.median(list(frames.values())), abs=1e-3)
        assert {"albedo", "zbuffer"} <= set(e["textures"])  # the G-buffer writes what is read
        for t in e["textures"].values():
            assert t["format"].startswith("160x120 ") and t["bytes"] == _format_bytes(t["format"])
        assert e["texture_bytes"] == sum(t["bytes"] for t in e["textures"].values())
        assert 0 < e["pool_bytes"] <= e["texture_bytes"]
    assert doc["reference"] == "none"
    none = doc["effects"]["none"]
    # No AO is an AO effect too, whose lit frame reads no AO: its clearing pass is culled, and
    # the frame is the G-buffer (albedo RGBA16F and zbuffer D32F) and the composite.
    # Each effect states the radius it ran with, in world units: "auto" on the unit sphere, whose
    # bounding box's circumscribed sphere has radius sqrt(3).
    auto = AUTO_RADIUS * np.sqrt(3)
    assert none["ao_passes"] == [] and none["params"] == {
        "radius": pytest.approx(auto), "blur": False, "normal_map": False, "accumulate": False}
    assert all(e["params"]["radius"] == pytest.approx(auto) for e in doc["effects"].values())
    assert none["ao_cost_ms"] == none["ao_ms"] == 0 and none["changed_passes"] == {}
    assert list(none["consumer_passes"]) == []
    assert none["ao_texture_bytes"] == 0
    assert none["texture_bytes"] == (8 + 4) * 160 * 120
    for name in variants[1:]:
        e = doc["effects"][name]
        assert e["ao_passes"] and e["ao_ms"] > 0 and e["params"].get("blur") is False
        assert e["ao_texture_bytes"] > 0
        # Every AO frame's composite reads ao; each has the G-buffer write what it reads (depth,
        # normal) besides the albedo the frame without AO has: a changed pass, in its cost.
        assert set(e["changed_passes"]) == {"gbuffer"}
        assert set(e["consumer_passes"]) == {"composite"}
        lo, hi = e["ao_cost_ci_ms"]
        assert lo <= e["ao_cost_ms"] <= hi and e["frame_delta_ms"] is not None
    gbuffer = doc["effects"]["curvature_ao[pipeline=gbuffer]"]
    assert "curvature" in gbuffer["textures"] and "curvature" not in gbuffer["passes"]
    # Its memory counts the target it has the G-buffer write, beside its own ao_raw.
    assert gbuffer["ao_texture_bytes"] == sum(gbuffer["textures"][r]["bytes"]
                                              for r in ("curvature", "ao_raw"))

    from PIL import Image

    with Image.open(paths["plot"]) as plot:
        assert plot.format == "PNG" and plot.size[0] > 400 and plot.size[1] > 300

    trace = json.loads(paths["trace"].read_text())
    threads = {e["tid"]: e["args"]["name"] for e in trace["traceEvents"]
               if e["name"] == "thread_name"}
    events = [e for e in trace["traceEvents"] if e["ph"] == "X"]
    for tid, name in threads.items():
        mine = [e for e in events if e["tid"] == tid]
        passes = doc["effects"][name]["passes"]
        assert len(mine) == 5 * len(passes)
        for k in range(5):
            assert sorted(e["name"] for e in mine if e["args"]["frame"] == k) == sorted(passes)
        assert all(e["dur"] > 0 and e["ts"] >= 0 for e in mine)
