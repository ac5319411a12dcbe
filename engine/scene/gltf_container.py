"""Reading a glTF 2.0 file's container: the .glb chunks or the .gltf text, the JSON (parsed by
pygltflib), its buffers and images' bytes, and which extensions it needs.

What comes out is a `Document`: pygltflib's typed view of the JSON plus the raw bytes behind it,
read only from inside the model's folder (a URI with a scheme, an absolute path or a path
leading out of the folder is refused) or from data: URIs of bounded size. Every problem is one
`SceneError` line naming the file; text from the file is quoted (`quote`) so that it cannot
forge lines or reach the terminal as control sequences. Limits: engine/scene/gltf_limits.py.
No GL, no effects: the module only reads.
"""

from __future__ import annotations

import base64
import binascii
import dataclasses
import json
import os
import re
import struct
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import unquote, unquote_to_bytes, urlparse

import numpy as np
import pygltflib

from kurv.engine import errors
from kurv.engine.errors import SceneError
from kurv.engine.scene import gltf_limits as limits

# Extensions the reader implements: a file that requires one of these is read.
# KHR_mesh_quantization only widens the component types attributes may use, which the accessor
# decoder (engine/scene/gltf_accessors.py) reads anyway.
IMPLEMENTED_EXTENSIONS = frozenset({"KHR_mesh_quantization", "KHR_texture_transform",
                                    "KHR_materials_emissive_strength",
                                    # read as its diffuse colour (kurv draws no specular)
                                    "KHR_materials_pbrSpecularGlossiness"})
# Extensions that change what the file's data means for kurv's pictures if ignored are listed
# with the reason the refusal gives; any other required extension is refused plainly.
REFUSAL_HINTS = {
    "KHR_draco_mesh_compression": "re-export it without mesh compression",
    "EXT_meshopt_compression": "re-export it without mesh compression",
    "KHR_meshopt_compression": "re-export it without mesh compression",
}
GLB_MAGIC = b"glTF"
GLB_JSON = 0x4E4F534A  # "JSON", little-endian
GLB_BIN = 0x004E4942  # "BIN\0"
# Top-level properties that are arrays of objects.
_ARRAYS = ("accessors", "animations", "bufferViews", "buffers", "cameras", "images",
           "materials", "meshes", "nodes", "samplers", "scenes", "skins", "textures")
_IDENTIFIER = re.compile(r"[A-Za-z0-9_.\-]{1,80}")


def quote(text: Any, limit: int = 80) -> str:
    """`text` from a file, safe to print in a one-line message: kurv's one `quote`
    (engine/errors.py: in single quotes, control characters escaped, cut to `limit` characters
    with its full length said); numbers stay bare."""
    if isinstance(text, int | float) and not isinstance(text, bool):
        return repr(text)
    return errors.quote(text, limit)


def name(text: Any) -> str:
    """An identifier from a file (an extension's name, say): bare when it is plain, else
    quoted."""
    return text if isinstance(text, str) and _IDENTIFIER.fullmatch(text) else quote(text)


@dataclass
class Document:
    """A glTF file's JSON and the bytes it refers to.

    Buffers and images are read on first use and kept. `warnings` collects one line per
    distinct warning (ignored extensions, skipped primitives, ...), for the caller to show.
    """

    path: Path
    gltf: pygltflib.GLTF2
    raw: dict
    bin_chunk: bytes | memoryview | None = None
    warnings: list[str] = field(default_factory=list)
    _buffers: dict[int, bytes | memoryview] = field(default_factory=dict)

    @property
    def root(self) -> Path:
        """The model's folder: the only place external files are read from."""
        return self.path.resolve().parent

    def error(self, message: str) -> SceneError:
        """A SceneError naming this file."""
        return SceneError(message, self.path)

    def warn(self, message: str) -> None:
        """Record a warning (once, however often it is raised)."""
        if message not in self.warnings:
            self.warnings.append(message)

    def buffer(self, index: int) -> bytes | memoryview:
        """The bytes of buffer `index`, at least its byteLength long (checked)."""
        buffers = self.gltf.buffers
        if isinstance(index, int) and not isinstance(index, bool) and index in self._buffers:
            return self._buffers[index]
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(buffers):
            raise self.error(f"buffer {quote(index)} does not exist ({len(buffers)} buffers)")
        buf = buffers[index]
        length = buf.byteLength
        if not isinstance(length, int) or isinstance(length, bool) or length < 0:
            raise self.error(f"buffer {index} has no valid byteLength")
        if length > limits.MAX_BUFFER_BYTES:
            raise self.error(f"buffer {index} is {length} bytes, more than kurv reads "
                             f"(MAX_BUFFER_BYTES = {limits.MAX_BUFFER_BYTES})")
        if buf.uri is None:
            if index != 0 or self.bin_chunk is None:
                raise self.error(f"buffer {index} has no uri and the file has no binary chunk "
                                 "for it")
            data = self.bin_chunk
        else:
            data = self.read_uri(buf.uri, f"buffer {index}", limits.MAX_BUFFER_BYTES)
        if len(data) < length:
            raise self.error(f"buffer {index} has {len(data)} bytes, fewer than its byteLength "
                             f"{length}")
        self._buffers[index] = data
        return data

    def release_buffers(self) -> None:
        """Forget the buffers' bytes (the .glb's BIN chunk included) once everything they hold
        is decoded: a scene keeps its document (cameras, names), not a second copy of its
        geometry. A later `buffer` call reads an external buffer again; the BIN chunk is gone."""
        self._buffers.clear()
        self.bin_chunk = None

    def read_uri(self, uri: Any, what: str, max_bytes: int) -> bytes:
        """The bytes a URI refers to: a data: URI, or a file inside the model's folder."""
        if not isinstance(uri, str):
            raise self.error(f"{what} has a uri that is not a string")
        if uri.startswith("data:"):
            return _decode_data_uri(self, uri, what)
        path = resolve_uri(self.root, uri, self.path)
        if not path.is_file():
            raise self.error(f"{quote(uri)} ({what}) does not exist next to the model")
        size = path.stat().st_size
        if size > max_bytes:
            raise self.error(f"{quote(uri)} ({what}) is {size} bytes, more than kurv reads "
                             f"({max_bytes})")
        try:
            return path.read_bytes()
        except OSError as err:
            raise self.error(f"cannot read {quote(uri)} ({what}): {err.strerror}") from None

    def buffer_view(self, index: Any, what: str) -> tuple[memoryview, int | None]:
        """(bytes, byteStride) of buffer view `index`, its range checked against its buffer."""
        views = self.gltf.bufferViews
        if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(views):
            raise self.error(f"{what} refers to buffer view {quote(index)}, which does not "
                             f"exist ({len(views)} buffer views)")
        view = views[index]
        offset, length, stride = view.byteOffset or 0, view.byteLength, view.byteStride
        for key, value in (("byteOffset", offset), ("byteLength", length)):
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise self.error(f"buffer view {index} has an invalid {key} {quote(value)}")
        if stride is not None and (not isinstance(stride, int) or isinstance(stride, bool)
                                   or not 4 <= stride <= 252 or stride % 4):
            raise self.error(f"buffer view {index} has byteStride {quote(stride)} (glTF allows "
                             "multiples of 4 from 4 to 252)")
        data = self.buffer(view.buffer)
        if offset + length > len(data):
            raise self.error(f"buffer view {index} (bytes {offset} to {offset + length}) runs "
                             f"past the end of buffer {view.buffer} ({len(data)} bytes)")
        return memoryview(data)[offset:offset + length], stride


def resolve_uri(root: Path, uri: str, source: Path) -> Path:
    """The file a relative URI names inside `root`, or a SceneError naming `source`.

    A URI longer than MAX_URI_CHARS is refused before it is parsed: no file path is that
    long, and resolving one costs time in proportion to its components (21 MB of ``../``
    took minutes).
    """
    if len(uri) > limits.MAX_URI_CHARS:
        raise SceneError(f"refusing reference {quote(uri)}: longer than any file path "
                         f"(MAX_URI_CHARS = {limits.MAX_URI_CHARS})", source)
    stripped = uri.strip()
    parsed = urlparse(stripped)
    if parsed.scheme or parsed.netloc or stripped.startswith("//"):
        raise SceneError(f"refusing external reference {quote(uri)} (not a relative file)",
                         source)
    relative = unquote(parsed.path)
    if os.path.isabs(relative) or "\0" in relative:
        raise SceneError(f"refusing absolute path {quote(uri)} (only paths relative to the "
                         "model's folder are read)", source)
    path = (root / relative).resolve()
    if not path.is_relative_to(root):
        raise SceneError(f"refusing reference {quote(uri)}, which leads outside {root}", source)
    return path


def _decode_data_uri(doc: Document, uri: str, what: str) -> bytes:
    head, comma, payload = uri.partition(",")
    if not comma:
        raise doc.error(f"{what} has a malformed data: URI (no comma)")
    # base64 gives 3 bytes per 4 characters: check the size before decoding anything.
    is_base64 = head.endswith(";base64")
    decoded_size = len(payload) * 3 // 4 if is_base64 else len(payload)
    if decoded_size > limits.MAX_DATA_URI_BYTES:
        raise doc.error(f"{what} has a data: URI of about {decoded_size} bytes, more than kurv "
                        f"decodes (MAX_DATA_URI_BYTES = {limits.MAX_DATA_URI_BYTES})")
    try:
        if is_base64:
            return base64.b64decode(payload, validate=True)
        return unquote_to_bytes(payload)
    except (binascii.Error, ValueError):
        raise doc.error(f"{what} has a data: URI whose base64 payload is corrupt") from None


def read_document(path: Path) -> Document:
    """Read a .gltf or .glb file: container, JSON, version, extensions (see the module doc)."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if path.suffix.lower() != ".glb" and size > limits.MAX_JSON_BYTES:
            raise SceneError(f"the glTF JSON is {size} bytes, more than kurv reads "
                             f"(MAX_JSON_BYTES = {limits.MAX_JSON_BYTES})", path)
        data = path.read_bytes()
    except OSError as err:
        raise SceneError(f"cannot read the file ({err.strerror})", path) from None
    bin_chunk = None
    if path.suffix.lower() == ".glb" or data[:4] == GLB_MAGIC:
        text, bin_chunk = _glb_chunks(data, path)
    else:
        text = data
    _refuse_large_data_uris(text, path)
    raw = _parse_json(text, path)
    gltf = _build(pygltflib.GLTF2, raw, "", path)
    doc = Document(path=path, gltf=gltf, raw=raw, bin_chunk=bin_chunk)
    _check_extensions(doc)
    # Every URI is checked now, used or not: a file that points outside its folder is refused
    # whole, even where kurv would never read that file.
    for kind, items in (("buffer", gltf.buffers), ("image", gltf.images)):
        for index, item in enumerate(items):
            uri = item.uri
            if uri is not None and not isinstance(uri, str):
                raise doc.error(f"{kind} {index} has a uri that is not a string")
            if isinstance(uri, str) and not uri.startswith("data:"):
                resolve_uri(doc.root, uri, path)
    return doc


def _field_kinds(cls: type) -> dict[str, tuple[str, Any]]:
    """pygltflib class -> {field: (kind, class)}: kind is "object" (a nested pygltflib object),
    "list" (an array of them), "attributes" (pygltflib.Attributes), "dicts" (an array of
    attribute objects, kept as dicts) or "plain" (a number, string or array of them)."""
    kinds = _FIELD_KINDS.get(cls)
    if kinds is None:
        kinds = {}
        for key, hint in typing.get_type_hints(cls).items():
            args = [a for a in typing.get_args(hint) if a is not type(None)]
            if typing.get_origin(hint) is typing.Union and len(args) == 1:
                hint = args[0]
            inner = typing.get_args(hint)[0] if typing.get_origin(hint) is list else None
            if hint is pygltflib.Attributes:
                kinds[key] = ("attributes", None)
            elif inner is pygltflib.Attributes:
                kinds[key] = ("dicts", None)
            elif dataclasses.is_dataclass(hint):
                kinds[key] = ("object", hint)
            elif inner is not None and dataclasses.is_dataclass(inner):
                kinds[key] = ("list", inner)
            else:
                kinds[key] = ("plain", None)
        _FIELD_KINDS[cls] = kinds
    return kinds


_FIELD_KINDS: dict[type, dict[str, tuple[str, Any]]] = {}


def _build(cls: type, data: Any, where: str, path: Path) -> Any:
    """pygltflib's dataclass `cls` from a JSON object, fields of the wrong shape refused.

    pygltflib's own decoder (dataclasses-json) takes about 0.4 ms per object (43 s for
    100,000 nodes) and coerces some wrong types while passing others through; this builds the
    same objects directly. Values are not coerced: the reader checks each where it is used.
    Keys pygltflib does not model are dropped here (the raw dict keeps them).
    """
    if not isinstance(data, dict):
        raise SceneError(f"{where} must be a JSON object", path)
    kinds = _field_kinds(cls)
    values = {}
    for key, value in data.items():
        kind, sub = kinds.get(key, (None, None))
        if kind is None or value is None:
            continue
        key_where = f"{where}.{key}" if where else key
        if kind == "object":
            assert sub is not None
            value = _build(sub, value, key_where, path)
        elif kind in ("list", "dicts"):
            if not isinstance(value, list):
                raise SceneError(f"{key_where} must be a JSON array", path)
            if kind == "list":
                assert sub is not None
                value = [_build(sub, v, f"{key_where}[{i}]", path) for i, v in enumerate(value)]
            elif not all(isinstance(v, dict) for v in value):
                raise SceneError(f"{key_where} must be an array of objects", path)
        elif kind == "attributes":
            if not isinstance(value, dict):
                raise SceneError(f"{key_where} must be a JSON object", path)
            attributes = pygltflib.Attributes()
            vars(attributes).update(value)
            value = attributes
        values[key] = value
    return cls(**values)


def _glb_chunks(data: bytes, path: Path) -> tuple[bytes, memoryview | None]:
    """The JSON chunk and the BIN chunk (or None) of a .glb, every header checked. The BIN
    chunk is a view of `data`, not a copy (it may be most of a file of hundreds of MB)."""
    if len(data) < 20 or data[:4] != GLB_MAGIC:
        raise SceneError("not a binary glTF file (no 'glTF' header)", path)
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2:
        raise SceneError(f"glTF version {version} is not supported (only 2.0)", path)
    if length > len(data):
        raise SceneError(f"truncated: the header says {length} bytes, the file has {len(data)}",
                         path)
    if length < len(data):
        raise SceneError(f"corrupt binary glTF: the header says {length} bytes, the file has "
                         f"{len(data)}", path)
    chunks: list[tuple[int, memoryview]] = []
    view = memoryview(data)
    offset = 12
    while offset < length:
        if offset + 8 > length:
            raise SceneError(f"corrupt binary glTF: a chunk header at byte {offset} is cut off",
                             path)
        chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
        start = offset + 8
        if start + chunk_length > length:
            raise SceneError(f"corrupt binary glTF: chunk {len(chunks)} ({chunk_length} bytes "
                             f"at byte {start}) runs past the end of the file", path)
        chunks.append((chunk_type, view[start:start + chunk_length]))
        offset = start + chunk_length
    if not chunks or chunks[0][0] != GLB_JSON:
        raise SceneError("corrupt binary glTF: the first chunk is not a complete JSON chunk",
                         path)
    if len(chunks[0][1]) > limits.MAX_JSON_BYTES:
        raise SceneError(f"the glTF JSON is {len(chunks[0][1])} bytes, more than kurv reads "
                         f"(MAX_JSON_BYTES = {limits.MAX_JSON_BYTES})", path)
    bins = [c for t, c in chunks[1:] if t == GLB_BIN]
    if len(bins) > 1:
        raise SceneError("corrupt binary glTF: more than one BIN chunk", path)
    if any(t == GLB_JSON for t, _ in chunks[1:]):
        raise SceneError("corrupt binary glTF: more than one JSON chunk", path)
    if chunks[1:] and chunks[1][0] != GLB_BIN and bins:
        raise SceneError("corrupt binary glTF: the BIN chunk is not the second chunk", path)
    return bytes(chunks[0][1]), (bins[0] if bins else None)


def _refuse_large_data_uris(text: bytes, path: Path, most: int = 1000) -> None:
    """Refuse a data: URI larger than MAX_DATA_URI_BYTES before the JSON is measured or
    parsed, both of which take seconds on the 100 MB of text such a URI is.

    Each JSON string starting with ``data:`` is measured as written, between its quotes, by
    byte search (a URI holding an escape is left to the exact check after parsing, as are the
    URIs after the first `most`). Text too short to hold such a URI is not searched.
    """
    if len(text) <= limits.MAX_DATA_URI_BYTES:
        return
    data = bytes(text) if not isinstance(text, bytes) else text
    start = data.find(b'"data:')
    for _ in range(most):
        if start < 0:
            return
        end = data.find(b'"', start + 1)
        end = len(data) if end < 0 else end
        comma = data.find(b",", start, end)
        if comma >= 0 and data.find(b"\\", start, end) < 0:
            payload = end - comma - 1
            size = payload * 3 // 4 if data[comma - 7:comma] == b";base64" else payload
            if size > limits.MAX_DATA_URI_BYTES:
                raise SceneError(f"a data: URI of about {size} bytes, more than kurv decodes "
                                 f"(MAX_DATA_URI_BYTES = {limits.MAX_DATA_URI_BYTES})", path)
        start = data.find(b'"data:', end + 1)


def json_shape(text: bytes) -> tuple[int, int]:
    """(deepest nesting of arrays and objects, number of objects) of a JSON text, without
    parsing it.

    Escaped backslashes and then escaped quotes are removed (so every quote left delimits a
    string); a bracket counts only outside strings. Done in numpy over blocks, so a large file
    costs a few passes over its bytes, far less than Python's parser takes to build its objects.
    """
    text = bytes(text).replace(b"\\\\", b"").replace(b'\\"', b"")
    depth, deepest, inside, objects = 0, 0, 0, 0
    block = 1 << 22
    for start in range(0, len(text), block):
        chunk = np.frombuffer(text, np.uint8, count=min(block, len(text) - start), offset=start)
        quotes = np.cumsum(chunk == 34, dtype=np.int32)
        outside = ((quotes + inside) & 1) == 0
        opens = chunk == 123
        objects += int(np.count_nonzero(opens & outside))
        step = (opens | (chunk == 91)).astype(np.int32)
        step -= ((chunk == 93) | (chunk == 125))
        step *= outside
        levels = np.cumsum(step, dtype=np.int64) + depth
        if len(levels):
            deepest = max(deepest, int(levels.max()))
            depth = int(levels[-1])
            inside = (inside + int(quotes[-1])) & 1
    return deepest, objects


def json_depth(text: bytes) -> int:
    """The deepest nesting of arrays and objects in a JSON text (see `json_shape`)."""
    return json_shape(text)[0]


def _parse_json(text: bytes, path: Path) -> dict:
    depth, objects = json_shape(text)
    if depth > limits.MAX_JSON_DEPTH:
        raise SceneError(f"the glTF JSON nests {depth} levels deep, more than kurv reads "
                         f"(MAX_JSON_DEPTH = {limits.MAX_JSON_DEPTH})", path)
    if objects > limits.MAX_JSON_OBJECTS:
        raise SceneError(f"the glTF JSON has {objects} objects, more than kurv reads "
                         f"(MAX_JSON_OBJECTS = {limits.MAX_JSON_OBJECTS})", path)

    def refuse_constant(token):
        raise ValueError(f"{token} is not valid JSON")

    try:
        document = json.loads(bytes(text).decode("utf-8-sig"), parse_constant=refuse_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise SceneError(f"not valid glTF JSON ({quote(reason, 120)[1:-1]})", path) from None
    if not isinstance(document, dict) or not isinstance(document.get("asset"), dict):
        raise SceneError("not a glTF document (no 'asset' object)", path)
    version = document["asset"].get("version", "")
    if not isinstance(version, str) or not version.startswith("2."):
        raise SceneError(f"glTF version {quote(version)} is not supported (only 2.0)", path)
    minimum = document["asset"].get("minVersion")
    if minimum is not None and minimum != "2.0":  # the version a reader must at least know
        raise SceneError(f"the file needs a glTF {quote(minimum)} reader (asset.minVersion); "
                         "kurv reads glTF 2.0", path)
    for key in _ARRAYS:
        value = document.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise SceneError(f"'{key}' must be an array of objects", path)
    nodes = len(document.get("nodes", []))
    if nodes > limits.MAX_NODES:
        raise SceneError(f"the file has {nodes} nodes, more than kurv reads "
                         f"(MAX_NODES = {limits.MAX_NODES})", path)
    for key in ("extensionsUsed", "extensionsRequired"):
        value = document.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise SceneError(f"'{key}' must be an array of strings", path)
    for key in ("extensions", "extras"):
        if key in document and not isinstance(document[key], dict | list | str | int | float):
            raise SceneError(f"'{key}' has the wrong type", path)
    return document


def _check_extensions(doc: Document) -> None:
    """Refuse a required extension kurv lacks; warn once for each used one it ignores."""
    for ext in doc.raw.get("extensionsRequired", []):
        if ext not in IMPLEMENTED_EXTENSIONS:
            hint = REFUSAL_HINTS.get(ext, "kurv cannot draw it correctly without it")
            raise doc.error(f"the file requires the glTF extension {name(ext)}, which kurv does "
                            f"not implement ({hint})")
    for ext in doc.raw.get("extensionsUsed", []):
        if ext not in IMPLEMENTED_EXTENSIONS:
            doc.warn(f"ignoring the glTF extension {name(ext)} (not implemented)")
