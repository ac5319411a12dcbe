"""Markdown tables for docs/motion.md from `kurv compare --motion --json` files.

    python -m benchmarks.motion_tables motion/dragon_orbit.json motion/sponza_orbit.json ...

One table per file (each variant without and with accumulation: MAE over the frames, the last
frame's, flicker, ghosting, lag), and for files with GTAO's presets the issue's target: from
which frame on GTAO low and medium with accumulation keep each frame's MAE within 10 % of GTAO
high's (without accumulation) MAE on the same frame, and the worst ratio after frame 8.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from kurv.engine.reference.sequence import relative_lag
from kurv.tools.motion_compare import ACCUMULATED

TARGET_FRAMES = 8  # the issue: within 10 % after at most 8 frames
TARGET_MARGIN = 1.1
HIGH = "gtao"  # GTAO's default preset is XeGTAO's high


def _f(value) -> str:
    return "-" if value is None else f"{value:.4f}"


def table(doc: dict, name: str) -> str:
    """The scores of one run as a markdown table."""
    w, h = doc["size"]
    seq = doc["sequence"]
    step = (f"{seq['step']:g} degrees per frame" if seq["kind"] == "orbit"
            else f"{seq['step']:g} frames per second")
    lines = [f"**{name}**, {w}x{h}, {seq['kind']} of {seq['frames']} frames ({step}), radius "
             f"{doc['radius']:.3g}, reference {doc['spp']} spp per frame", "",
             "| effect | MAE | last frame | flicker | temporal error | ghosting | lag (frames) |",
             "|---|---|---|---|---|---|---|"]
    effects = doc["effects"]
    for label, m in effects.items():
        lag = "-" if m["lag"] is None else str(m["lag"])
        twin = effects.get(label.removesuffix(ACCUMULATED))
        if label.endswith(ACCUMULATED) and twin is not None:  # as kurv compare reports it now
            lag = str(relative_lag(m["mae"], twin["mae"]))
        elif label + ACCUMULATED in effects:
            lag = "0"
        lines.append(f"| `{label}` | {_f(m['mean_mae'])} | {_f(m['mae'][-1])} | "
                     f"{_f(m['flicker'])} | {_f(m.get('temporal_error'))} | {_f(m['ghosting'])} | "
                     f"{lag} |")
    return "\n".join(lines)


def target(doc: dict, name: str) -> str | None:
    """The issue's GTAO target on one run, in words (None without GTAO high in it)."""
    effects = doc["effects"]
    if HIGH not in effects:
        return None
    high = effects[HIGH]["mae"]
    out = []
    for preset in ("low", "medium"):
        label = f"gtao[{preset}] +acc"
        if label not in effects:
            continue
        mae = effects[label]["mae"]
        ratios = [m / hm for m, hm in zip(mae, high, strict=True)]
        within = [r <= TARGET_MARGIN for r in ratios]
        reached = next((k for k in range(len(within)) if all(within[k:])), None)
        after = ratios[TARGET_FRAMES:] or ratios[-1:]
        verdict = ("met" if reached is not None and reached <= TARGET_FRAMES else "missed")
        out.append(f"{name}: GTAO {preset} with accumulation is within 10 % of GTAO high's "
                   f"per-frame MAE from frame {reached if reached is not None else '-'} on "
                   f"(target: frame {TARGET_FRAMES}): {verdict}; its MAE / high's after frame "
                   f"{TARGET_FRAMES}: worst {max(after):.3f}, mean "
                   f"{sum(after) / len(after):.3f}")
    return "\n".join(out) if out else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("files", nargs="+", type=Path)
    args = parser.parse_args()
    for path in args.files:
        doc = json.loads(path.read_text())
        name = Path(doc["scene"]).stem
        print(table(doc, name))
        print()
        verdict = target(doc, name)
        if verdict:
            print(verdict)
            print()


if __name__ == "__main__":
    main()
