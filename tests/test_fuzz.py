"""The fuzzing harness (tests/fuzz/, docs/reliability.md): no input crashes `kurv render`.

The two long tests are marked ``slow`` and ``fuzz`` (the fast subset ``-m "not slow"`` skips
them, ``-m fuzz`` runs just them; CI runs them): 600 cases of a fixed seed, and every case of
the regression corpus, each must end rendered or as one clean error line. The others check the
harness itself: cases are rebuilt exactly from their seed and index or their written-down
operations, and the outcomes are told apart.
"""

from __future__ import annotations

import json

import pytest
from fuzz import harness
from fuzz.__main__ import corpus_cases
from fuzz.mutations import FAMILIES, SCHEDULE, build_case, draw_case

CI_SEED = 20151215  # fixed: the CI run is the same 600 cases every time
CI_CASES = 600


def _report(results) -> str:
    return "\n\n" + harness.table(results) + "\n\n" + harness.catalogue(results)


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_cases_are_rebuilt_from_seed_and_index(tmp_path):
    for index in range(len(SCHEDULE)):  # one of every slot of the family schedule
        case = draw_case(7, index)
        assert case == draw_case(7, index) and case["family"] == SCHEDULE[index]
        # The corpus form (JSON) rebuilds the same files as the drawn case.
        again = json.loads(json.dumps(case))
        first, second = tmp_path / f"a{index}", tmp_path / f"b{index}"
        first.mkdir()
        second.mkdir()
        build_case(case, first)
        build_case(again, second)
        assert _files(first) == _files(second)
    assert {draw_case(7, i)["family"] for i in range(len(SCHEDULE))} == set(FAMILIES)
    assert draw_case(7, 3) != draw_case(8, 3)


def test_outcomes_are_told_apart(tmp_path):
    built = {"expected": ["model.glb"], "names": [str(tmp_path / "model.glb")]}
    (tmp_path / "model.glb").write_bytes(b"x")

    def outcome(status, stderr, sig=None, killed="", peak=200.0):
        return harness.classify(status, sig, killed, peak, stderr, tmp_path, built)[0]

    named = f"kurv: {tmp_path / 'model.glb'}: not a binary glTF file\n"
    assert outcome(2, named) == "clean_error"
    assert outcome(2, named + "second line\n") == "noisy_error"
    assert outcome(2, "kurv: something is wrong\n") == "unnamed_error"
    assert outcome(1, "Traceback (most recent call last):\n  File \"x.py\", line 1, in f\n"
                      "IndexError: index 9 is out of bounds\n") == "traceback"
    assert outcome(1, "") == "exit_1"
    assert outcome(harness.INTERNAL_ERROR_STATUS, named) == "internal_error"
    assert outcome(None, "", sig=11) == "crash"
    assert outcome(None, "", sig=9, killed="timeout") == "timeout"
    assert outcome(2, named, peak=harness.MEMORY_LIMIT_MIB + 1) == "memory"
    assert outcome(0, "") == "no_output"  # exit 0 but no picture
    (tmp_path / ".out.png.abc.png").write_bytes(b"partial")
    assert outcome(2, named) == "output_left"


@pytest.mark.gl
def test_a_real_case_of_each_kind_ends_as_expected(tmp_path, gl_context):
    # An unchanged plane renders; the same GLB cut to 10 bytes is refused with one line.
    plane = {"seed": 0, "index": 0, "family": "glb_bytes", "kind": "model", "source": "plane",
             "ops": [], "argv": [], "note": "unchanged"}
    cut = dict(plane, ops=[{"op": "truncate", "length": 10}], note="cut to 10 bytes")
    rendered = harness.run_case(plane, tmp_path)
    refused = harness.run_case(cut, tmp_path)
    assert rendered.outcome == "rendered", rendered
    assert refused.outcome == "clean_error" and "glTF" in refused.stderr, refused
    assert 0 < refused.peak_mib < harness.MEMORY_LIMIT_MIB
    assert not list(tmp_path.iterdir())  # case folders are removed


@pytest.mark.slow
@pytest.mark.fuzz
def test_fuzz_cases_render_or_fail_with_one_line(gl_context):
    results = harness.run_many([(CI_SEED, i) for i in range(CI_CASES)], jobs=2)
    assert len(results) == CI_CASES
    assert all(r.ok for r in results), _report(results)


@pytest.mark.slow
@pytest.mark.fuzz
def test_regression_corpus_renders_or_fails_with_one_line(gl_context):
    cases = corpus_cases()
    if not cases:
        pytest.skip("the regression corpus is empty")
    results = harness.run_many(cases, jobs=2)
    assert all(r.ok for r in results), _report(results)
