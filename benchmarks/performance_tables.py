"""Markdown tables for docs/performance.md from `kurv profile --json` files.

    python -m benchmarks.performance_tables perf/dragon-1280.json perf/dragon-640.json ...

One table per file, labelled with its device, scene, size, timer and load average; each row is
an effect variant: its AO cost, the ratios of SSAO-16's and HBAO 4x4's costs to it (issue 3's
targets: at least 1x), its cost as a fraction of GTAO high's raw (issue 19's target: at most 0.5x),
the frame time and the texture memory.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

TARGETS = ("ssao", "hbao[directions=4,steps=4]")
GTAO_HIGH = "gtao"  # GTAO at its default preset (XeGTAO's high), without its denoiser


def table(doc: dict) -> str:
    """One markdown table for one profile run."""
    effects = doc["effects"]
    base = {t: effects[t]["ao_cost_ms"] for t in TARGETS if t in effects}
    gtao = effects.get(GTAO_HIGH, {}).get("ao_cost_ms")
    w, h = doc["size"]
    load = doc.get("load_average")
    cpu = doc.get("cpu")
    lines = [
        f"**{Path(doc['scene']).stem}, {w}x{h}** on `{doc['device']}` ({doc['gl_version']}), "
        f"timer `{doc['timer']}`, {doc['frames']} frames"
        + (f", load average {load['before'][0]:.2f} before and {load['after'][0]:.2f} after"
           if load else "")
        + (f", other processes {cpu['other_share']:.0%} of the CPU" if cpu else ""),
        "",
        "| effect | AO cost ms (95% CI) | SSAO-16 / it | HBAO 4x4 / it | it / GTAO high raw "
        "| frame ms | fps | textures MiB |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, e in effects.items():
        cost = e["ao_cost_ms"]
        lo, hi = e.get("ao_cost_ci_ms") or (cost, cost)
        reference = name == doc.get("reference")  # the frame without AO: no ratio to make
        ratios = [f"{base[t] / cost:.2f}x" if t in base and cost > 0 and not reference else "-"
                  for t in TARGETS]
        of_gtao = f"{cost / gtao:.2f}x" if gtao and not reference else "-"
        lines.append(
            f"| `{name}` | {cost:.2f} [{lo:.2f}, {hi:.2f}] | {ratios[0]} | {ratios[1]} | {of_gtao} "
            f"| {e['frame_ms']:.1f} | {1000 / e['frame_ms']:.1f} "
            f"| {e['texture_bytes'] / 2**20:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print a table per JSON file."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+", type=Path)
    args = parser.parse_args(argv)
    print("\n\n".join(table(json.loads(p.read_text())) for p in args.files))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
