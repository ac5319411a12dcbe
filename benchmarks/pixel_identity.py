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
    normals; the blurs; an effect's own radius; the frame's radius), and GTAO's other shader
    variants (mode x normals x blur): image and ao_raw, ao;
  * every scene x each AO effect at half resolution (``ao_resolution = half``: the downsample,
    the effect and its blur at half size, the upsamples), at its defaults and with its blur
    switched, and curvature AO's other half-size paths (pixel scale, two_pass, the pyramid):
    image and ao_raw, ao;
  * every scene x each AO effect accumulated (``accumulate``: the temporal pass, with the
    G-buffer's motion vectors on an animated scene), the fourth frame of one session: image and
    ao_raw, ao;
  * ``kurv compare --json`` and ``kurv profile --json`` on one small scene: the nested keys;
  * the same variants as a scene on the fixture ``fixture_facets``, a glTF written here: a
    ground quad with normals, a tent whose vertex normals are all zero (the G-buffer's facet
    normal, its outside front-facing and its inside, through the open ends, back-facing), the
    same tent and a quad with normals as alpha BLEND (the transparent pass, both its normal
    rules), all double-sided. No shipped scene has zero normals or BLEND surfaces.

    python benchmarks/pixel_identity.py record /tmp/pixels_main.json
    python benchmarks/pixel_identity.py check /tmp/pixels_main.json [--only bunny,plane]
    python benchmarks/pixel_identity.py check /tmp/pixels_main.json --only fixture_facets
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import json
import subprocess
import sys
import tempfile
from collections import Counter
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
    # the rest of gtao.frag's variants: MODE x NORMALS x WRITE_EDGES (blur)
    ("gtao[mode=bitmask,normals=depth]", "gtao", {"mode": "bitmask", "normals": "depth"}, None),
    ("gtao[mode=bitmask,blur=false]", "gtao", {"mode": "bitmask", "blur": False}, None),
    ("gtao[normals=depth,blur=false]", "gtao", {"normals": "depth", "blur": False}, None),
    ("gtao[mode=bitmask,normals=depth,blur=false]", "gtao",
     {"mode": "bitmask", "normals": "depth", "blur": False}, None),
)


# (label, effect, params) at ao_resolution = half: defaults, the blur switched, other paths.
HALF: tuple[tuple[str, str, dict[str, Any]], ...] = (
    *((f"{e}[half]", e, {}) for e in ("ssao", "hbao", "gtao", "curvature_ao")),
    ("ssao[half,blur=false]", "ssao", {"blur": False}),
    ("hbao[half,blur=false]", "hbao", {"blur": False}),
    ("gtao[half,blur=false]", "gtao", {"blur": False}),
    ("curvature_ao[half,blur=true]", "curvature_ao", {"blur": True}),
    ("curvature_ao[half,scale=pixel]", "curvature_ao", {"scale": "pixel"}),
    ("curvature_ao[half,pipeline=two_pass]", "curvature_ao", {"pipeline": "two_pass"}),
    ("curvature_ao[half,levels=2]", "curvature_ao", {"levels": 2}),
)
ACCUMULATED = ("ssao", "hbao", "gtao", "curvature_ao")  # accumulate = true, frame 4 of a session
ACCUMULATED_FRAMES = 4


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
    for label, effect, params in HALF:
        with kurv.open(path, size=SIZE, effect=effect, params={effect: params},
                       ao_resolution="half", report=lambda line: None) as session:
            shot = session.shot("ao_raw", "ao")
            out[f"{label}|composite"] = _digest(shot.image.array)
            out[f"{label}|ao_raw"] = _digest(shot.arrays["ao_raw"])
            out[f"{label}|ao"] = _digest(shot.arrays["ao"])
    for effect in ACCUMULATED:
        label = f"{effect}[accumulate]"
        with kurv.open(path, size=SIZE, effect=effect, params={effect: {"accumulate": True}},
                       report=lambda line: None) as session:
            for _ in range(ACCUMULATED_FRAMES):
                shot = session.shot("ao_raw", "ao")
            out[f"{label}|composite"] = _digest(shot.image.array)
            out[f"{label}|ao_raw"] = _digest(shot.arrays["ao_raw"])
            out[f"{label}|ao"] = _digest(shot.arrays["ao"])
    return out


def _write_fixture(folder: Path) -> Path:
    """The fixture scene `fixture_facets` (see the module docstring) as a scene file in
    `folder`: a .gltf with its buffer in a data: URI, and its camera."""
    ground = ([[-3, 0, -3], [3, 0, -3], [3, 0, 3], [-3, 0, 3]], [[0, 1, 0]] * 4)
    tent = [[-1, 0, 1], [0, 1, 1], [0, 1, -1], [-1, 0, -1], [1, 0, 1], [1, 0, -1]]
    quads = [[0, 1, 2, 3], [1, 4, 5, 2]]  # the two roof planes, both wound outwards
    meshes = [  # (positions, normals, quads, RGBA, alpha mode)
        (ground[0], ground[1], [[0, 3, 2, 1]], [0.8, 0.8, 0.8, 1.0], "OPAQUE"),
        (tent, [[0, 0, 0]] * 6, quads, [0.9, 0.6, 0.3, 1.0], "OPAQUE"),
        ([[x + 2.2, y, z] for x, y, z in tent], [[0, 0, 0]] * 6, quads, [0.3, 0.6, 0.9, 0.5],
         "BLEND"),
        ([[-2.5, 0.2, 1.8], [-0.5, 0.2, 1.8], [-0.5, 1.4, 1.2], [-2.5, 1.4, 1.2]],
         [[0, 0.447, 0.894]] * 4, [[0, 1, 2, 3]], [0.9, 0.2, 0.2, 0.4], "BLEND"),
    ]
    blob = bytearray()
    doc: dict[str, Any] = {"asset": {"version": "2.0"}, "bufferViews": [], "accessors": [],
                           "meshes": [], "materials": [], "nodes": [], "scenes": [{}]}

    def accessor(rows: Any, dtype: str, kind: str, bounds: bool = False) -> int:
        a = np.asarray(rows, dtype)
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": a.nbytes}
        blob.extend(a.tobytes())
        doc["bufferViews"].append(view)
        acc = {"bufferView": len(doc["bufferViews"]) - 1, "count": len(a), "type": kind,
               "componentType": 5126 if dtype == "f4" else 5125}
        if bounds:  # glTF requires them on POSITION
            acc["min"], acc["max"] = a.min(0).tolist(), a.max(0).tolist()
        doc["accessors"].append(acc)
        return len(doc["accessors"]) - 1

    for positions, normals, faces, colour, mode in meshes:
        tris = [[q[0], q[1], q[2], q[0], q[2], q[3]] for q in faces]
        attributes = {"POSITION": accessor(positions, "f4", "VEC3", bounds=True),
                      "NORMAL": accessor(normals, "f4", "VEC3")}
        indices = accessor(np.ravel(tris), "u4", "SCALAR")
        doc["materials"].append({"alphaMode": mode, "doubleSided": True,
                                 "pbrMetallicRoughness": {"baseColorFactor": colour}})
        doc["meshes"].append({"primitives": [{"attributes": attributes, "indices": indices,
                                              "material": len(doc["materials"]) - 1}]})
        doc["nodes"].append({"mesh": len(doc["meshes"]) - 1})
    doc["scenes"][0]["nodes"] = list(range(len(doc["nodes"])))
    doc["buffers"] = [{"byteLength": len(blob), "uri": "data:application/octet-stream;base64,"
                       + base64.b64encode(bytes(blob)).decode()}]
    (folder / "fixture_facets.gltf").write_text(json.dumps(doc))
    scene = folder / "fixture_facets.toml"
    scene.write_text('model = "fixture_facets.gltf"\nradius = 0.5\n[camera]\n'
                     "eye = [1.2, 1.6, 4.2]\ntarget = [0.6, 0.5, 0.0]\nfov = 55.0\n")
    return scene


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
    if not only or "fixture_facets" in only:
        with tempfile.TemporaryDirectory() as tmp:
            result["pixels"]["fixture_facets"] = _render_scene(_write_fixture(Path(tmp)))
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
        tally = Counter(key.split("|")[1] if "|" in key else key for key in bad)
        print("by variant (all scenes):\n  " + "\n  ".join(
            f"{count:4d}  {variant}" for variant, count in tally.most_common()))
        return 1
    print(f"identical: {n} hashes, {len(result['json'])} JSON key sets")
    return 0


if __name__ == "__main__":
    sys.exit(main())
