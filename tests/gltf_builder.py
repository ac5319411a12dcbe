"""Small glTF 2.0 files built by the tests: numpy arrays become buffer views and accessors, and
the document is written as .gltf (buffer in a data: URI or a .bin beside it) or as .glb."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

COMPONENT = {np.dtype("i1"): 5120, np.dtype("u1"): 5121, np.dtype("i2"): 5122,
             np.dtype("u2"): 5123, np.dtype("u4"): 5125, np.dtype("f4"): 5126}
TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class GltfBuilder:
    """A glTF document under construction, with one binary buffer."""

    def __init__(self):
        self.doc: dict = {"asset": {"version": "2.0"}}
        self.bin = bytearray()

    def add(self, key: str, item: dict) -> int:
        """Append `item` to the top-level array `key`; its index."""
        self.doc.setdefault(key, []).append(item)
        return len(self.doc[key]) - 1

    def view(self, data: bytes, stride: int | None = None) -> int:
        """A buffer view over `data` (appended at a 4-byte boundary)."""
        self.bin.extend(b"\0" * (-len(self.bin) % 4))
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride is not None:
            view["byteStride"] = stride
        self.bin.extend(data)
        return self.add("bufferViews", view)

    def accessor(self, array, dtype="f4", type_=None, normalized=False, **extra) -> int:
        """An accessor holding `array` (rows are elements) tightly packed."""
        array = np.asarray(array, dtype=dtype)
        rows = array.reshape(len(array), -1)
        acc = {"bufferView": self.view(rows.tobytes()), "componentType": COMPONENT[array.dtype],
               "count": len(rows), "type": type_ or TYPE[rows.shape[1]], **extra}
        if normalized:
            acc["normalized"] = True
        if acc["type"] == "VEC3" and array.dtype == np.float32 and "min" not in extra:
            acc["min"], acc["max"] = rows.min(0).tolist(), rows.max(0).tolist()
        return self.add("accessors", acc)

    def mesh(self, positions, indices=None, mode=None, **attributes) -> int:
        """A one-primitive mesh; `attributes` are accessor indices by name."""
        prim = {"attributes": {"POSITION": self.accessor(positions), **attributes}}
        if indices is not None:
            prim["indices"] = self.accessor(np.asarray(indices, np.uint32).reshape(-1, 1),
                                            "u4")
        if mode is not None:
            prim["mode"] = mode
        return self.add("meshes", {"primitives": [prim]})

    def node(self, **fields) -> int:
        """A node (fields as in glTF: mesh, children, translation, ...)."""
        return self.add("nodes", fields)

    def scene(self, *roots: int) -> None:
        """The default scene with these root nodes."""
        self.doc["scenes"] = [{"nodes": list(roots)}]
        self.doc["scene"] = 0

    def _document(self, uri: str | None) -> dict:
        doc = json.loads(json.dumps(self.doc))
        if self.bin:
            buffer = {"byteLength": len(self.bin)}
            if uri is not None:
                buffer["uri"] = uri
            doc["buffers"] = [buffer]
        return doc

    def write_gltf(self, path: Path, external: bool = False) -> Path:
        """Write a .gltf, its buffer in a data: URI or in NAME.bin beside it."""
        path = Path(path)
        if external:
            (path.parent / (path.stem + ".bin")).write_bytes(bytes(self.bin))
            uri = path.stem + ".bin"
        else:
            uri = "data:application/octet-stream;base64," + base64.b64encode(self.bin).decode()
        path.write_text(json.dumps(self._document(uri)))
        return path

    def write_glb(self, path: Path) -> Path:
        """Write a .glb with a JSON chunk and a BIN chunk."""
        text = json.dumps(self._document(None)).encode()
        text += b" " * (-len(text) % 4)
        data = bytes(self.bin) + b"\0" * (-len(self.bin) % 4)
        chunks = struct.pack("<I4s", len(text), b"JSON") + text
        if data:
            chunks += struct.pack("<I4s", len(data), b"BIN\0") + data
        Path(path).write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)
        return Path(path)
