"""The files the fuzzing harness mutates: the shipped models and scene files, and two derived ones.

Every source is a set of files (the one given to ``kurv render`` first, then what it refers to).
The shipped ones are read from the repository's scenes/ folder. Two are derived from them,
deterministically, because no shipped model has what they exercise in a small file:

* ``textured``: a quad of two primitives, one with an embedded 16x16 PNG base-colour texture and
  one with a 16x16 JPEG (made with Pillow), in a 3 KB GLB: damaged image data, cheaply.
* ``truck_glb``: the Cesium milk truck (.gltf + .bin + .png) packed into one GLB, its PNG in the
  binary chunk.

Also here: reading and writing the GLB container (glTF 2.0 section 4.4), which the mutations use
to change the JSON or the binary chunk and rebuild a well-formed file around them.
"""

from __future__ import annotations

import hashlib
import io
import json
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
ASSETS = SCENES / "assets"

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A  # "JSON" as a little-endian uint32
CHUNK_BIN = 0x004E4942  # "BIN\0"


@dataclass(frozen=True)
class Source:
    """A model (or scene file) to mutate.

    Attributes:
        name: how cases refer to it.
        files: file name in the case folder -> where its bytes come from (a path, or a builder).
        main: the file given to ``kurv render``.
    """

    name: str
    files: tuple[tuple[str, object], ...]
    main: str

    def read(self) -> dict[str, bytes]:
        """Every file's bytes, by its name in the case folder."""
        return {name: origin() if callable(origin) else Path(origin).read_bytes()
                for name, origin in self.files}


def parse_glb(data: bytes) -> tuple[dict, bytes | None]:
    """The JSON document and the binary chunk (or None) of a well-formed GLB."""
    json_length, _ = struct.unpack_from("<II", data, 12)
    document = json.loads(data[20:20 + json_length])
    offset = 20 + json_length
    binary = None
    if offset + 8 <= len(data):
        bin_length, kind = struct.unpack_from("<II", data, offset)
        if kind == CHUNK_BIN:
            binary = data[offset + 8:offset + 8 + bin_length]
    return document, binary


def build_glb(json_text: bytes, binary: bytes | None) -> bytes:
    """A GLB around a JSON text and a binary chunk, each padded to 4 bytes (spaces, zeros)."""
    json_text += b" " * (-len(json_text) % 4)
    chunks = struct.pack("<II", len(json_text), CHUNK_JSON) + json_text
    if binary is not None:
        binary += b"\0" * (-len(binary) % 4)
        chunks += struct.pack("<II", len(binary), CHUNK_BIN) + binary
    return GLB_MAGIC + struct.pack("<II", 2, 12 + len(chunks)) + chunks


def _textured_glb() -> bytes:
    """Two unit quads side by side, one with a PNG and one with a JPEG texture."""
    yy, xx = np.mgrid[0:16, 0:16]
    pixels = np.stack([xx * 16, yy * 16, (xx ^ yy) * 16], axis=-1).astype(np.uint8)
    images = []
    for fmt in ("PNG", "JPEG"):
        out = io.BytesIO()
        Image.fromarray(pixels).save(out, format=fmt, **({"quality": 90} if fmt == "JPEG" else {}))
        images.append(out.getvalue())
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    normal = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    index = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    parts = [index.tobytes() + b"\0\0", quad.tobytes(), (quad + [1.2, 0, 0]).astype(
        np.float32).tobytes(), normal.tobytes(), uv.tobytes(), *images]
    views, binary = [], b""
    for part in parts:
        views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": len(part)})
        binary += part + b"\0" * (-len(part) % 4)
    views[0]["byteLength"] = 12
    accessors = [
        {"bufferView": 0, "componentType": 5123, "count": 6, "type": "SCALAR"},
        {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3",
         "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3",
         "min": [1.2, 0, 0], "max": [2.2, 1, 0]},
        {"bufferView": 3, "componentType": 5126, "count": 4, "type": "VEC3"},
        {"bufferView": 4, "componentType": 5126, "count": 4, "type": "VEC2"},
    ]
    primitive = {"attributes": {"POSITION": 1, "NORMAL": 3, "TEXCOORD_0": 4}, "indices": 0}
    document = {
        "asset": {"version": "2.0", "generator": "kurv fuzz harness"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "name": "quads"}],
        "meshes": [{"primitives": [{**primitive, "material": 0}, {
            **primitive, "attributes": {**primitive["attributes"], "POSITION": 2},
            "material": 1}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": i}}}
                      for i in range(2)],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987}],
        "images": [{"bufferView": 5, "mimeType": "image/png"},
                   {"bufferView": 6, "mimeType": "image/jpeg"}],
        "accessors": accessors, "bufferViews": views,
        "buffers": [{"byteLength": len(binary)}],
    }
    return build_glb(json.dumps(document).encode(), binary)


def _truck_glb() -> bytes:
    """The Cesium milk truck as one GLB: its .bin, then its PNG, in the binary chunk."""
    folder = ASSETS / "cesium-milk-truck"
    document = json.loads((folder / "CesiumMilkTruck.gltf").read_text())
    binary = (folder / "CesiumMilkTruck0.bin").read_bytes()
    binary += b"\0" * (-len(binary) % 4)
    png = (folder / "CesiumMilkTruck.png").read_bytes()
    document["bufferViews"].append({"buffer": 0, "byteOffset": len(binary),
                                    "byteLength": len(png)})
    document["images"] = [{"bufferView": len(document["bufferViews"]) - 1,
                           "mimeType": "image/png"}]
    binary += png
    document["buffers"] = [{"byteLength": len(binary)}]
    return build_glb(json.dumps(document).encode(), binary)


def _asset(*parts: str) -> Path:
    return ASSETS.joinpath(*parts)


_TRUCK = ASSETS / "cesium-milk-truck"

MODELS = {
    "plane": Source("plane", (("model.glb", _asset("analytic", "plane.glb")),), "model.glb"),
    "box_corner": Source("box_corner", (("model.glb", _asset("analytic", "box_corner.glb")),),
                         "model.glb"),
    "sphere_outside": Source("sphere_outside", (("model.glb", _asset(
        "analytic", "sphere_outside.glb")),), "model.glb"),
    "textured": Source("textured", (("model.glb", _textured_glb),), "model.glb"),
    "truck_glb": Source("truck_glb", (("model.glb", _truck_glb),), "model.glb"),
    "helmet": Source("helmet", (("model.glb", _asset("damaged-helmet", "DamagedHelmet.glb")),),
                     "model.glb"),
    "dragon": Source("dragon", (("model.glb", _asset("dragon", "dragon.glb")),), "model.glb"),
    "truck": Source("truck", (("model.gltf", _TRUCK / "CesiumMilkTruck.gltf"),
                              ("CesiumMilkTruck0.bin", _TRUCK / "CesiumMilkTruck0.bin"),
                              ("CesiumMilkTruck.png", _TRUCK / "CesiumMilkTruck.png")),
                    "model.gltf"),
}

# Scene files: each shipped one, whose model is given as an absolute path into scenes/assets.
SCENE_FILES = sorted(p.name for p in SCENES.glob("*.toml"))


def digest(files: dict[str, bytes]) -> str:
    """A short hash of a source's files (recorded with each case, checked on replay)."""
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
    return h.hexdigest()[:16]
