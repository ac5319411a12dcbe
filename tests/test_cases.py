"""Scoring many cases (tools/cases.py): serially, in local processes and on a Dask cluster
(a `distributed.LocalCluster` of 2 worker processes), the same numbers and the same reference
arrays, each reference stored in the client's cache."""

from __future__ import annotations

import numpy as np
import pytest
from paths import ASSETS

from kurv.engine.reference.reference_cache import CACHE_ENV, ReferenceCache
from kurv.tools.cases import Case, run_cases

pytestmark = pytest.mark.slow  # three runs of two cases, a cluster and a process pool started


def _cases() -> list[Case]:
    common = {"effects": ("ssao", "hbao"), "size": (48, 36), "spp": 16, "cache": False}
    return [Case(str(ASSETS / "analytic/box_corner.glb"), radius=0.5, **common),
            Case(str(ASSETS / "analytic/cylinder_inside.glb"), radius=0.3, **common)]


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
    assert serial[0].scores["effects"]["ssao"]["mae"] > 0  # real scores of real images
    assert serial[0].scores["radius"] == 0.5 and serial[1].scores["radius"] == 0.3
    for result in serial:  # the client's cache holds what the tasks traced
        stored = ReferenceCache().load(result.reference_key)
        assert stored is not None
        np.testing.assert_array_equal(stored["ao"], result.reference["ao"])
    _same(serial, run_cases(cases, jobs=2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        _same(serial, run_cases(cases, scheduler=cluster.scheduler_address))
