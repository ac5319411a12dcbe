"""Scoring many cases (tools/cases.py): serially, in local processes and on a Dask cluster
(a `distributed.LocalCluster` of 2 worker processes), the same numbers and the same reference
arrays, each reference stored in the client's cache."""

from __future__ import annotations

import json

import numpy as np
import pytest
from paths import SCENES

from kurv.engine.reference.reference_cache import CACHE_ENV, ReferenceCache
from kurv.tools.cases import Case, run_cases

pytestmark = pytest.mark.slow  # three runs of two cases, a cluster and a process pool started


def _cases() -> list[Case]:
    common = {"effects": ("ssao", "hbao"), "size": (48, 36), "spp": 16, "cache": False}
    return [Case(str(SCENES / "box_corner.toml"), radius=0.5, **common),
            Case(str(SCENES / "cylinder_inside.toml"), radius=0.3, **common)]


def _same(a, b) -> None:
    assert [r.case for r in a] == [r.case for r in b]
    for x, y in zip(a, b, strict=True):
        assert x.scores == y.scores  # every score, exactly
        assert x.reference_key == y.reference_key
        assert x.reference.keys() == y.reference.keys()
        for name in x.reference:
            np.testing.assert_array_equal(x.reference[name], y.reference[name])


def test_serial_local_and_dask_runs_give_the_same_numbers(tmp_path, monkeypatch):
    from distributed import LocalCluster

    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache"))
    cases = _cases()
    serial = run_cases(cases, jobs=1)
    for result in serial:  # real scores of real images
        assert result.scores["effects"]["ssao"]["mae"] > 0.005
    assert serial[0].scores["radius"] == 0.5 and serial[1].scores["radius"] == 0.3
    for result in serial:  # the client's cache holds what the tasks traced
        stored = ReferenceCache().load(result.reference_key)
        assert stored is not None
        np.testing.assert_array_equal(stored["ao"], result.reference["ao"])
    _same(serial, run_cases(cases, jobs=2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        _same(serial, run_cases(cases, scheduler=cluster.scheduler_address))


def test_compare_scores_several_cases_as_one_compare_each(tmp_path, monkeypatch, capsys):
    from kurv.tools.cli import main

    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache"))
    scene = SCENES / "box_corner.toml"
    common = ["--effects", "ssao", "--size", "48x36", "--spp", "16"]
    assert main(["compare", str(scene), *common, "--radius", "0.3", "0.5", "--jobs", "2",
                 "--json", str(tmp_path / "all.json")]) == 0
    cases = json.loads((tmp_path / "all.json").read_text())["cases"]
    assert [c["radius"] for c in cases] == [0.3, 0.5]
    for case in cases:
        single = tmp_path / f"{case['radius']}.json"
        assert main(["compare", str(scene), *common, "--radius", str(case["radius"]),
                     "--json", str(single)]) == 0
        assert json.loads(single.read_text()) == case
    out = capsys.readouterr().out
    assert "2 cases" in out and out.count("box_corner") >= 2


def _without_times(entry):
    """A quality-suite entry without its wall times and whether its reference came from the
    cache (the second run reads what the first stored): the only values that may differ."""
    if isinstance(entry, dict):
        return {k: _without_times(v) for k, v in entry.items()
                if k not in ("seconds", "reference_cached")}
    if isinstance(entry, list):
        return [_without_times(v) for v in entry]
    return entry


def test_the_quality_suite_on_a_dask_cluster_gives_the_serial_entries(tmp_path, monkeypatch):
    from distributed import LocalCluster

    from kurv.benchmarks.quality_cases import cases
    from kurv.benchmarks.quality_suite import run

    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "cache"))
    chosen = cases("all")[:2]  # one stress scene at two radii
    options = {"size": (48, 36), "spp": 16, "temporal": 0, "workers": 1}
    serial = run(chosen, ["ssao"], options, tmp_path / "serial")
    assert [e["case"] for e in serial] == [c.name for c in chosen]
    assert all("error" not in e for e in serial)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        spread = run(chosen, ["ssao"], options, tmp_path / "dask",
                     scheduler=cluster.scheduler_address)
    assert _without_times(spread) == _without_times(serial)
    for case in chosen:  # the client wrote the rows the workers made
        name = "".join(c if c.isalnum() or c in "-._" else "_" for c in case.name)
        assert (tmp_path / "dask" / "rows" / f"{name}.png").is_file()
