"""Pixel identity across a refactor: hashes of every shipped scene x AO variant x view.

A refactor that claims to change no pixel is checked with this script: ``record`` on the code
before, ``check`` after every step. It drives only the public Python API (``kurv.open``,
``Session.set``, ``Session.shot``), whose shape a refactor keeps, and writes one SHA-256 per
rendered image and exported array (float32 bytes), so two runs agree only when every value is
bit-identical.

The cases, fixed here as data (not read from the code under test, which may change):
  * every scene file in scenes/ x every AO effect at its defaults and at each of its presets
    x every view: the image;
  * the same scenes x the same variants at the composite view: the arrays ao_raw, ao, depth,
    normal, albedo and curvature;
  * every scene x each single change of a choice-, switch- or radius-parameter away from its
    default (curvature AO's pipeline, scale, surface, mode, normal, placement; GTAO's mode and
    normals; the blurs; an effect's own radius; the frame's radius): image and ao_raw, ao;
  * ``kurv compare --json`` and ``kurv profile --json`` on one small scene: the nested keys.

    python benchmarks/pixel_identity.py record /tmp/pixels_main.json
    python benchmarks/pixel_identity.py check /tmp/pixels_main.json [--only bunny,plane]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SIZE = (320, 240)
VIEWS = ("composite", "ao", "ao_raw", "curvature", "normal", "depth", "albedo", "baked",
         "emissive")
ARRAYS = ("ao_raw", "ao", "depth", "normal", "albedo", "curvature")

# (label, effect, params) at every view: each AO effect's defaults and presets.
PRESETS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("none", "none", {}),
    ("curvature_ao", "curvature_ao", {}),
    ("curvature_ao[multi]", "curvature_ao", {"scale": "multi"}),
    ("curvature_ao[paper]", "curvature_ao", {"scale": "pixel", "mode": "paper"}),
    ("ssao", "ssao", {}),
    ("hbao", "hbao", {}),
    ("hbao[4x4]", "hbao", {"directions": 4, "steps": 4}),
    ("gtao", "gtao", {}),
    ("gtao[low]", "gtao", {"slices": 1, "steps": 2}),
    ("gtao[medium]", "gtao", {"slices": 2, "steps": 2}),
    ("gtao[ultra]", "gtao", {"slices": 9, "steps": 3}),
)

# (label, effect, params, frame radius) at the composite view: one change each.
CHANGES: tuple[tuple[str, str, dict[str, Any], Any], ...] = (
    *((f"curvature_ao[pipeline={p},scale=pixel]", "curvature_ao",
       {"pipeline": p, "scale": "pixel"}, None) for p in ("fused", "two_pass", "gbuffer")),
    *((f"curvature_ao[pipeline={p}]", "curvature_ao", {"pipeline": p}, None)
      for p in ("two_pass", "gbuffer")),
    *((f"curvature_ao[scale={s},surface={f}]", "curvature_ao", {"scale": s, "surface": f}, None)
      for s in ("pixel", "radius", "multi") for f in ("auto", "parabola", "circle")),
    ("curvature_ao[mode=paper]", "curvature_ao", {"mode": "paper"}, None),
    ("curvature_ao[normal=geometric]", "curvature_ao", {"normal": "geometric"}, None),
    ("curvature_ao[placement=tangent]", "curvature_ao", {"placement": "tangent"}, None),
    ("curvature_ao[blur=true]", "curvature_ao", {"blur": True}, None),
    ("curvature_ao[radius=0.1]", "curvature_ao", {"radius": 0.1}, None),
    ("curvature_ao radius 0.1", "curvature_ao", {}, 0.1),
    ("ssao[blur=false]", "ssao", {"blur": False}, None),
    ("ssao[radius=0.1]", "ssao", {"radius": 0.1}, None),
    ("ssao radius 0.1", "ssao", {}, 0.1),
    ("hbao[blur=false]", "hbao", {"blur": False}, None),
    ("hbao[attenuation=false]", "hbao", {"attenuation": False}, None),
    ("hbao[radius=0.1]", "hbao", {"radius": 0.1}, None),
    ("gtao[blur=false]", "gtao", {"blur": False}, None),
    ("gtao[radius=0.1]", "gtao", {"radius": 0.1}, None),
    *((f"gtao[mode={m}]", "gtao", {"mode": m}, None) for m in ("bitmask",)),
    *((f"gtao[normals={n}]", "gtao", {"normals": n}, None) for n in ("depth",)),
)


def _digest(array: Any) -> str:
    a = np.ascontiguousarray(np.asarray(array))
    return hashlib.sha256(a.dtype.str.encode() + str(a.shape).encode() + a.tobytes()).hexdigest()


def _render_scene(path: Path) -> dict[str, str]:
    import kurv

    out: dict[str, str] = {}
    for label, effect, params in PRESETS:
        with kurv.open(path, size=SIZE, effect=effect, params={effect: params},
                       report=lambda line: None) as session:
            for view in VIEWS:
                session.set(view=view)
                if view == "composite":
                    shot = session.shot(*ARRAYS)
                    for name in ARRAYS:
                        out[f"{label}|{name}"] = _digest(shot.arrays[name])
                else:
                    shot = session.shot()
                out[f"{label}|{view}"] = _digest(shot.image.array)
    for label, effect, params, radius in CHANGES:
        with kurv.open(path, size=SIZE, effect=effect, params={effect: params},
                       radius=radius if radius is not None else None,
                       report=lambda line: None) as session:
            shot = session.shot("ao_raw", "ao")
            out[f"{label}|composite"] = _digest(shot.image.array)
            out[f"{label}|ao_raw"] = _digest(shot.arrays["ao_raw"])
            out[f"{label}|ao"] = _digest(shot.arrays["ao"])
    return out


def _keys(doc: Any, prefix: str = "") -> list[str]:
    """Every nested key path of a JSON document (list items as [])."""
    out: list[str] = []
    if isinstance(doc, dict):
        for k, v in doc.items():
            out.append(f"{prefix}.{k}")
            out += _keys(v, f"{prefix}.{k}")
    elif isinstance(doc, list):
        for v in doc:
            out += _keys(v, f"{prefix}[]")
    return sorted(set(out))


def _json_keys() -> dict[str, list[str]]:
    """The key paths of `kurv compare --json` and `kurv profile --json` on a small scene."""
    scene = str(REPO / "scenes" / "sphere_inside.toml")
    out = {}
    runs = (("compare", ["--spp", "4"]), ("profile", ["--frames", "2", "--warmup", "0"]))
    for name, extra in runs:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.json"
            run = subprocess.run([str(Path(sys.executable).with_name("kurv")), name, scene,
                                  "--size", "64x48", *extra, "--json", str(path)],
                                 capture_output=True, text=True, cwd=tmp)
            if run.returncode != 0:
                raise SystemExit(f"kurv {name} failed: {run.stderr.strip()}")
            out[name] = _keys(json.loads(path.read_text()))
    return out


def collect(only: list[str] | None) -> dict[str, Any]:
    scenes = sorted((REPO / "scenes").glob("*.toml"))
    result: dict[str, Any] = {"pixels": {}, "json": {}}
    for path in scenes:
        if only and path.stem not in only:
            continue
        result["pixels"][path.stem] = _render_scene(path)
        print(f"{path.stem}: {len(result['pixels'][path.stem])} hashes", file=sys.stderr,
              flush=True)
    if not only or "json" in only:
        result["json"] = _json_keys()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("action", choices=("record", "check"))
    parser.add_argument("file", type=Path)
    parser.add_argument("--only", help="comma-separated scene names (and/or 'json')")
    args = parser.parse_args(argv)
    only = args.only.split(",") if args.only else None
    result = collect(only)
    if args.action == "record":
        args.file.write_text(json.dumps(result, indent=1, sort_keys=True))
        n = sum(len(v) for v in result["pixels"].values())
        print(f"recorded {n} hashes and {len(result['json'])} JSON key sets to {args.file}")
        return 0
    expected = json.loads(args.file.read_text())
    bad = []
    for scene, hashes in result["pixels"].items():
        for key, digest in hashes.items():
            if expected["pixels"].get(scene, {}).get(key) != digest:
                bad.append(f"{scene}|{key}")
        missing = set(expected["pixels"].get(scene, {})) - set(hashes)
        bad += [f"{scene}|{k} (missing)" for k in sorted(missing)]
    for name, keys in result["json"].items():
        if expected["json"].get(name) != keys:
            old, new = set(expected["json"].get(name, [])), set(keys)
            bad.append(f"json {name}: lost {sorted(old - new)}, gained {sorted(new - old)}")
    n = sum(len(v) for v in result["pixels"].values())
    if bad:
        print(f"{len(bad)} of {n} differ:\n  " + "\n  ".join(bad[:60]))
        return 1
    print(f"identical: {n} hashes, {len(result['json'])} JSON key sets")
    return 0


if __name__ == "__main__":
    sys.exit(main())
