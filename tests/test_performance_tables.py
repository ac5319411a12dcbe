"""benchmarks/performance_tables.py: the ratios its tables print are the profile's costs over
each other, each the right way up (issue 3's targets as speed-ups, issue 19's as a fraction)."""

from __future__ import annotations

from benchmarks.performance_tables import table


def _profile() -> dict:
    def effect(cost: float) -> dict:
        return {"ao_cost_ms": cost, "ao_cost_ci_ms": [cost - 1, cost + 1],
                "frame_ms": 50.0 + cost, "texture_bytes": 3 * 2**20}

    return {"scene": "scenes/default.toml", "size": [1280, 960], "device": "GPU", "frames": 60,
            "gl_version": "4.6", "timer": "elapsed", "reference": "none",
            "effects": {"none": effect(0.0), "curvature_ao": effect(2.0), "ssao": effect(3.0),
                        "hbao[directions=4,steps=4]": effect(4.0), "gtao": effect(8.0)}}


def _row(text: str, name: str) -> list[str]:
    line = next(row for row in text.splitlines() if row.startswith(f"| `{name}` |"))
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_ratios_are_the_costs_over_each_other():
    text = table(_profile())
    # effect, cost, SSAO-16 / it, HBAO 4x4 / it, it / GTAO high raw, frame ms, fps, MiB
    assert _row(text, "curvature_ao")[1:5] == ["2.00 [1.00, 3.00]", "1.50x", "2.00x", "0.25x"]
    assert _row(text, "gtao")[2:5] == ["0.38x", "0.50x", "1.00x"]
    assert _row(text, "none")[2:5] == ["-", "-", "-"]  # the frame without AO: no ratios
    assert _row(text, "ssao")[5:] == ["53.0", "18.9", "3.0"]


def test_without_gtao_in_the_run_its_column_is_empty():
    profile = _profile()
    del profile["effects"]["gtao"]
    assert _row(table(profile), "curvature_ao")[4] == "-"
