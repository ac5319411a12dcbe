"""The quality suite: every AO effect against the ray-traced reference on many scenes, radii and
failure classes, split into a tuning and a check set by a fixed rule.

    python -m benchmarks.quality_suite [--set tune|check|all] [--size 320x240] [--spp 64]
        [--effects E ...] [--models DIR ...] [--radii 0.3,1,3] [--temporal N] [--jobs N]
        [--out DIR]

The cases (benchmarks/quality_cases.py: the procedural stress scenes of engine/scene/stress.py,
the repository's scene and model files, and the models under ``--models``), each at 0.3x, 1x
and 3x its radius, are compared like `kurv compare` (tools/comparison.py: the raw estimators,
blur off) with every effect of SUITE_EFFECTS; each effect is also rendered *as used* (its own
blur default, the denoiser on where it has one). Scores per effect: the compare measures (MAE,
RMSE, bias, SSIM, artefact, the echo measure, temporal with ``--temporal``, per region) of the
raw image, and MAE, RMSE, bias, ꟻLIP and echo of the image as used (engine/reference/
perceptual.py; ꟻLIP of the raw image is left null: it costs a second per image); on the orb
scenes the roundness of the contact shadow. The references come from the on-disk cache when
they were traced before.

Writes into ``--out`` (default quality-suite/): suite.json (every score), headline.json (the
same without the per-region scores, compact), summary.md (the
summary per set and the per-case tables), contact-<set>.png (per case the reference and each
effect's error map) and rows/<case>.png; prints the summary tables. docs/quality.md "The
quality suite" documents the method, the split and the measures.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from kurv.benchmarks.quality_cases import RADIUS_SCALES, SETS, Case, cases

# The ten variants of issue 19 (the compare list, GTAO's low preset and its visibility bitmask,
# and no AO at all, whose MAE is the reference's mean), and the radius-scale curvature AO, the
# default when benchmarks/results/'s baseline was made (its curvature_ao rows).
SUITE_EFFECTS = ("curvature_ao", "curvature_ao[radius]", "curvature_ao[multi]",
                 "curvature_ao[paper]", "ssao", "hbao", "hbao[directions=4,steps=4]", "gtao[low]",
                 "gtao", "gtao[mode=bitmask]", "none")
BASELINES = ("gtao", "hbao")  # what the summary compares every effect with: GTAO high, HBAO 8x4
# The summary's groups of cases: each set, then each set's stress and model cases apart.
GROUPS = ("tune", "check", "all", "tune/stress", "tune/model", "check/stress", "check/model")
TRIVIAL_MAE = 1e-3  # a case where every effect's MAE is below this is left out of the summary
RATIO_EPSILON = 1e-3  # MAE ratios are (a + eps) / (b + eps): cases both get right are 1, not 0/0
ERROR_LIMIT = 0.3  # the contact sheet's colour scale: error -0.3 (blue) to +0.3 (red)
TILE = (128, 96)  # pixels per image on the contact sheet
SYMMETRY_DISTANCE = 0.35  # the orb's shadow is read at orb radius + this x the AO radius ...
SYMMETRY_WIDTH = 0.1  # ... over a ring this x the AO radius wide


def case_scores(offscreen, case: Case, variants, options: dict[str, Any],
                folder: Path) -> tuple[dict[str, Any], np.ndarray | None]:
    """Compare every variant on one case; returns its JSON entry and its contact-sheet row."""
    from kurv.effects import NO_AO, default_config
    from kurv.engine.params import Override
    from kurv.engine.reference import perceptual
    from kurv.engine.scene import stress
    from kurv.engine.scene.scene_file import SceneFile
    from kurv.tools.comparison import compare
    from kurv.tools.reference import reference_radius

    source = case.source
    path = source.path
    contact = None
    if source.stress is not None:
        built = stress.scene(source.stress)
        path = stress.write_scene(built, folder / "stress", options["size"])
        contact = built.contact
    assert path is not None
    scene = SceneFile.load(path, default_config())
    size = options["size"]
    radius = reference_radius(offscreen.stage(scene, size=size)) * case.scale
    start = time.perf_counter()
    result = compare(offscreen, scene, variants, size=size, radius=radius, spp=options["spp"],
                     progress=False, orbit=options["temporal"], workers=options["workers"],
                     flip=False)  # ꟻLIP of the images as used, below (a second each)
    scored = result.labels > 0
    reference = result.reference.ao
    entry: dict[str, Any] = {
        "case": case.name, "source": source.name, "set": source.set, "kind": source.kind,
        "group": source.group, "scale": case.scale, "radius": radius,
        "reference_mean": float(reference[scored].mean()) if scored.any() else None,
        "pixels": int(scored.sum()), "reference_cached": result.reference.cached,
        "effects": {}}
    used_images = {}
    edges = perceptual.reference_edges(reference, result.geometry)
    for v in variants:
        raw = result.images[v.name]
        if v.effect == NO_AO:
            used = raw
        else:
            stage = offscreen.stage(scene, size=size, effect=v.effect, overrides=[
                *v.overrides, Override(v.effect, "radius", radius)],
                **dict(v.settings))  # a variant's frame settings: ssao[ao_resolution=half]
            used = offscreen.render(stage, ("ao",)).arrays["ao"]
        used_images[v.name] = used
        scores = dict(result.scores[v.name])  # the raw estimator's, echo included
        used_stats = _error_stats(used, reference, scored)
        used_stats["flip"] = perceptual.flip(used, reference, scored, result.geometry)
        used_stats["echo"] = perceptual.echo(used, reference, result.geometry, scored, edges)
        scores["used"] = used_stats
        entry["effects"][v.name] = scores
    if contact is not None:
        entry["symmetry"] = _symmetry(result, used_images, contact, radius)
    entry["seconds"] = time.perf_counter() - start
    row = _sheet_row(result, used_images)
    return entry, row


def _error_stats(estimate: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> dict:
    from kurv.engine.reference.metrics import error_stats

    return dict(error_stats(estimate, reference, mask))


def _symmetry(result, images: dict[str, np.ndarray], contact: dict, radius: float) -> dict:
    """The contact shadow's roundness (perceptual.contact_symmetry) of the reference and of
    every effect as used, at orb radius + SYMMETRY_DISTANCE r."""
    from kurv.engine.reference.perceptual import contact_symmetry

    hits = result.reference.hits
    distance = contact["orb"] + SYMMETRY_DISTANCE * radius
    args = dict(points=hits.points, mask=result.geometry, centre=contact["centre"],
                normal=contact["normal"], distance=distance, width=SYMMETRY_WIDTH * radius)
    out = {"distance": distance, "reference": contact_symmetry(result.reference.ao, **args)}
    for name, ao in images.items():
        out[name] = contact_symmetry(ao, **args)
    return out


def _sheet_row(result, images: dict[str, np.ndarray]) -> np.ndarray:
    """One contact-sheet row (uint8 RGB): the reference's visibility, then each effect's error
    as used (estimate - reference: red over-occludes, blue misses; grey background)."""
    from matplotlib import colormaps
    from PIL import Image

    geometry = result.geometry
    cmap = colormaps["RdBu_r"]
    tiles = []
    grey = np.array([138, 148, 166], np.uint8)
    ref = np.where(geometry[..., None], (255 * (1 - result.reference.ao))[..., None]
                   .repeat(3, axis=2), grey).astype(np.uint8)
    tiles.append(ref)
    for ao in images.values():
        e = np.clip((ao - result.reference.ao) / (2 * ERROR_LIMIT) + 0.5, 0, 1)
        rgb = (255 * cmap(e)[..., :3]).astype(np.uint8)
        tiles.append(np.where(geometry[..., None], rgb, grey).astype(np.uint8))
    small = [np.asarray(Image.fromarray(t).resize(TILE, Image.Resampling.BOX)) for t in tiles]
    return np.concatenate(small, axis=1)


def _run_chunk(chunk: list[Case], effects: list[str], options: dict[str, Any],
               out: str) -> list[dict[str, Any]]:
    """Run `chunk` in this process with one renderer (a worker of ``--jobs``)."""
    from PIL import Image

    from kurv.effects import pipeline, registry
    from kurv.engine.errors import KurvError
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.tools.variants import parse_variants

    variants = parse_variants(",".join(effects), registry())
    rows = Path(out) / "rows"
    rows.mkdir(parents=True, exist_ok=True)
    entries = []
    with OffscreenRenderer(pipeline()) as offscreen, tempfile.TemporaryDirectory() as tmp:
        for case in chunk:
            try:
                entry, row = case_scores(offscreen, case, variants, options, Path(tmp))
            except Exception as err:  # noqa: BLE001  # one bad model must not end the run
                if not isinstance(err, KurvError):  # a bug: show where, and go on
                    traceback.print_exc()
                entry, row = {"case": case.name, "source": case.source.name,
                              "set": case.source.set, "kind": case.source.kind,
                              "error": f"{type(err).__name__}: {err}"}, None
            if row is not None:
                Image.fromarray(row).save(rows / f"{_stem(case.name)}.png")
            entries.append(entry)
            note = entry.get("error") or f"{entry['seconds']:.1f} s"
            print(f"  {case.name}: {note}", flush=True)
    return entries


def _stem(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-._" else "_" for c in name)


def _run_task(task: tuple[Case, list[str], dict[str, Any]]) -> tuple[dict[str, Any], Any]:
    """One case as one task of a Dask cluster (tools/cases.py `run_tasks`): its JSON entry and
    its contact-sheet row, scored with a renderer of its own in a folder of its own; the client
    writes the row (a worker's disk is not the client's)."""
    from PIL import Image

    case, effects, options = task
    with tempfile.TemporaryDirectory() as folder:
        (entry,) = _run_chunk([case], effects, options, folder)
        row_path = Path(folder) / "rows" / f"{_stem(case.name)}.png"
        row = np.asarray(Image.open(row_path)) if row_path.is_file() else None
    return entry, row


def run(case_list: list[Case], effects: list[str], options: dict[str, Any], out: Path,
        jobs: int = 1, scheduler: str | None = None) -> list[dict[str, Any]]:
    """Every case's JSON entry, in `case_list`'s order, computed in `jobs` processes, or as one
    task per case (model and radius) on the Dask cluster of `scheduler`."""
    if scheduler is not None:
        from PIL import Image

        from kurv.tools.cases import run_tasks

        rows = out / "rows"
        rows.mkdir(parents=True, exist_ok=True)
        entries = []
        for entry, row in run_tasks(_run_task, [(c, effects, options) for c in case_list],
                                    scheduler=scheduler):
            if row is not None:
                Image.fromarray(row).save(rows / f"{_stem(entry['case'])}.png")
            entries.append(entry)
        return entries
    if jobs <= 1:
        return _run_chunk(case_list, effects, options, str(out))
    chunks = [case_list[i::jobs] for i in range(jobs)]
    with ProcessPoolExecutor(jobs, mp_context=get_context("spawn")) as pool:
        parts = list(pool.map(_run_chunk, chunks, [effects] * jobs, [options] * jobs,
                              [str(out)] * jobs))
    by_name = {e["case"]: e for part in parts for e in part}
    return [by_name[c.name] for c in case_list]


# -- the summary ---------------------------------------------------------------------------


def summarise(entries: list[dict[str, Any]], effects: list[str]) -> dict[str, Any]:
    """Per set and effect: mean MAE, wins and MAE ratios against the baselines, mean ꟻLIP and
    echo (as used), the worst case; over the informative cases (`informative`)."""
    summary: dict[str, Any] = {}
    for which in GROUPS:
        chosen = [e for e in entries if _in_group(e, which) and informative(e)]
        if not chosen:
            continue
        per: dict[str, Any] = {}
        for name in effects:
            mae = np.array([e["effects"][name]["mae"] for e in chosen], float)
            row: dict[str, Any] = {
                "cases": len(chosen), "mae": float(mae.mean()),
                "flip_used": _mean(e["effects"][name]["used"]["flip"] for e in chosen),
                "echo_used": _mean(e["effects"][name]["used"]["echo"] for e in chosen),
                "echo_raw": _mean(e["effects"][name]["echo"] for e in chosen),
                "bias": _mean(e["effects"][name]["bias"] for e in chosen),
            }
            temporal = [e["effects"][name]["temporal"] for e in chosen]
            if all(t is not None for t in temporal):
                row["temporal"] = float(np.mean(temporal))
                others = [n for n in effects if _effect(n) not in (_effect(name), "none")]
                if others and name != "none":  # cases where no other method is lower
                    row["temporal_lowest"] = sum(
                        e["effects"][name]["temporal"]
                        <= min(e["effects"][n]["temporal"] for n in others) + 1e-9
                        for e in chosen)
            for base in BASELINES:
                if base not in effects:
                    continue
                ref = np.array([e["effects"][base]["mae"] for e in chosen], float)
                ratio = (mae + RATIO_EPSILON) / (ref + RATIO_EPSILON)
                flip_b = [e["effects"][base]["used"]["flip"] for e in chosen]
                flip_e = [e["effects"][name]["used"]["flip"] for e in chosen]
                echo_b = [e["effects"][base]["used"]["echo"] for e in chosen]
                echo_e = [e["effects"][name]["used"]["echo"] for e in chosen]
                worst = int(np.argmax(ratio))
                row[f"vs_{base}"] = {
                    "mae_wins": int(np.sum(mae <= ref + 1e-6)),
                    "mae_ratio_geomean": float(np.exp(np.mean(np.log(ratio)))),
                    "mae_ratio_max": float(ratio[worst]), "worst_case": chosen[worst]["case"],
                    "mae_within_1.15": int(np.sum(ratio <= 1.15)),
                    "flip_wins": sum(a <= b + 1e-9 for a, b in zip(flip_e, flip_b, strict=True)),
                    "echo_wins": sum(a <= b + 1e-9 for a, b in zip(echo_e, echo_b, strict=True))}
            per[name] = row
        summary[which] = per
    symmetry = {e["case"]: {k: v for k, v in e["symmetry"].items() if k != "distance"}
                for e in entries if e.get("symmetry")}
    summary["orb_symmetry"] = symmetry
    return summary


HEADLINE_KEYS = ("mae", "bias", "ssim", "artefact", "echo", "temporal")


def headline(document: dict[str, Any]) -> dict[str, Any]:
    """suite.json without the per-region scores: per case and effect the raw image's
    HEADLINE_KEYS and the used image's MAE, ꟻLIP and echo (what benchmarks/results/ keeps)."""
    out = {k: v for k, v in document.items() if k != "cases"}
    out["cases"] = []
    for e in document["cases"]:
        entry = {k: v for k, v in e.items() if k != "effects"}
        if "effects" in e:
            entry["effects"] = {
                name: {**{k: m[k] for k in HEADLINE_KEYS},
                       **{f"used_{k}": m["used"][k] for k in ("mae", "flip", "echo")}}
                for name, m in e["effects"].items()}
        out["cases"].append(entry)
    return out


def _in_group(entry: dict[str, Any], group: str) -> bool:
    """Whether a case belongs to a summary group: "tune", "check", "all", or a set and a kind
    ("check/stress", "tune/model")."""
    which, _, kind = group.partition("/")
    return which in ("all", entry["set"]) and kind in ("", entry["kind"])


def informative(entry: dict[str, Any]) -> bool:
    """Whether a case can tell effects apart: it ran, has scored pixels, and some effect's MAE
    reaches TRIVIAL_MAE (on a convex or open scene every effect is exact, and every effect
    would tie)."""
    return ("effects" in entry and entry["pixels"] > 0
            and max(m["mae"] for m in entry["effects"].values()) >= TRIVIAL_MAE)


def _rounded(value: Any) -> Any:
    """`value` (JSON data) with every float rounded to 5 decimals (the scores' precision is
    far coarser; the files stay small)."""
    if isinstance(value, float):
        return round(value, 5)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value


def _effect(label: str) -> str:
    """The effect a variant label runs: ``curvature_ao[multi]`` -> ``curvature_ao``."""
    return label.split("[")[0]


def _spread(value: dict | None) -> str:
    return "-" if value is None else f"{value['spread']:.3f} ({value['mean']:.3f})"


def _count(wins: int | None, cases: int) -> str:
    return "-" if wins is None else f"{wins}/{cases}"


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def summary_markdown(summary: dict[str, Any], effects: list[str]) -> str:
    """The summary as Markdown tables, one per set."""
    lines = []
    for which in GROUPS:
        if which not in summary:
            continue
        per = summary[which]
        n = next(iter(per.values()))["cases"]
        lines += [f"**{which}** ({n} cases; wins: cases at or below the baseline; FLIP and echo "
                  "as used, the denoiser on)", "",
                  "| effect | mean MAE | bias | MAE <= GTAO | MAE <= 1.15 GTAO | "
                  "MAE / GTAO (geo-mean, max) | MAE <= HBAO | MAE / HBAO (geo-mean, max) | "
                  "FLIP | FLIP <= GTAO | echo | echo <= HBAO | "
                  "temporal lowest of the other methods |",
                  "|---" * 13 + "|"]
        for name in effects:
            r = per[name]
            g, h = r.get("vs_gtao", {}), r.get("vs_hbao", {})
            lines.append(
                f"| {name} | {r['mae']:.4f} | {_f(r['bias'], True)} | "
                f"{g.get('mae_wins', '-')}/{n} | {g.get('mae_within_1.15', '-')}/{n} | "
                f"{_f(g.get('mae_ratio_geomean'), p=2)}, "
                f"{_f(g.get('mae_ratio_max'), p=2)} | {h.get('mae_wins', '-')}/{n} | "
                f"{_f(h.get('mae_ratio_geomean'), p=2)}, {_f(h.get('mae_ratio_max'), p=2)} | "
                f"{_f(r['flip_used'])} | {g.get('flip_wins', '-')}/{n} | "
                f"{_f(r['echo_used'])} | {h.get('echo_wins', '-')}/{n} | "
                f"{_count(r.get('temporal_lowest'), n)} |")
        lines.append("")
    sym = summary.get("orb_symmetry", {})
    if sym:
        names = ["reference", *effects]
        lines += ["**orb contact shadow**: spread of the sector means / their mean (target "
                  "< 0.15), and in brackets that mean A (as used)", "",
                  "| case | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        for case, values in sym.items():
            lines.append(f"| {case} | " + " | ".join(_spread(values.get(k)) for k in names)
                         + " |")
        lines.append("")
    return "\n".join(lines)


def case_markdown(entries: list[dict[str, Any]], effects: list[str], key: str,
                  used: bool = False) -> str:
    """One row per case: `key` (e.g. "mae") of every effect."""
    title = f"{key} ({'as used' if used else 'raw, blur off'})"
    lines = [f"**{title}** per case", "", "| case | set | ref A | " + " | ".join(effects) + " |",
             "|---" * (len(effects) + 3) + "|"]
    for e in entries:
        if "effects" not in e:
            lines.append(f"| {e['case']} | {e['set']} | {e.get('error', '')} |")
            continue
        cells = [_f((e["effects"][n]["used"] if used else e["effects"][n])[key])
                 for n in effects]
        lines.append(f"| {e['case']} | {e['set']} | {_f(e['reference_mean'])} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _f(value, signed: bool = False, p: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:+.{p}f}" if signed else f"{value:.{p}f}"


def contact_sheets(entries: list[dict[str, Any]], effects: list[str], out: Path) -> list[Path]:
    """contact-<set>.png: the rows of each set's cases, labelled, under a header."""
    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default(size=11)
    label_w, header = 190, 18
    written = []
    for which in SETS:
        rows = [(e["case"], out / "rows" / f"{_stem(e['case'])}.png") for e in entries
                if e["set"] == which]
        rows = [(n, p) for n, p in rows if p.exists()]
        if not rows:
            continue
        width = label_w + TILE[0] * (len(effects) + 1)
        sheet = Image.new("RGB", (width, header + TILE[1] * len(rows)), (255, 255, 255))
        draw = ImageDraw.Draw(sheet)
        for i, title in enumerate(["reference", *effects]):
            draw.text((label_w + i * TILE[0] + 2, 3), title[:22], fill=(0, 0, 0), font=font)
        for j, (name, path) in enumerate(rows):
            y = header + j * TILE[1]
            sheet.paste(Image.open(path), (label_w, y))
            draw.text((3, y + TILE[1] // 2 - 6), name[-32:], fill=(0, 0, 0), font=font)
        path = out / f"contact-{which}.png"
        sheet.save(path)
        written.append(path)
    return written


def print_summary(summary: dict[str, Any], effects: list[str]) -> None:
    """The summary tables on the terminal (rich)."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    console = Console(width=None if sys.stdout.isatty() else 160)
    for which in (*SETS, "all"):
        if which not in summary:
            continue
        per = summary[which]
        n = next(iter(per.values()))["cases"]
        table = Table(title=f"{which}: {n} cases (FLIP and echo as used)")
        for column in ("effect", "MAE", "bias", "<=GTAO", "/GTAO", "<=HBAO", "/HBAO", "FLIP",
                       "FLIP<=GTAO", "echo", "echo<=HBAO"):
            table.add_column(column, justify="left" if column == "effect" else "right")
        for name in effects:
            r = per[name]
            g, h = r.get("vs_gtao", {}), r.get("vs_hbao", {})
            table.add_row(escape(name), _f(r["mae"]), _f(r["bias"], True),
                          str(g.get("mae_wins", "-")),
                          _f(g.get("mae_ratio_geomean"), p=2), str(h.get("mae_wins", "-")),
                          _f(h.get("mae_ratio_geomean"), p=2), _f(r["flip_used"]),
                          str(g.get("flip_wins", "-")), _f(r["echo_used"]),
                          str(h.get("echo_wins", "-")))
        console.print(table)


def write_results(document: dict[str, Any], out: Path) -> list[Path]:
    """suite.json, headline.json and summary.md of `document` (its summary made here)."""
    from kurv.engine.output import write_text

    entries, effects = document["cases"], document["effects"]
    document["summary"] = summarise(entries, effects)
    write_text(out / "suite.json", json.dumps(_rounded(document), indent=1) + "\n")
    write_text(out / "headline.json", json.dumps(_rounded(headline(document))) + "\n")
    size = document["size"]
    informative_count = sum(informative(e) for e in entries)
    md = [f"Quality suite: {len(entries)} cases ({informative_count} informative: some effect's "
          f"MAE >= {TRIVIAL_MAE:g}), {size[0]}x{size[1]}, {document['spp']} spp, "
          f"{document['seconds']:.0f} s\n", summary_markdown(document["summary"], effects),
          case_markdown(entries, effects, "mae"), case_markdown(entries, effects, "flip", True),
          case_markdown(entries, effects, "echo", True)]
    write_text(out / "summary.md", "\n".join(md))
    return [out / "suite.json", out / "headline.json", out / "summary.md"]


def resummarise(path: Path, out: Path) -> int:
    """`--summarise`: the summary, headline and Markdown of a suite.json written before."""
    document = json.loads(path.read_text())
    out.mkdir(parents=True, exist_ok=True)
    written = write_results(document, out)
    print_summary(document["summary"], document["effects"])
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run the cases, write and print the results."""
    from kurv.effects import registry
    from kurv.engine.config import parse_size
    from kurv.engine.errors import KurvError
    from kurv.tools.variants import parse_variants

    parser = argparse.ArgumentParser(prog="python -m benchmarks.quality_suite",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--set", choices=(*SETS, "all"), default="all", dest="which",
                        help="which cases: the tuning set, the check set or all (default)")
    parser.add_argument("--size", default="320x240", help="image size (default 320x240)")
    parser.add_argument("--spp", type=int, default=64, help="reference rays per pixel "
                        "(default 64)")
    parser.add_argument("--effects", nargs="+", metavar="EFFECT",
                        help=f"variants as for kurv compare (default: {','.join(SUITE_EFFECTS)})")
    parser.add_argument("--models", nargs="+", type=Path, default=[], metavar="DIR",
                        help="also every model file under these folders")
    parser.add_argument("--radii", default=",".join(f"{k:g}" for k in RADIUS_SCALES),
                        help="radius scales, comma-separated (default 0.3,1,3)")
    parser.add_argument("--only", metavar="TEXT", help="only the cases whose name contains TEXT")
    parser.add_argument("--temporal", type=int, default=0, metavar="N",
                        help="also the temporal error over N views (each traces a reference)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run the cases as tasks (one per model and radius) on the Dask "
                        "cluster of this scheduler, e.g. tcp://10.0.0.5:8786")
    parser.add_argument("--out", type=Path, default=Path("quality-suite"),
                        help="output folder (default quality-suite/)")
    parser.add_argument("--summarise", type=Path, metavar="SUITE_JSON",
                        help="run nothing: summarise this suite.json again into --out")
    args = parser.parse_args(argv)
    if args.summarise:
        return resummarise(args.summarise, args.out)
    try:
        size = parse_size(args.size)
        effects = [v.name for v in parse_variants(",".join(args.effects or SUITE_EFFECTS),
                                                  registry())]
        scales = tuple(float(k) for k in args.radii.split(","))
        if not all(math.isfinite(k) and k > 0 for k in scales):
            raise KurvError("radius scales must be positive numbers", "--radii")
        for folder in args.models:
            if not folder.is_dir():
                raise KurvError(f"'{folder}' is not a folder", "--models")
        if args.jobs < 1 or not 16 <= args.spp <= 65535:
            raise KurvError("--jobs must be at least 1 and --spp 16 to 65535", "--jobs")
    except (KurvError, ValueError) as err:
        print(f"kurv: {err}", file=sys.stderr)
        return 2
    chosen = cases(args.which, [f.resolve() for f in args.models], scales)
    if args.only:
        chosen = [c for c in chosen if args.only in c.name]
    cores = len(os.sched_getaffinity(0))
    options = {"size": size, "spp": args.spp, "temporal": args.temporal,
               "workers": max(1, cores // args.jobs)}
    print(f"{len(chosen)} cases x {len(effects)} effects, {size[0]}x{size[1]}, {args.spp} spp, "
          f"{args.jobs} job(s)", flush=True)
    start = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    entries = run(chosen, effects, options, args.out, args.jobs, args.scheduler)
    seconds = time.perf_counter() - start
    document = {"size": list(size), "spp": args.spp, "set": args.which, "radius_scales": scales,
                "temporal_views": args.temporal, "effects": effects, "seconds": seconds,
                "load_average": os.getloadavg(), "cases": entries}
    written = write_results(document, args.out)
    sheets = contact_sheets(entries, effects, args.out)
    print_summary(document["summary"], effects)
    print(f"{seconds:.0f} s; wrote " + ", ".join(str(p) for p in [*written, *sheets]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
