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
