"""`kurv profile` says when its numbers are noise: intervals that reach zero, a busy machine.

The samples are synthetic (rounds of known pass times) and so are the /proc texts (counters of
known differences), so every share and interval below is known in closed form.
"""

from __future__ import annotations

import pytest

from kurv.engine.profiling.cpu_load import (
    CpuTimes,
    cpu_share,
    cpu_times,
    parse_proc_stat,
    parse_self_stat,
)
from kurv.engine.profiling.profiler import FrameSample, PassSample
from kurv.tools.profile_report import (
    BUSY_SHARE,
    EffectRun,
    ProfileRun,
    honesty_warning,
    interval,
    print_report,
    summarise,
)

PROC_STAT = ("cpu  {user} 0 {system} {idle} {iowait} 0 0 0 0 0\n"
             "cpu0 1 0 1 1 0 0 0 0 0 0\nintr 12345\n")
# pid (comm with spaces and a ')') state ppid ... utime (14) stime (15) cutime cstime ...
SELF_STAT = ("4242 (kurv (py) x) R 1 4242 4242 0 -1 4194304 100 0 0 0 {utime} {stime} 7 9 20 0 "
             "3 0 100 1000 200 18446744073709551615 0 0 0 0 0 0 0 0 0 0 0 0 17 1 0 0 0 0 0\n")


def _frame(index, times):
    return FrameSample(index, 0.0, 1.0, tuple(PassSample(n, ms, 0.1, 0.0, None)
                                              for n, ms in times.items()))


def _run(name, ao_passes, costs):
    frames = [{"gbuffer": 5.0, **({ao_passes[0]: c} if ao_passes else {}), "composite": 1.0}
              for c in costs]
    return EffectRun(name, name, {}, [_frame(i, t) for i, t in enumerate(frames)],
                     [1.0] * len(costs), ao_passes, {}, (), 0)


def _doc(costs: dict[str, list[float]], cpu=None):
    runs = [_run("none", (), [0.0] * 10)]
    runs += [_run(name, (name,), values) for name, values in costs.items()]
    return summarise(ProfileRun("s.toml", (4, 4), 10, 0, "fenced", "fenced", None, "dev", "v",
                                "gl", {}, ([], []), "ssao", runs, "none", cpu))


def test_proc_stat_gives_capacity_and_busy_ticks():
    capacity, busy = parse_proc_stat(PROC_STAT.format(user=600, system=200, idle=1000,
                                                      iowait=200))
    assert (capacity, busy) == (2000, 800)  # idle and iowait are not busy


def test_self_stat_counts_fields_after_the_command_name():
    assert parse_self_stat(SELF_STAT.format(utime=321, stime=79)) == 400


def test_cpu_share_of_this_process_and_the_others():
    before = CpuTimes(capacity=10_000, busy=4_000, own=1_000)
    # 2 cores for 5 s at 100 ticks/s: 1000 ticks; 900 of them busy, 300 of those ours.
    after = CpuTimes(capacity=11_000, busy=4_900, own=1_300)
    share = cpu_share(before, after)
    assert share.own == pytest.approx(0.3) and share.other == pytest.approx(0.6)
    assert cpu_share(before, None) is None and cpu_share(before, before) is None


def test_this_machine_reports_counters():
    now = cpu_times()  # Linux: /proc is there
    assert now is not None and now.capacity >= now.busy >= now.own >= 0


def test_intervals_are_written_as_brackets():
    assert interval([1.234, 5.6]) == "[1.23, 5.60]"
    assert interval([-9.28, 40.49]) == "[-9.28, 40.49]"
    assert interval(None) == "-"


def test_a_clear_run_on_a_quiet_machine_has_no_warning():
    doc = _doc({"ssao": [10.0, 11.0, 12.0, 10.5, 11.5, 10.2, 11.8, 10.9, 11.1, 11.3]},
               cpu=cpu_share(CpuTimes(0, 0, 0), CpuTimes(1000, 500, 450)))  # others: 5 %
    assert doc["cpu"]["other_share"] == pytest.approx(0.05)
    assert honesty_warning(doc) is None


def test_an_interval_reaching_zero_is_one_warning_line():
    # Paired costs straddling 0: the 95 % interval of 10 rounds is the 2nd to the 9th value.
    doc = _doc({"ssao": [10.0] * 10, "hbao": [-3.0, -2.0, -1.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0]})
    assert doc["effects"]["hbao"]["ao_cost_ci_ms"] == [-2.0, 3.0]
    warning = honesty_warning(doc)
    assert warning is not None and "\n" not in warning
    assert "hbao [-2.00, 3.00] ms" in warning and "ssao" not in warning.split("(")[1]
    assert "--frames" in warning and "now 10" in warning


def test_a_busy_machine_is_named_in_the_same_line():
    busy = cpu_share(CpuTimes(0, 0, 0), CpuTimes(1000, 900, 300))  # others: 60 %
    doc = _doc({"ssao": [-1.0, -0.5] + [10.0] * 8}, cpu=busy)
    warning = honesty_warning(doc)
    assert warning.count("\n") == 0
    assert "ssao [-0.50, 10.00] ms" in warning
    assert f"other processes took 60% of the CPU during the timed frames (more than " \
           f"{BUSY_SHARE:.0%})" in warning
    quiet_ci = _doc({"ssao": [10.0] * 10}, cpu=busy)
    assert "zero" not in honesty_warning(quiet_ci) and "60%" in honesty_warning(quiet_ci)


def test_the_report_prints_the_shares_and_bracketed_intervals(capsys):
    from rich.console import Console

    busy = cpu_share(CpuTimes(0, 0, 0), CpuTimes(1000, 900, 300))
    doc = _doc({"ssao": [10.0, 11.0, 12.0, 10.5, 11.5, 10.2, 11.8, 10.9, 11.1, 11.3]}, cpu=busy)
    print_report(doc, Console(width=200, force_terminal=False))
    out = capsys.readouterr().out
    assert "this process 30%, other processes 60%" in out
    lo, hi = doc["effects"]["ssao"]["ao_cost_ci_ms"]
    assert f"[{lo:.2f}, {hi:.2f}]" in out
