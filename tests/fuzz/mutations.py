"""The mutation families: hostile variants of the shipped models and scene files, by (seed, index).

A case is drawn in two steps, so that it can be both replayed and kept:

1. `draw_case(seed, index)` picks the family from the index (a fixed schedule, so every run of
   600 cases has the same mix) and draws everything else from a generator seeded with
   ``(seed, index)``: the source, and a list of *operations*, each a small JSON object with
   concrete values ("set accessors[2].count to 4294967295", "flip byte 913 with 0x40",
   "a chain of 10000 nodes"). The case is a JSON object: family, kind, source, operations,
   extra command-line arguments and a note in words.
2. `build_case(case, folder)` applies the operations to the source's files and writes them to
   `folder`. It uses nothing random: a case written down (the regression corpus) is rebuilt
   exactly even after the drawing code changes.

Families (`FAMILIES`): ``glb_bytes`` (byte flips, truncations, splices and damaged chunk
headers of a GLB), ``gltf_json`` (structured changes to the glTF document and its binary data),
``scene_toml`` (scene-file keys, types, ranges and raw text), ``cli`` (command-line options).

Operations and the layer each works on (applied in this order per file):

* document ("json" for glTF, "toml" for scene files): ``set`` and ``del`` at a path,
  ``chain`` (a node chain), ``many_nodes``, ``many_prims``, ``nest`` (deeply nested lists);
* binary data of a GLB's BIN chunk or a .bin file: ``write`` (hex bytes at an offset);
* raw bytes of the file as written: ``flip``, ``truncate``, ``splice``, ``u32``, ``append``,
  ``flip_text`` and ``truncate_text``.

Values that JSON cannot hold are spelt ``{"$float": "nan"}`` and long strings
``{"$str": "ab", "n": 100000}`` (expanded when the case is built).
"""

from __future__ import annotations

import copy
import json
import struct
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from .sources import MODELS, SCENE_FILES, SCENES, build_glb, digest, parse_glb

FAMILIES = ("glb_bytes", "gltf_json", "scene_toml", "cli")
# The family of case i is SCHEDULE[i % len(SCHEDULE)]: per 20 cases 6 GLB byte cases, 8 glTF
# JSON cases, 5 scene-file cases and 1 command-line case.
SCHEDULE = ("glb_bytes", "gltf_json", "scene_toml", "gltf_json", "glb_bytes", "gltf_json",
            "scene_toml", "glb_bytes", "gltf_json", "cli", "glb_bytes", "gltf_json",
            "scene_toml", "gltf_json", "glb_bytes", "gltf_json", "scene_toml", "glb_bytes",
            "gltf_json", "scene_toml")
RENDER_SIZE = "64x48"

# Which shipped (or derived) GLB a byte or JSON case starts from, with weights: mostly small
# files, so a case costs little more than kurv's start-up.
GLB_SOURCES = {"plane": 3, "box_corner": 3, "textured": 4, "sphere_outside": 1, "truck_glb": 2,
               "helmet": 1, "dragon": 1}
JSON_SOURCES = {**GLB_SOURCES, "truck": 2}

NAN, INF = {"$float": "nan"}, {"$float": "inf"}
NEG_INF = {"$float": "-inf"}
_PLACEHOLDER = "\u0001kurv-fuzz-nest\u0001"


# -- drawing -------------------------------------------------------------------------------


def draw_case(seed: int, index: int) -> dict[str, Any]:
    """The case `index` of the run with `seed` (a JSON-able dict; see the module docstring)."""
    rng = np.random.default_rng([seed, index])
    family = SCHEDULE[index % len(SCHEDULE)]
    case = {"seed": seed, "index": index, "family": family}
    case.update(_DRAWERS[family](rng))
    return case


def _pick(rng: np.random.Generator, options):
    """One of `options` (a sequence, or a dict of option -> weight)."""
    if isinstance(options, dict):
        keys = list(options)
        weights = np.array([options[k] for k in keys], float)
        return keys[rng.choice(len(keys), p=weights / weights.sum())]
    return options[rng.integers(len(options))]


_FILES: dict[str, dict[str, bytes]] = {}


def _source_files(name: str) -> dict[str, bytes]:
    """A source's files, read (or built) once per process."""
    if name not in _FILES:
        _FILES[name] = MODELS[name].read()
    return _FILES[name]


def _model_case(source: str, ops: list, note: str, argv=()) -> dict:
    files = _source_files(source)
    return {"kind": "model", "source": source, "source_digest": digest(files), "ops": ops,
            "argv": list(argv), "note": note}


def _draw_glb_bytes(rng: np.random.Generator) -> dict:
    source = _pick(rng, GLB_SOURCES)
    data = _source_files(source)["model.glb"]
    json_length = struct.unpack_from("<I", data, 12)[0]
    bin_start = 20 + json_length  # the BIN chunk's header
    kind = _pick(rng, ["flip", "flip_json", "flip_bin", "truncate", "truncate_edge", "header",
                       "chunk_json", "chunk_bin", "splice", "drop_bin", "extra_chunk"])
    size = len(data)
    if kind == "flip":
        count = int(_pick(rng, [1, 2, 4, 16, 64]))
        at = [[int(rng.integers(size)), int(rng.integers(1, 256))] for _ in range(count)]
        return _model_case(source, [{"op": "flip", "at": at}],
                           f"{count} random bytes XORed")
    if kind == "flip_json":
        count = int(_pick(rng, [1, 2, 8]))
        at = [[int(rng.integers(20, bin_start)), int(rng.integers(1, 256))]
              for _ in range(count)]
        return _model_case(source, [{"op": "flip", "at": at}],
                           f"{count} bytes of the JSON chunk XORed")
    if kind == "flip_bin" and bin_start + 8 < size:
        count = int(_pick(rng, [1, 4, 32, 256]))
        at = [[int(rng.integers(bin_start + 8, size)), int(rng.integers(1, 256))]
              for _ in range(count)]
        return _model_case(source, [{"op": "flip", "at": at}],
                           f"{count} bytes of the binary chunk XORed")
    if kind in ("truncate", "flip_bin"):
        length = int(rng.integers(0, size))
        return _model_case(source, [{"op": "truncate", "length": length}],
                           f"truncated to {length} of {size} bytes")
    if kind == "truncate_edge":
        edges = [0, 4, 8, 12, 16, 20, bin_start, bin_start + 4, bin_start + 8, size - 1]
        length = max(0, int(_pick(rng, edges)) + int(rng.integers(-2, 3)))
        return _model_case(source, [{"op": "truncate", "length": length}],
                           f"truncated to {length} bytes, near a header or chunk edge")
    if kind == "header":
        offset = int(_pick(rng, [4, 8]))
        value = int(_pick(rng, [0, 1, 3, size - 1, size + 1, size * 2, 0xFFFFFFFF, 0x7FFFFFFF]))
        return _model_case(source,
                           [{"op": "u32", "offset": offset, "value": value}],
                           f"header {'version' if offset == 4 else 'length'} set to {value}")
    if kind == "chunk_json":
        offset = int(_pick(rng, [12, 16]))
        value = int(_pick(rng, [0, 1, json_length - 1, json_length + 1, json_length + 4,
                                size, 0xFFFFFFFF, CHUNK_BIN_VALUE]))
        return _model_case(source,
                           [{"op": "u32", "offset": offset, "value": value}],
                           f"JSON chunk {'length' if offset == 12 else 'type'} set to {value}")
    if kind == "chunk_bin" and bin_start + 8 <= size:
        offset = bin_start + int(_pick(rng, [0, 4]))
        bin_length = struct.unpack_from("<I", data, bin_start)[0]
        value = int(_pick(rng, [0, 4, bin_length - 4, bin_length + 4, bin_length * 2,
                                0xFFFFFFFF, CHUNK_JSON_VALUE, 0x12345678]))
        return _model_case(source,
                           [{"op": "u32", "offset": offset, "value": value}],
                           f"BIN chunk {'length' if offset == bin_start else 'type'} set to "
                           f"{value}")
    if kind == "drop_bin" or kind == "chunk_bin":
        ops = [{"op": "truncate", "length": bin_start}, {"op": "u32", "offset": 8,
                                                         "value": bin_start}]
        return _model_case(source, ops,
                           "the BIN chunk removed (header length fixed)")
    if kind == "extra_chunk":
        extra = struct.pack("<II", 8, int(_pick(rng, [0x4E4F534A, 0x004E4942, 0xDEADBEEF])))
        extra += bytes(rng.integers(0, 256, 8, dtype=np.uint8))
        ops = [{"op": "append", "hex": extra.hex()},
               {"op": "u32", "offset": 8, "value": size + len(extra)}]
        return _model_case(source, ops, "an extra chunk appended")
    # splice: delete and insert random bytes somewhere
    offset = int(rng.integers(size))
    delete = int(_pick(rng, [0, 1, 4, 100, 4096]))
    insert = bytes(rng.integers(0, 256, int(_pick(rng, [0, 1, 3, 64])), dtype=np.uint8))
    delete = delete or (0 if insert else 1)
    return _model_case(source, [{"op": "splice", "offset": offset,
                                                   "delete": delete, "insert": insert.hex()}],
                       f"{delete} bytes at {offset} replaced by {len(insert)} random ones")


CHUNK_JSON_VALUE = 0x4E4F534A
CHUNK_BIN_VALUE = 0x004E4942


def _document(source: str) -> tuple[dict, bytes | None, str]:
    """(glTF document, binary data, name of the file holding the binary) of a model source."""
    files = _source_files(source)
    main = MODELS[source].main
    if main.endswith(".glb"):
        document, binary = parse_glb(files[main])
        return document, binary, main
    document = json.loads(files[main])
    uri = document["buffers"][0].get("uri", "")
    return document, files.get(uri), uri


def _primitives(document: dict) -> list[tuple[int, int, dict]]:
    return [(m, p, prim) for m, mesh in enumerate(document.get("meshes", []))
            for p, prim in enumerate(mesh.get("primitives", []))]


_COMPONENT_BYTES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
_TYPE_COUNT = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

WRONG_VALUES = ["x", "", -1, 0, 1.5, 2**53 + 1, 10**30, True, None, [], [0], {}, {"a": 1},
                NAN, INF]


def _json_paths(value: Any, path=()) -> list[tuple]:
    """Every path in a JSON document (for missing fields and wrong types)."""
    out = [path] if path else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += _json_paths(v, (*path, k))
    elif isinstance(value, list) and len(value) <= 64:
        for i, v in enumerate(value):
            out += _json_paths(v, (*path, i))
    return out


def _draw_gltf_json(rng: np.random.Generator) -> dict:
    source = _pick(rng, JSON_SOURCES)
    document, binary, bin_file = _document(source)
    accessors = document.get("accessors", [])
    views = document.get("bufferViews", [])
    prims = _primitives(document)
    nodes = document.get("nodes", [])
    kind = _pick(rng, ["accessor_count", "accessor_offset", "stride", "view_range",
                       "component_type", "accessor_type", "index_past_vertices", "sparse",
                       "cycle", "chain", "many_nodes", "many_prims", "matrix", "scale",
                       "rotation", "translation", "image", "missing", "wrong_type",
                       "deep_json", "strings", "bad_reference", "bufferless", "buffer_length",
                       "extensions"])

    def case(ops, note, argv=()):
        return _model_case(source, ops, f"{kind}: {note}", argv)

    a = int(rng.integers(len(accessors))) if accessors else 0
    if kind == "accessor_count":
        count = accessors[a]["count"]
        value = int(_pick(rng, [0, 1, count - 1, count + 1, count * 2, 2**31 - 1, 2**32 - 1,
                                2**32 + 3, 10**8, -1]))
        return case([{"op": "set", "path": ["accessors", a, "count"], "value": value}],
                    f"accessors[{a}].count {count} -> {value}")
    if kind == "accessor_offset":
        value = int(_pick(rng, [1, 2, 3, 4, 1 << 20, 2**31, 2**32 + 4, -4]))
        return case([{"op": "set", "path": ["accessors", a, "byteOffset"], "value": value}],
                    f"accessors[{a}].byteOffset = {value}")
    v = int(rng.integers(len(views))) if views else 0
    if kind == "stride":
        value = int(_pick(rng, [0, 1, 2, 3, 4, 5, 252, 256, 1 << 16, 2**31, -12]))
        return case([{"op": "set", "path": ["bufferViews", v, "byteStride"], "value": value}],
                    f"bufferViews[{v}].byteStride = {value}")
    if kind == "view_range":
        key = _pick(rng, ["byteOffset", "byteLength"])
        length = views[v]["byteLength"]
        value = int(_pick(rng, [0, 1, length - 1, length + 4, length * 4, 2**31, 2**32 + 8, -8]))
        return case([{"op": "set", "path": ["bufferViews", v, key], "value": value}],
                    f"bufferViews[{v}].{key} = {value}")
    if kind == "component_type":
        value = int(_pick(rng, [5120, 5121, 5122, 5123, 5125, 5126, 5124, 5130, 0, 1, -5126]))
        return case([{"op": "set", "path": ["accessors", a, "componentType"], "value": value}],
                    f"accessors[{a}].componentType = {value}")
    if kind == "accessor_type":
        value = _pick(rng, ["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4", "vec3",
                            "VEC5", ""])
        return case([{"op": "set", "path": ["accessors", a, "type"], "value": value}],
                    f"accessors[{a}].type = {value!r}")
    if kind == "index_past_vertices" and binary is not None:
        indexed = [(m, p, prim) for m, p, prim in prims if "indices" in prim]
        if indexed:
            m, p, prim = indexed[int(rng.integers(len(indexed)))]
            acc = accessors[prim["indices"]]
            vertices = accessors[prim["attributes"]["POSITION"]]["count"]
            view = views[acc["bufferView"]]
            width = _COMPONENT_BYTES[acc["componentType"]]
            start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
            top = (1 << (8 * width)) - 1
            value = int(_pick(rng, [vertices, vertices + 1, top, top - 1, 1 << (8 * width - 1)]))
            picks = sorted({int(i) for i in rng.integers(acc["count"], size=int(
                _pick(rng, [1, 3, 50])))})
            ops = [{"op": "write", "file": bin_file, "offset": start + i * width,
                    "hex": value.to_bytes(width, "little").hex()} for i in picks]
            return case(ops, f"{len(picks)} indices of mesh {m} primitive {p} set to {value} "
                             f"({vertices} vertices)")
    if kind in ("sparse", "index_past_vertices"):
        count = int(_pick(rng, [1, 3, accessors[a]["count"] + 1, 2**31]))
        index_value = int(_pick(rng, [0, accessors[a]["count"], 2**32 - 1]))
        sparse = {"count": count,
                  "indices": {"bufferView": v, "componentType": int(_pick(rng, [5121, 5123,
                                                                               5125, 5126])),
                              "byteOffset": int(_pick(rng, [0, 4, 2**31]))},
                  "values": {"bufferView": int(rng.integers(len(views))),
                             "byteOffset": int(_pick(rng, [0, 3, 1 << 24]))}}
        ops = [{"op": "set", "path": ["accessors", a, "sparse"], "value": sparse}]
        if index_value and binary is not None:
            ops.append({"op": "write", "file": bin_file,
                        "offset": views[v].get("byteOffset", 0),
                        "hex": index_value.to_bytes(4, "little").hex()})
        return case(ops, f"accessors[{a}] gets a sparse section of count {count}")
    n = int(rng.integers(len(nodes))) if nodes else 0
    if kind == "cycle" and nodes:
        target = _pick(rng, ["self", "root", "pair"])
        if target == "self":
            ops = [{"op": "set", "path": ["nodes", n, "children"], "value": [n]}]
        elif target == "root":
            roots = document["scenes"][document.get("scene", 0)]["nodes"]
            ops = [{"op": "set", "path": ["nodes", n, "children"],
                    "value": [*nodes[n].get("children", []), roots[0]]}]
        else:
            m = len(nodes)
            ops = [{"op": "set", "path": ["nodes", n, "children"], "value": [m]},
                   {"op": "set", "path": ["nodes", m], "value": {"children": [n]}}]
        return case(ops, f"node cycle ({target}) through node {n}")
    mesh = int(rng.integers(len(document.get("meshes", [1])))) if document.get("meshes") else 0
    if kind == "chain":
        depth = int(_pick(rng, [100, 1000, 10_000, 100_000]))
        return case([{"op": "chain", "depth": depth, "mesh": mesh}],
                    f"a chain of {depth} nested nodes above mesh {mesh}")
    if kind == "many_nodes":
        count = int(_pick(rng, [1000, 10_000, 100_000, 1_000_000]))
        return case([{"op": "many_nodes", "count": count, "mesh": mesh}],
                    f"{count} root nodes using mesh {mesh}")
    if kind == "many_prims":
        count = int(_pick(rng, [100, 1000, 10_000, 100_000]))
        return case([{"op": "many_prims", "count": count, "mesh": mesh}],
                    f"mesh {mesh}'s first primitive repeated {count} times")
    if kind == "matrix" and nodes:
        value = _pick(rng, [[0.0] * 16, [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0],
                            [NAN] * 16, [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, INF, 0, 0, 1],
                            [1e30, 0, 0, 0, 0, 1e30, 0, 0, 0, 0, 1e30, 0, 0, 0, 0, 1],
                            [1e-30, 0, 0, 0, 0, 1e-30, 0, 0, 0, 0, 1e-30, 0, 0, 0, 0, 1],
                            [1, 2, 3, 0, 2, 4, 6, 0, 0, 0, 1, 0, 0, 0, 0, 1], [1, 0, 0], "I"])
        ops = [{"op": "del", "path": ["nodes", n, key]} for key in
               ("translation", "rotation", "scale") if key in nodes[n]]
        ops.append({"op": "set", "path": ["nodes", n, "matrix"], "value": value})
        return case(ops, f"nodes[{n}].matrix = {_short(value)}")
    if kind == "scale" and nodes:
        value = _pick(rng, [[0, 0, 0], [0, 1, 1], [-1, 1, 1], [-1, -1, -1], [1e-30] * 3,
                            [1e30] * 3, [1e300] * 3, [NAN, 1, 1], [INF, 1, 1], [1, 1]])
        ops = [{"op": "del", "path": ["nodes", n, "matrix"]}] if "matrix" in nodes[n] else []
        ops.append({"op": "set", "path": ["nodes", n, "scale"], "value": value})
        return case(ops, f"nodes[{n}].scale = {_short(value)}")
    if kind == "rotation" and nodes:
        value = _pick(rng, [[0, 0, 0, 0], [0, 0, 0, 2], [NAN, 0, 0, 1], [1e300, 0, 0, 1],
                            [0, 0, 0], [0.5, 0.5, 0.5, 0.5]])
        ops = [{"op": "del", "path": ["nodes", n, "matrix"]}] if "matrix" in nodes[n] else []
        ops.append({"op": "set", "path": ["nodes", n, "rotation"], "value": value})
        return case(ops, f"nodes[{n}].rotation = {_short(value)}")
    if kind == "translation" and nodes:
        value = _pick(rng, [[1e38, 0, 0], [3e38, 0, 0], [1e308, 1e308, 1e308], [NEG_INF, 0, 0],
                            [1e7, 1e7, 1e7]])
        ops = [{"op": "del", "path": ["nodes", n, "matrix"]}] if "matrix" in nodes[n] else []
        ops.append({"op": "set", "path": ["nodes", n, "translation"], "value": value})
        return case(ops, f"nodes[{n}].translation = {_short(value)}")
    images = document.get("images", [])
    if kind == "image" and images:
        i = int(rng.integers(len(images)))
        damage = _pick(rng, ["flip", "truncate", "mime", "geometry_view", "data_uri", "header"])
        image = images[i]
        if "bufferView" in image and binary is not None:
            view = views[image["bufferView"]]
            start, length = view.get("byteOffset", 0), view["byteLength"]
            if damage == "flip":
                count = int(_pick(rng, [1, 8, 64]))
                ops = [{"op": "write", "file": bin_file, "offset": int(start + o),
                        "hex": bytes([int(rng.integers(256))]).hex()}
                       for o in rng.integers(length, size=count)]
                return case(ops, f"{count} bytes of image {i} overwritten")
            if damage == "header":
                ops = [{"op": "write", "file": bin_file, "offset": start + int(
                    rng.integers(0, 24)), "hex": bytes(rng.integers(0, 256, 4,
                                                                    dtype=np.uint8)).hex()}]
                return case(ops, f"the header of image {i} overwritten")
            if damage == "truncate":
                cut = int(_pick(rng, [0, 8, 33, length // 2, length - 1]))
                return case([{"op": "set", "path": ["bufferViews", image["bufferView"],
                                                    "byteLength"], "value": cut}],
                            f"image {i} cut to {cut} of {length} bytes")
            if damage == "geometry_view":
                return case([{"op": "set", "path": ["images", i, "bufferView"], "value": 0}],
                            f"image {i} reads the index buffer")
        if damage == "mime":
            value = _pick(rng, ["image/gif", "text/html", "", "image/png", "image/jpeg"])
            return case([{"op": "set", "path": ["images", i, "mimeType"], "value": value}],
                        f"images[{i}].mimeType = {value!r}")
        uri = _pick(rng, ["data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAAB",
                          "data:image/png;base64,!!!!", "data:image/jpeg;base64,/9j/4AAQ",
                          "data:,", "missing.png", "CesiumMilkTruck0.bin"])
        ops = [{"op": "del", "path": ["images", i, "bufferView"]}] if "bufferView" in image \
            else []
        ops.append({"op": "set", "path": ["images", i, "uri"], "value": uri})
        return case(ops, f"images[{i}].uri = {uri!r}")
    paths = [p for p in _json_paths(document) if p[0] != "asset"]
    if kind in ("missing", "image"):
        required = [p for p in paths if p[-1] in (
            "count", "componentType", "type", "buffer", "byteLength", "primitives",
            "attributes", "POSITION", "bufferView", "nodes", "source", "mesh", "scenes",
            "accessors", "bufferViews", "buffers", "meshes", "index", "uri")]
        path = list(required[int(rng.integers(len(required)))])
        return case([{"op": "del", "path": path}], f"{_path(path)} removed")
    if kind == "wrong_type":
        path = list(paths[int(rng.integers(len(paths)))])
        value = _pick(rng, WRONG_VALUES)
        return case([{"op": "set", "path": path, "value": value}],
                    f"{_path(path)} = {_short(value)}")
    if kind == "deep_json":
        depth = int(_pick(rng, [100, 1000, 10_000, 100_000, 1_000_000]))
        where = _pick(rng, [["extras"], ["nodes", n, "extras"], ["asset", "extras"],
                            ["accessors", a, "max"]])
        return case([{"op": "nest", "path": where, "depth": depth}],
                    f"{_path(where)} nested {depth} lists deep")
    if kind == "strings":
        text = _pick(rng, [{"$str": "\u00e9\u4e2d\U0001f600", "n": 1000},
                           {"$str": "A", "n": 1_000_000}, {"$str": "\x1b[31m\n", "n": 3},
                           "\ud800", {"$str": "../", "n": 200}])
        where = _pick(rng, [["nodes", n, "name"], ["asset", "generator"], ["asset", "version"],
                            ["meshes", mesh, "name"], ["extensionsUsed"]])
        value = [text] if where == ["extensionsUsed"] else text
        return case([{"op": "set", "path": where, "value": value}],
                    f"{_path(where)} = {_short(value)}")
    if kind == "bad_reference":
        where, value = _pick(rng, [
            (["scene"], 5), (["scene"], -1), (["scenes", 0, "nodes"], [len(nodes) + 3]),
            (["nodes", n, "mesh"], 99), (["nodes", n, "mesh"], -1),
            (["nodes", n, "children"], [2**31]),
            (["accessors", a, "bufferView"], len(views)),
            (["bufferViews", v, "buffer"], 7), (["meshes", mesh, "primitives", 0, "indices"],
                                                len(accessors)),
            (["meshes", mesh, "primitives", 0, "material"], 50),
            (["meshes", mesh, "primitives", 0, "attributes", "POSITION"], len(accessors) + 1),
            (["meshes", mesh, "primitives", 0, "attributes", "TEXCOORD_0"], a),
            (["meshes", mesh, "primitives", 0, "mode"], 7),
            (["meshes", mesh, "primitives", 0, "mode"], 0),
            (["textures"], [{"source": 9}]), (["samplers"], [{"wrapS": 1}])])
        return case([{"op": "set", "path": where, "value": value}],
                    f"{_path(where)} = {_short(value)}")
    if kind == "bufferless":
        count = int(_pick(rng, [10**6, 10**8, 2**31 - 1]))
        ops = [{"op": "del", "path": ["accessors", a, "bufferView"]},
               {"op": "set", "path": ["accessors", a, "count"], "value": count}]
        return case(ops, f"accessors[{a}] without a buffer view, count {count}")
    if kind == "buffer_length":
        value = int(_pick(rng, [0, 1, 2**31, 2**40, -1]))
        return case([{"op": "set", "path": ["buffers", 0, "byteLength"], "value": value}],
                    f"buffers[0].byteLength = {value}")
    value = _pick(rng, [["KHR_draco_mesh_compression"], ["EXT_unknown"], ["KHR_texture_basisu"],
                        "KHR_materials_unlit", [1]])
    return case([{"op": "set", "path": ["extensionsRequired"], "value": value},
                 {"op": "set", "path": ["extensionsUsed"], "value": value}],
                f"extensionsRequired = {_short(value)}")


def _path(path) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path).lstrip(".")


def _short(value: Any) -> str:
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


_CAMERA_VALUES = {
    "eye": [[NAN, 0, 0], [INF, 0, 0], [1e308, 1e308, 1e308], [0, 0], "x", [0, 0, "a"],
            [1e-300, 0, 0]],
    "target": [[NAN, 0, 0], [NEG_INF, 1, 1], [-1e308, 0, 0], [], 5],
    "up": [[0, 0, 0], [NAN, 1, 0], [0, 1e-300, 0], [INF, 0, 0], [0, 1]],
    "fov": [0, 0.5, 1, 170, 179.999, 180, 360, -45, NAN, INF, "45", True, 10**20],
    "near": [0, -1, 1e-300, 1e-6, 1e6, 1e308, NAN, INF, "0.1"],
    "far": [0, -1, 1e-5, 1e308, 1e38, NAN, INF, 1e-300],
}


def _draw_scene_toml(rng: np.random.Generator) -> dict:
    name = _pick(rng, SCENE_FILES)
    document = tomllib.loads((SCENES / name).read_text(encoding="utf-8"))
    kind = _pick(rng, ["camera", "camera", "eye_target", "up_parallel", "near_far", "size",
                       "type", "effect_view", "params", "strings", "unknown", "fit",
                       "raw_flip", "raw_truncate", "raw_text", "missing"])
    ops: list[dict] = []
    note = kind
    if kind == "camera":
        key = _pick(rng, list(_CAMERA_VALUES))
        value = _pick(rng, _CAMERA_VALUES[key])
        ops = _explicit_camera(document) + [{"op": "set", "path": ["camera", key],
                                             "value": value}]
        note = f"camera.{key} = {_short(value)}"
    elif kind == "eye_target":
        point = _pick(rng, [[1, 2, 3], [0, 0, 0], [1e308, 0, 0]])
        jitter = _pick(rng, [0.0, 1e-13, 1e-9, 5e-324])
        ops = _explicit_camera(document) + [
            {"op": "set", "path": ["camera", "eye"], "value": point},
            {"op": "set", "path": ["camera", "target"], "value": [point[0] + jitter, *point[1:]]}]
        note = f"eye {point}, target {jitter:g} away"
    elif kind == "up_parallel":
        direction = _pick(rng, [[0, 1, 0], [0, -3, 0], [0, 1, 1e-12], [0, 1e-300, 0]])
        ops = _explicit_camera(document) + [
            {"op": "set", "path": ["camera", "eye"], "value": [0, 5, 0]},
            {"op": "set", "path": ["camera", "target"], "value": [0, 0, 0]},
            {"op": "set", "path": ["camera", "up"], "value": direction}]
        note = f"up {direction} along the view"
    elif kind == "near_far":
        near, far = _pick(rng, [(1.0, 1.0), (2.0, 1.0), (1e-6, 1e12), (1e-300, 1.0),
                                (1e-6, 1e308), (1.0, 1.0 + 1e-12), (0.1, INF), (NAN, 1.0)])
        ops = _explicit_camera(document) + [
            {"op": "set", "path": ["camera", "near"], "value": near},
            {"op": "set", "path": ["camera", "far"], "value": far}]
        note = f"near {_short(near)}, far {_short(far)}"
    elif kind == "size":
        value = _pick(rng, [[0, 48], [64, 0], [-64, 48], [16384, 16384], [16384, 8192],
                            [16385, 1], [1, 1], [1, 16384], [2**31, 2], [2**64, 1], [64.0, 48],
                            [64], [64, 48, 1], "64x48", "64X48", "0x0", "huge", [True, 48],
                            [8192, 8192]])
        ops = [{"op": "set", "path": ["size"], "value": value}]
        note = f"size = {_short(value)}"
    elif kind == "type":
        key = _pick(rng, ["model", "size", "effect", "view", "output", "camera", "params"])
        value = _pick(rng, WRONG_VALUES[:2] + [3, 1.5, True, [1, 2], {"x": 1}])
        if value is None:
            value = 0
        ops = [{"op": "set", "path": [key], "value": value}]
        note = f"{key} = {_short(value)}"
    elif kind == "effect_view":
        key = _pick(rng, ["effect", "view"])
        value = _pick(rng, ["", "none", "SSAO", "ssao ", "composite", "depth", "ao_raw",
                            "reference", "\u00e9", {"$str": "x", "n": 100_000}])
        ops = [{"op": "set", "path": [key], "value": value}]
        note = f"{key} = {_short(value)}"
    elif kind == "params":
        from_effects = _effect_params()
        effect = _pick(rng, list(from_effects))
        keys = from_effects[effect] or ["nothing"]
        key = _pick(rng, [*keys, "unknown_key"])
        value = _pick(rng, [NAN, INF, NEG_INF, -1, 0, 10**9, 2**70, 1e308, 1e-308, "1", True,
                            [1], {"a": 1}, 0.5])
        ops = [{"op": "set", "path": ["params", effect, key], "value": value}]
        note = f"params.{effect}.{key} = {_short(value)}"
    elif kind == "strings":
        key = _pick(rng, ["model", "effect", "view", "output"])
        value = _pick(rng, [{"$str": "\u00e9\u4e2d\U0001f600/", "n": 50},
                            {"$str": "a", "n": 5000}, {"$str": "a", "n": 1_000_000},
                            "\u202emodel.glb", "\x1b]0;title\x07x.png", "line\nbreak.png",
                            {"$str": "../", "n": 100}, "nul\u0000.png"])
        ops = [{"op": "set", "path": [key], "value": value}]
        note = f"{key} = {_short(value)}"
    elif kind == "unknown":
        key = _pick(rng, ["colour", "", "\u00e9", {"$str": "k", "n": 10_000}])
        ops = [{"op": "set", "path": [key], "value": 1}]
        note = f"unknown key {_short(key)}"
    elif kind == "fit":
        value = _pick(rng, [[0, 0, 0], [NAN, 0, 1], [0, 1, 0], [INF, 1, 1], [1e-300, 0, 0]])
        key = _pick(rng, ["direction", "up"])
        ops = [{"op": "set", "path": ["camera"], "value": {"fit": True, key: value}}]
        note = f"fit camera with {key} {_short(value)}"
    elif kind == "missing":
        key = _pick(rng, ["model", "camera"])
        ops = [{"op": "del", "path": [key]}] if key in document else []
        note = f"{key} removed"
    elif kind == "raw_flip":
        ops = [{"op": "flip_text", "count": int(_pick(rng, [1, 4, 16])),
                "seed": int(rng.integers(2**31))}]
        note = "random bytes of the text XORed"
    elif kind == "raw_truncate":
        ops = [{"op": "truncate_text", "fraction": float(rng.uniform(0, 1))}]
        note = "the text truncated"
    else:
        text = _pick(rng, [
            {"hex": "fffe0041"}, {"parts": [["\ufeff", 1]]},
            {"parts": [["x = ", 1], ["[", 100_000], ["]", 100_000], ["\n", 1]]},
            {"parts": [["x = ", 1], ["{a = ", 5_000], ["1", 1], ["}", 5_000], ["\n", 1]]},
            {"parts": [["# ", 1], ["c", 17 << 20], ["\n", 1]]}, {"parts": [["\u0000", 1]]},
            {"parts": [["[camera]\n", 1]]}, {"parts": [["size = [64, 48]\n", 1]]},
            {"parts": [["extra = ", 1], ["9", 5000], ["\n", 1]]}])
        ops = [{"op": "append", **text}]
        note = f"appended {_short(text)}"
    return {"kind": "scene", "source": name, "ops": ops, "argv": [], "note": note,
            "size_from_file": kind == "size"}


def _explicit_camera(document: dict) -> list[dict]:
    """Operations that give the scene an explicit camera (if it fits one), so camera keys apply."""
    camera = document.get("camera", {})
    if "eye" in camera and "target" in camera:
        return []
    return [{"op": "set", "path": ["camera"], "value": {"eye": [2.0, 1.5, 3.0],
                                                        "target": [0.0, 0.0, 0.0]}}]


def _effect_params() -> dict[str, list[str]]:
    """effect -> parameter names, from the shipped scene files (no kurv import needed)."""
    out: dict[str, set[str]] = {"curvature_ao": {"radius"}, "ssao": {"radius"},
                                "hbao": {"radius"}, "composite": {"ambient"}}
    for name in SCENE_FILES:
        document = tomllib.loads((SCENES / name).read_text(encoding="utf-8"))
        for effect, table in document.get("params", {}).items():
            out.setdefault(effect, set()).update(table)
    return {k: sorted(v) for k, v in sorted(out.items())}


def _draw_cli(rng: np.random.Generator) -> dict:
    name = _pick(rng, ["plane.toml", "box_corner.toml", "sphere_outside.toml"])
    option = _pick(rng, ["--size", "--size", "--set", "--effect", "--view", "--aov"])
    if option == "--size":
        value = _pick(rng, ["16384x16384", "16384x8192", "8192x8192", "0x5", "64x", "x",
                            "1e2x5", "\uff16\uff14x48", "-64x48", "64x48x1", "9" * 5000 + "x1",
                            " 64 x 48 ", "0x0", "16384x1", "64x48\n", "٦٤x٤٨"])
        argv = ["--size", value]
    elif option == "--set":
        effect = _pick(rng, list(_effect_params()))
        key = _pick(rng, [*_effect_params()[effect], "x"])
        value = _pick(rng, ["nan", "inf", "-inf", "1e308", "9" * 400, "-0", "", "0x10", "1_0",
                            "\u0661", "true", "[1]"])
        argv = ["--set", f"{effect}.{key}={value}"]
    elif option == "--aov":
        value = _pick(rng, ["depth=", "=x.npy", "depth=x.png", "depth={scene}.npy",
                            "reference=r.npy", "depth=" + "d" * 300 + ".npy",
                            "depth=sub/dir/x.npy"])
        argv = ["--aov", value]
    else:
        value = _pick(rng, ["", "none", "\u00e9", "a" * 10_000, "--size", "composite", "ao"])
        argv = [option, value]
    if "--size" not in argv:
        argv = [*argv, "--size", RENDER_SIZE]
    return {"kind": "scene", "source": name, "ops": [], "argv": argv,
            "note": f"{option} {_short(argv[1])}", "size_from_file": True}


_DRAWERS = {"glb_bytes": _draw_glb_bytes, "gltf_json": _draw_gltf_json,
            "scene_toml": _draw_scene_toml, "cli": _draw_cli}


# -- building ------------------------------------------------------------------------------


def _expand(value: Any) -> Any:
    """Replace the {"$float": ...} and {"$str": ..., "n": ...} spellings by their values."""
    if isinstance(value, dict):
        if set(value) == {"$float"}:
            return float(value["$float"])
        if set(value) == {"$str", "n"}:
            return value["$str"] * value["n"]
        return {_expand(k) if isinstance(k, dict) else k: _expand(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_expand(v) for v in value]
    return value


def _set(document: Any, path: list, value: Any) -> None:
    """document[path] = value, creating missing tables and appending at a list's end."""
    *parents, last = [_expand(p) for p in path]
    node = document
    for key in parents:
        if isinstance(node, list):
            key = min(int(key), len(node) - 1) if node else 0
            if not node:
                node.append({})
        elif key not in node or not isinstance(node[key], (dict, list)):
            node[key] = {}
        node = node[key]
    if isinstance(node, list):
        if isinstance(last, int) and last >= len(node):
            node.append(value)
        else:
            node[int(last)] = value
    else:
        node[last] = value


def _delete(document: Any, path: list) -> None:
    node = document
    for key in path[:-1]:
        try:
            node = node[key]
        except (KeyError, IndexError, TypeError):
            return
    try:
        del node[path[-1]]
    except (KeyError, IndexError, TypeError):
        pass


def _apply_document(document: dict, ops: list[dict]) -> list[tuple[list, int]]:
    """Apply the document operations; returns the (path, depth) of each ``nest``."""
    nests = []
    for op in ops:
        kind = op["op"]
        if kind == "set":
            _set(document, op["path"], _expand(op["value"]))
        elif kind == "del":
            _delete(document, op["path"])
        elif kind == "nest":
            _set(document, op["path"], _PLACEHOLDER)
            nests.append(op["depth"])
        elif kind == "chain":
            start = len(document.setdefault("nodes", []))
            depth = op["depth"]
            document["nodes"] += [{"children": [start + i + 1]} for i in range(depth - 1)]
            document["nodes"].append({"mesh": op["mesh"]})
            document["scenes"] = [{"nodes": [start]}]
            document["scene"] = 0
        elif kind == "many_nodes":
            start = len(document.setdefault("nodes", []))
            count = op["count"]
            document["nodes"] += [{"mesh": op["mesh"], "translation": [i % 100, i // 100 % 100,
                                                                       i // 10_000]}
                                  for i in range(count)]
            document["scenes"] = [{"nodes": list(range(start, start + count))}]
            document["scene"] = 0
        elif kind == "many_prims":
            primitives = document["meshes"][op["mesh"]]["primitives"]
            primitives[:] = [copy.deepcopy(primitives[0]) for _ in range(op["count"])]
    return nests


def _dump_json(document: dict, nests: list[int]) -> bytes:
    text = json.dumps(document, ensure_ascii=False, allow_nan=True)
    for depth in nests:  # json.dumps would recurse too deeply itself
        text = text.replace(json.dumps(_PLACEHOLDER, ensure_ascii=False),
                            "[" * depth + "]" * depth, 1)
    return text.encode("utf-8", "surrogatepass")


def _apply_bytes(data: bytes, ops: list[dict]) -> bytes:
    out = bytearray(data)
    for op in ops:
        kind = op["op"]
        if kind == "flip":
            for offset, xor in op["at"]:
                if offset < len(out):
                    out[offset] ^= xor
        elif kind == "truncate":
            del out[op["length"]:]
        elif kind == "splice":
            o = op["offset"]
            out[o:o + op["delete"]] = bytes.fromhex(op["insert"])
        elif kind == "u32":
            if op["offset"] + 4 <= len(out):
                struct.pack_into("<I", out, op["offset"], op["value"])
        elif kind == "write":
            o = op["offset"]
            patch = bytes.fromhex(op["hex"])
            if o + len(patch) <= len(out):
                out[o:o + len(patch)] = patch
        elif kind == "append":  # hex bytes, or text given as [piece, repeat] parts
            out += bytes.fromhex(op["hex"]) if "hex" in op else "".join(
                piece * repeat for piece, repeat in op["parts"]).encode("utf-8", "surrogatepass")
        elif kind == "flip_text":
            rng = np.random.default_rng(op["seed"])
            for _ in range(op["count"]):
                if out:
                    out[int(rng.integers(len(out)))] ^= int(rng.integers(1, 256))
        elif kind == "truncate_text":
            del out[int(len(out) * op["fraction"]):]
    return bytes(out)


_DOCUMENT_OPS = {"set", "del", "nest", "chain", "many_nodes", "many_prims"}


def build_case(case: dict, folder: Path) -> dict[str, Any]:
    """Write the case's files into `folder` (which exists and is empty).

    Returns:
        {"input": path given to kurv render, "argv": the arguments after it, "names": the
        files an error line may name, "expected": files the case itself wrote}.
    """
    folder = Path(folder)
    if case["kind"] == "model":
        return _build_model(case, folder)
    return _build_scene(case, folder)


def _build_model(case: dict, folder: Path) -> dict[str, Any]:
    source = MODELS[case["source"]]
    files = dict(_source_files(case["source"]))
    ops = case["ops"]
    main = source.main
    doc_ops = [op for op in ops if op["op"] in _DOCUMENT_OPS]
    writes: dict[str, list[dict]] = {}
    raw: dict[str, list[dict]] = {}
    for op in ops:
        if op["op"] == "write":
            writes.setdefault(op.get("file", main), []).append(op)
        elif op["op"] not in _DOCUMENT_OPS:
            raw.setdefault(op.get("file", main), []).append(op)
    if main.endswith(".glb"):
        if doc_ops or writes.get(main):
            document, binary = parse_glb(files[main])
            nests = _apply_document(document, doc_ops)
            if binary is not None and writes.get(main):
                binary = _apply_bytes(binary, writes.pop(main))
            files[main] = build_glb(_dump_json(document, nests), binary)
    elif doc_ops:
        document = json.loads(files[main])
        files[main] = _dump_json(document, _apply_document(document, doc_ops))
    for name, edits in writes.items():
        files[name] = _apply_bytes(files[name], edits)
    for name, edits in raw.items():
        files[name] = _apply_bytes(files[name], edits)
    for name, data in files.items():
        (folder / name).write_bytes(data)
    names = [str(folder / name) for name in files]
    return {"input": folder / main, "argv": list(case.get("argv", [])) + ["--size", RENDER_SIZE],
            "names": names, "expected": sorted(files)}


def _build_scene(case: dict, folder: Path) -> dict[str, Any]:
    source = SCENES / case["source"]
    document = tomllib.loads(source.read_text(encoding="utf-8"))
    model = (SCENES / document["model"]).resolve()
    document["model"] = str(model)
    ops = case["ops"]
    _apply_document(document, [op for op in ops if op["op"] in _DOCUMENT_OPS])
    try:
        text = tomli_w.dumps(document).encode("utf-8", "surrogatepass")
    except (TypeError, ValueError):  # a value TOML cannot hold: write it as JSON-ish text
        text = "\n".join(f"{k} = {json.dumps(v)}" for k, v in document.items()).encode()
    text = _apply_bytes(text, [op for op in ops if op["op"] not in _DOCUMENT_OPS])
    path = folder / "scene.toml"
    path.write_bytes(text)
    argv = list(case.get("argv", []))
    if not case.get("size_from_file"):
        argv += ["--size", RENDER_SIZE]
    options = [a for a in argv if a.startswith("--")]  # a bad option's error names the option
    # What --aov NAME=PATH asks for is an output too (relative paths land in the case folder).
    outputs = [value.partition("=")[2].replace("{scene}", path.stem)
               for option, value in zip(argv, argv[1:], strict=False) if option == "--aov"]
    return {"input": path, "argv": argv, "names": [str(path), str(model), *options],
            "expected": ["scene.toml"], "outputs": [o for o in outputs if o]}


def describe(case: dict) -> str:
    """One line: family, source and what was done."""
    return f"{case['family']} {case['source']}: {case['note']}"
