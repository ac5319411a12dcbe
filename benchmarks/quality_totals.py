"""Totals of quality-suite runs over every case, and the gate of a tuning study.

    python -m benchmarks.quality_totals SUITE_JSON [SUITE_JSON ...] [--baseline EFFECT]

Reads the suite.json or headline.json of one or more `python -m benchmarks.quality_suite` runs
(benchmarks/results/ keeps the headlines; an effect named in
several runs takes its scores from the last), and prints per effect, over *all* their cases (the
suite's own summary leaves out the cases every effect gets within 10⁻³, so its counts move with
the variants in a run): mean MAE and bias (raw), the cases with an MAE at or below GTAO high's,
within 1.15x of it, at or below HBAO 8x4's (ratios (a + 10⁻³) / (b + 10⁻³), as the suite), the
worst ratios, mean ꟻLIP and echo as used, the cases at or below GTAO's ꟻLIP and HBAO's echo, and
the orbs' contact-shadow spreads. With ``--baseline``, each curvature_ao variant is also put
through the gate of docs/curvature-ao.md's second study: a lower mean MAE (G1), more cases at or
below GTAO high (G2), a mean echo not above the baseline's (G3), the spread of the first orb case
at 1x under 0.15 (G4); or, with ``--gate third``, through the third study's
(benchmarks/results/curvature-area3-gate.md, docs/curvature-ao.md "The third study"): a mean
MAE at or below the baseline's (G1), as many cases at or below GTAO high (G2), a mean echo not
above (G3), the first orb case's spread at 1x under 0.15 and at 3x not above the baseline's (G4;
G5, the cost, is a `kurv profile` run); or, with ``--gate fourth``, through the fourth study's
(benchmarks/results/curvature-area4-gate.md, a `high` preset): a mean MAE at most 0.97x the
baseline's (H1), as many cases within 1.15x of GTAO high (H2), a mean echo not above (H3), the
first orb case's spread at 1x under 0.15 and at 3x at most the baseline's or 0.15, whichever is
larger (H4); or, with ``--gate fifth``, through the fifth study's
(benchmarks/results/curvature-area5-gate.md, the cost target at half resolution), which judges
only the variants computed at half resolution (``ao_resolution=half``): a mean MAE at or below
GTAO high's (P1), an MAE at or below GTAO high's on at least half of the cases (P2), a mean echo
not above the baseline's (P3), the first orb case's spread at 1x under 0.15 and at 3x at most the
baseline's or 0.15, whichever is larger (P4; P5, the cost, is a `kurv profile` run). The runs
need `gtao` and `hbao` among their effects.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

RATIO_EPSILON = 1e-3  # as benchmarks/quality_suite.py
ROUND_LIMIT = 0.15  # issue 19: the orb's spread under 15 % of its mean
HIGH_MAE_RATIO = 0.97  # the fourth study: a preset that costs more must cut the mean MAE by 3 %


Table = dict[str, dict[str, Any]]  # case -> effect -> scores


def load(paths: list[Path]) -> tuple[Table, Table, list[str]]:
    """(case -> effect -> scores, case -> effect -> contact symmetry, effects in order)."""
    rows: Table = {}
    symmetry: Table = {}
    effects: list[str] = []
    for path in paths:
        for case in json.loads(path.read_text())["cases"]:
            rows.setdefault(case["case"], {}).update(case["effects"])
            effects += [e for e in case["effects"] if e not in effects]
            for name, value in (case.get("symmetry") or {}).items():
                if isinstance(value, dict):
                    symmetry.setdefault(case["case"], {})[name] = value
    return rows, symmetry, effects


def totals(rows: Table, symmetry: Table, effect: str) -> dict[str, Any]:
    """One effect's totals over every case of `rows`."""
    names = list(rows)

    def raw(e: str, key: str) -> np.ndarray:
        return np.array([rows[c][e][key] for c in names], dtype=float)

    def used(e: str, key: str) -> np.ndarray:
        # suite.json nests the image as used; headline.json (benchmarks/results/) flattens it
        return np.array([rows[c][e]["used"][key] if "used" in rows[c][e]
                         else rows[c][e][f"used_{key}"] for c in names], dtype=float)

    mae = raw(effect, "mae")
    to_gtao = (mae + RATIO_EPSILON) / (raw("gtao", "mae") + RATIO_EPSILON)
    to_hbao = (mae + RATIO_EPSILON) / (raw("hbao", "mae") + RATIO_EPSILON)
    flip, echo = used(effect, "flip"), used(effect, "echo")
    orbs = {c: s[effect]["spread"] for c, s in symmetry.items() if effect in s}
    return {"cases": len(names), "mae": float(mae.mean()),
            "bias": float(raw(effect, "bias").mean()),
            "le_gtao": int((to_gtao <= 1).sum()), "le_115_gtao": int((to_gtao <= 1.15).sum()),
            "worst_gtao": float(to_gtao.max()), "worst_gtao_case": names[int(to_gtao.argmax())],
            "le_hbao": int((to_hbao <= 1).sum()), "worst_hbao": float(to_hbao.max()),
            "worst_hbao_case": names[int(to_hbao.argmax())],
            "flip": float(flip.mean()), "flip_le_gtao": int((flip <= used("gtao", "flip")).sum()),
            "echo": float(echo.mean()), "echo_le_hbao": int((echo <= used("hbao", "echo")).sum()),
            "orbs": orbs}


def gate(t: dict[str, Any], base: dict[str, Any]) -> list[str]:
    """The conditions of the second study's gate that `t` fails against `base`."""
    orb_1x = next((v for c, v in sorted(t["orbs"].items()) if c.endswith("@1x")), None)
    checks = {"G1": t["mae"] < base["mae"], "G2": t["le_gtao"] > base["le_gtao"],
              "G3": t["echo"] <= base["echo"], "G4": orb_1x is not None and orb_1x < ROUND_LIMIT}
    return [name for name, ok in checks.items() if not ok]


def orb(totals: dict[str, Any], scale: str) -> float | None:
    """The spread of the first orb case at this radius scale (``@1x``), None without one."""
    return next((v for c, v in sorted(totals["orbs"].items()) if c.endswith(scale)), None)


def round_orb(t: dict[str, Any], base: dict[str, Any], floor: float = 0.0) -> bool:
    """The orb condition of the third to fifth gates: the first orb case's spread under 0.15 at
    1x, and at 3x at most the baseline's (or `floor`, if larger)."""
    orb_1x, orb_3x, base_3x = orb(t, "@1x"), orb(t, "@3x"), orb(base, "@3x")
    return (orb_1x is not None and orb_1x < ROUND_LIMIT and orb_3x is not None
            and base_3x is not None and orb_3x <= max(base_3x, floor))


def gate_third(t: dict[str, Any], base: dict[str, Any]) -> list[str]:
    """The conditions G1 to G4 of the third study's gate that `t` fails against `base`."""
    checks = {"G1": t["mae"] <= base["mae"], "G2": t["le_gtao"] >= base["le_gtao"],
              "G3": t["echo"] <= base["echo"], "G4": round_orb(t, base)}
    return [name for name, ok in checks.items() if not ok]


def gate_fourth(t: dict[str, Any], base: dict[str, Any]) -> list[str]:
    """The conditions H1 to H4 of the fourth study's gate (a `high` preset: more samples must
    buy a lower MAE) that `t` fails against `base`."""
    checks = {"H1": t["mae"] <= HIGH_MAE_RATIO * base["mae"],
              "H2": t["le_115_gtao"] >= base["le_115_gtao"],
              "H3": t["echo"] <= base["echo"], "H4": round_orb(t, base, ROUND_LIMIT)}
    return [name for name, ok in checks.items() if not ok]


def gate_fifth(t: dict[str, Any], base: dict[str, Any], gtao: dict[str, Any]) -> list[str]:
    """The conditions P1 to P4 of the fifth study's gate (half resolution must keep GTAO high's
    accuracy) that `t` fails against the full-resolution `base` and GTAO high's totals `gtao`."""
    checks = {"P1": t["mae"] <= gtao["mae"],
              "P2": t["le_gtao"] >= math.ceil(t["cases"] / 2),  # 26 of 51
              "P3": t["echo"] <= base["echo"], "P4": round_orb(t, base, ROUND_LIMIT)}
    return [name for name, ok in checks.items() if not ok]


# Each study's gate as (totals, baseline's, GTAO high's) -> the conditions failed.
Gate = Callable[[dict[str, Any], dict[str, Any], dict[str, Any]], list[str]]
GATES: dict[str, Gate] = {"second": lambda t, base, _: gate(t, base),
                          "third": lambda t, base, _: gate_third(t, base),
                          "fourth": lambda t, base, _: gate_fourth(t, base),
                          "fifth": gate_fifth}
PASSES = {"second": "passes", "third": "passes G1-G4", "fourth": "passes H1-H4",
          "fifth": "passes P1-P4"}
HALF = "ao_resolution=half"  # the fifth study's candidates carry it in their variant string


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suites", nargs="+", type=Path, metavar="SUITE_JSON")
    parser.add_argument("--baseline", metavar="EFFECT", help="the default the gate compares with")
    parser.add_argument("--gate", choices=tuple(GATES), default="second",
                        help="which study's gate (default: second)")
    args = parser.parse_args(argv)
    rows, symmetry, effects = load(args.suites)
    base = totals(rows, symmetry, args.baseline) if args.baseline else None
    gtao = totals(rows, symmetry, "gtao")
    print("| effect | cases | mean MAE | bias | MAE <= GTAO | <= 1.15 GTAO | worst / GTAO | "
          "MAE <= HBAO | worst / HBAO | FLIP | FLIP <= GTAO | echo | echo <= HBAO | orbs | gate |")
    print("|" + "---|" * 15)
    for effect in effects:
        t = totals(rows, symmetry, effect)
        verdict = ""
        if (base is not None and effect.startswith("curvature_ao") and effect != args.baseline
                and (args.gate != "fifth" or HALF in effect)):
            failed = GATES[args.gate](t, base, gtao)
            verdict = PASSES[args.gate] if not failed else "fails " + ", ".join(failed)
        orbs = ", ".join(f"{c.split('@')[-1]} {v:.3f}" for c, v in sorted(t["orbs"].items()))
        print(f"| `{effect}` | {t['cases']} | {t['mae']:.4f} | {t['bias']:+.4f} | {t['le_gtao']} | "
              f"{t['le_115_gtao']} | {t['worst_gtao']:.2f} ({t['worst_gtao_case']}) | "
              f"{t['le_hbao']} | {t['worst_hbao']:.2f} ({t['worst_hbao_case']}) | "
              f"{t['flip']:.4f} | {t['flip_le_gtao']} | {t['echo']:.4f} | {t['echo_le_hbao']} | "
              f"{orbs} | {verdict} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
