"""Scoring many (model, radius) cases against the ray-traced reference: serially, in local
processes, or on a Dask cluster.

The one job that outgrows a machine is scoring a model collection: models x radii x effects,
the reference rays dominating. Each `Case` (one scene file or model, one radius, the effects to
score) is one task that opens its own headless session, renders the effects, traces (or reads)
the reference and returns a `CaseResult`: the scores (`kurv compare --json`'s document) and the
reference's arrays with their cache key, which the client stores in its own reference cache
(engine/reference/reference_cache.py), so a cluster's work is kept where the results are read.

`run_cases(cases, jobs=N)` runs them in N local processes (`concurrent.futures`, spawned: a GL
context does not survive a fork), `run_cases(cases, scheduler="tcp://host:8786")` on a Dask
cluster (`distributed.Client.map`, one task per case), `jobs=1` in this process; `run_tasks`
does the same for any per-case function. No scheduling
of kurv's own: the pool or Dask's scheduler places the tasks, and the results come back in the
order of `cases`, the same numbers whichever way they ran (tests/test_cases.py).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kurv.engine.errors import KurvError


@dataclass(frozen=True)
class Case:
    """One model at one radius: what one task renders, traces and scores.

    Attributes:
        scene: a scene file (.toml) or model file path; None for the bundled default scene.
        effects: the variants to score (tools/variants.py texts, e.g. ``"hbao[4x4]"``).
        radius: world units; None: the scene's own radius rule (tools/reference.py).
        size: image size, None: the scene's.
        spp: reference rays per pixel; weighting: "cosine" or "uniform".
        overrides: ``--set`` texts; camera: ``[camera]`` keys over the scene's.
        workers: reference threads per task (None: one per core of the worker).
        cache: read (and store) the worker's own reference cache too.
    """

    scene: str | None
    effects: tuple[str, ...]
    radius: float | None = None
    size: tuple[int, int] | None = None
    spp: int = 256
    weighting: str = "cosine"
    overrides: tuple[str, ...] = ()
    camera: tuple[tuple[str, Any], ...] = ()
    workers: int | None = None
    cache: bool = True

    @property
    def label(self) -> str:
        """The case in words: its scene and radius."""
        radius = "auto radius" if self.radius is None else f"radius {self.radius:g}"
        return f"{self.scene or 'default scene'} at {radius}"


@dataclass
class CaseResult:
    """What a case returns: the scores document, and the reference to cache."""

    case: Case
    scores: dict  # tools/comparison.py Comparison.to_json()
    reference_key: str  # the reference cache's key of these arrays
    reference: dict[str, np.ndarray] = field(default_factory=dict)  # ao and the hits' arrays


def run_case(case: Case) -> CaseResult:
    """Render, trace and score one case in this process (the task every runner runs)."""
    from kurv.engine.reference.raytrace import Triangles
    from kurv.engine.reference.reference_ao import reference_key
    from kurv.tools.api import Session, _variants

    with Session(report=lambda line: None) as session:
        session.set(size=case.size, overrides=case.overrides,
                    camera=dict(case.camera) if case.camera else None)
        session.open(case.scene)
        result = session.compare_variants(
            _variants(list(case.effects), "compare"), radius=case.radius, spp=case.spp,
            weighting=case.weighting, workers=case.workers, cache=case.cache)
        stage = session.stage
        key = reference_key(Triangles.from_scene(stage.posed()), stage.camera, stage.size,
                            result.reference.settings)
    ref = result.reference
    arrays = {"ao": ref.ao, **{k: getattr(ref.hits, k) for k in vars(ref.hits)}}
    return CaseResult(case, result.to_json(), key, arrays)


def run_cases(cases: Sequence[Case], *, jobs: int | None = None, scheduler: str | None = None,
              cache: bool = True,
              on_result: Callable[[int, CaseResult], None] | None = None) -> list[CaseResult]:
    """Every case's result, in the order of `cases` (`run_tasks` with `run_case`).

    Args:
        cases: what to score.
        jobs: local processes (default: one per core, at most one per case); 1 runs the cases
            one after the other in this process.
        scheduler: a Dask scheduler's address (``tcp://host:8786``): the cases run as tasks
            on its cluster instead (`jobs` is then unused).
        cache: store each case's reference in this machine's reference cache.
        on_result: called with (index, result) as each case finishes.
    """

    def done(index: int, result: CaseResult) -> None:
        if cache:
            _store(result)
        if on_result is not None:
            on_result(index, result)

    return run_tasks(run_case, cases, jobs=jobs, scheduler=scheduler, on_result=done)


def run_tasks(function: Callable[[Any], Any], items: Sequence[Any], *, jobs: int | None = None,
              scheduler: str | None = None,
              on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """`function(item)` for every item, in the order of `items`: in this process (`jobs` 1),
    in `jobs` spawned local processes (default one per core), or as one Dask task each on the
    cluster of `scheduler`. `function` must be importable (a module's top-level function) and
    its items and results picklable; `on_result(index, result)` is called in this process as
    each one arrives. A benchmark with its own per-case function (the quality suite) runs its
    cases the same way."""
    results: list[Any] = [None] * len(items)
    arrived = [False] * len(items)

    def done(index: int, result: Any) -> None:
        results[index], arrived[index] = result, True
        if on_result is not None:
            on_result(index, result)

    if scheduler is not None:
        _run_on_dask(function, items, scheduler, done)
    else:
        jobs = max(1, min(jobs or os.cpu_count() or 1, len(items)))
        if jobs == 1:
            for index, item in enumerate(items):
                done(index, function(item))
        else:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(jobs, mp_context=context) as pool:
                for index, result in enumerate(pool.map(function, items)):
                    done(index, result)
    assert all(arrived)
    return results


def _run_on_dask(function: Callable[[Any], Any], items: Sequence[Any], scheduler: str,
                 done) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:  # pragma: no cover - a pinned dependency
        raise KurvError("the Dask scheduler needs the 'distributed' package",
                        "--scheduler") from None
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as err:
        raise KurvError(f"cannot reach the Dask scheduler at {scheduler} ({err})",
                        "--scheduler") from None
    with client:
        # pure=False: every item is computed, never taken from another client's result
        futures = client.map(function, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for future in as_completed(futures):
            done(index[future.key], future.result())


def _store(result: CaseResult) -> None:
    """Put a case's reference into this machine's cache (unless it is there already)."""
    from kurv.engine.reference.reference_cache import ReferenceCache

    cache = ReferenceCache()
    if not cache.path(result.reference_key).is_file():
        cache.store(result.reference_key, result.reference)
