"""glTF accessors decoded by numpy: every component type and accessor type, normalized
integers, strided buffer views, sparse substitution, and bounds checks on all of it.

An accessor is `count` elements of `type` (SCALAR ... MAT4) made of `componentType` numbers,
read from a buffer view at `byteOffset` with the view's `byteStride` (or tightly packed).
Matrix columns start on 4-byte boundaries, so MAT2 of bytes and MAT3 of bytes or shorts have
padding inside each element. A sparse accessor starts from that data (or zeros without a
buffer view) and replaces the elements its `indices` list with its `values`.
Normalized integers map to [0, 1] (unsigned) or [-1, 1] (signed) as the glTF spec says:
f = c / (2^8 - 1) for unsigned bytes, f = max(c / 127, -1) for signed bytes, and so on.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pygltflib

from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_container import Document, quote

COMPONENT_TYPES: dict[int, np.dtype] = {
    5120: np.dtype("i1"), 5121: np.dtype("u1"), 5122: np.dtype("<i2"), 5123: np.dtype("<u2"),
    5125: np.dtype("<u4"), 5126: np.dtype("<f4"),
}
COMPONENT_NAMES = {5120: "BYTE", 5121: "UNSIGNED_BYTE", 5122: "SHORT", 5123: "UNSIGNED_SHORT",
                   5125: "UNSIGNED_INT", 5126: "FLOAT"}
# Accessor type -> (columns, rows): the element is `columns` column vectors of `rows` numbers.
TYPES = {"SCALAR": (1, 1), "VEC2": (1, 2), "VEC3": (1, 3), "VEC4": (1, 4),
         "MAT2": (2, 2), "MAT3": (3, 3), "MAT4": (4, 4)}
INDEX_TYPES = (5121, 5123, 5125)  # sparse indices and primitive indices
# Divisors of the normalized integer types (the largest value of each).
_NORMALIZE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def element_layout(component_type: int, accessor_type: str) -> tuple[int, int, int]:
    """(element bytes, column stride in bytes, numbers per column) of one element.

    Columns are aligned to 4 bytes (glTF 2.0, "Data Alignment").
    """
    columns, rows = TYPES[accessor_type]
    size = COMPONENT_TYPES[component_type].itemsize
    column = rows * size
    if columns > 1:
        column = (column + 3) // 4 * 4
    return columns * column, column, rows


class Accessors:
    """Decodes a document's accessors on demand and keeps each result (read-only arrays)."""

    def __init__(self, doc: Document):
        self.doc = doc
        self._cache: dict[int, np.ndarray] = {}

    def _accessor(self, index: Any, what: str):
        accessors = self.doc.gltf.accessors
        if not _is_int(index) or not 0 <= index < len(accessors):
            raise self.doc.error(f"{what} refers to accessor {quote(index)}, which does not "
                                 f"exist ({len(accessors)} accessors)")
        return accessors[index]

    def info(self, index: Any, what: str) -> tuple[int, str, bool, int]:
        """(componentType, type, normalized, count) of accessor `index`, each checked."""
        acc = self._accessor(index, what)
        if not _is_int(acc.componentType) or acc.componentType not in COMPONENT_TYPES:
            raise self.doc.error(f"accessor {index} has componentType "
                                 f"{quote(acc.componentType)} (glTF 2.0 allows "
                                 f"{', '.join(map(str, COMPONENT_TYPES))})")
        if not isinstance(acc.type, str) or acc.type not in TYPES:
            raise self.doc.error(f"accessor {index} has type {quote(acc.type)} (glTF allows "
                                 f"{', '.join(TYPES)})")
        count = acc.count
        if not _is_int(count) or count < 1:
            raise self.doc.error(f"accessor {index} has count {quote(count)} (must be an "
                                 "integer of at least 1)")
        if count > limits.MAX_ACCESSOR_ELEMENTS:
            raise self.doc.error(f"accessor {index} has {count} elements, more than kurv reads "
                                 f"(MAX_ACCESSOR_ELEMENTS = {limits.MAX_ACCESSOR_ELEMENTS})")
        size = count * element_layout(acc.componentType, acc.type)[0]
        if size > limits.MAX_ACCESSOR_BYTES:
            raise self.doc.error(f"accessor {index} holds {size} bytes, more than kurv decodes "
                                 f"(MAX_ACCESSOR_BYTES = {limits.MAX_ACCESSOR_BYTES})")
        normalized = acc.normalized
        if normalized not in (None, False, True):
            raise self.doc.error(f"accessor {index}: normalized must be true or false")
        if normalized and acc.componentType not in _NORMALIZE:
            raise self.doc.error(f"accessor {index} is normalized with component type "
                                 f"{COMPONENT_NAMES[acc.componentType]} (only 8- and 16-bit "
                                 "integers can be)")
        return acc.componentType, acc.type, bool(normalized), count

    def raw(self, index: Any, what: str) -> np.ndarray:
        """Accessor `index` as stored: (count, numbers) of its component dtype, MAT types
        column-major flattened (column 0's numbers first), sparse values substituted."""
        if _is_int(index) and index in self._cache:
            return self._cache[index]
        component, kind, _, count = self.info(index, what)
        acc = self.doc.gltf.accessors[index]
        columns, rows = TYPES[kind]
        if acc.bufferView is None:
            # No buffer view: the accessor is all zeros (then a sparse accessor fills it).
            out = np.zeros((count, columns * rows), COMPONENT_TYPES[component])
        else:
            out = self._strided(index, acc.bufferView, acc.byteOffset, component, kind, count)
        if acc.sparse is not None:
            out = self._sparse(index, acc.sparse, out, component, kind, count)
        out.setflags(write=False)
        self._cache[index] = out
        return out

    def _strided(self, index: int, view_index: Any, offset: Any, component: int, kind: str,
                 count: int, tight: bool = False) -> np.ndarray:
        data, stride = self.doc.buffer_view(view_index, f"accessor {index}")
        if offset is None:
            offset = 0
        if not _is_int(offset) or offset < 0:
            raise self.doc.error(f"accessor {index} has byteOffset {quote(offset)}")
        element, column, rows = element_layout(component, kind)
        if tight or stride is None:
            stride = element
        elif stride < element:
            raise self.doc.error(f"accessor {index}: its buffer view's byteStride {stride} is "
                                 f"smaller than one element ({element} bytes)")
        needed = offset + stride * (count - 1) + element
        if needed > len(data):
            raise self.doc.error(f"accessor {index} needs {needed} bytes of its buffer view "
                                 f"{view_index}, which has {len(data)}")
        dtype = COMPONENT_TYPES[component]
        raw = np.frombuffer(data, np.uint8)
        rows_view: np.ndarray = np.lib.stride_tricks.as_strided(
            raw[offset:], shape=(count, element), strides=(stride, 1), writeable=False)
        columns = element // column
        width = rows * dtype.itemsize
        parts = [np.ascontiguousarray(rows_view[:, c * column:c * column + width])
                 for c in range(columns)]
        packed = parts[0] if columns == 1 else np.concatenate(parts, axis=1)
        return packed.view(dtype).reshape(count, columns * rows).copy()

    def _sparse(self, index: int, sparse, base: np.ndarray, component: int, kind: str,
                count: int) -> np.ndarray:
        if not isinstance(sparse, pygltflib.Sparse):
            raise self.doc.error(f"accessor {index}: sparse must be an object")
        n = sparse.count
        if not _is_int(n) or not 1 <= n <= count:
            raise self.doc.error(f"accessor {index}: sparse count {quote(n)} must be 1 to the "
                                 f"accessor's count {count}")
        ind, val = getattr(sparse, "indices", None), getattr(sparse, "values", None)
        if not isinstance(ind, pygltflib.AccessorSparseIndices) or not isinstance(
                val, pygltflib.AccessorSparseValues):
            raise self.doc.error(f"accessor {index}: sparse needs indices and values")
        if not _is_int(ind.componentType) or ind.componentType not in INDEX_TYPES:
            raise self.doc.error(f"accessor {index}: sparse indices have component type "
                                 f"{quote(ind.componentType)} (must be an unsigned integer "
                                 "type)")
        where = self._strided(index, ind.bufferView, ind.byteOffset, ind.componentType,
                              "SCALAR", n, tight=True)[:, 0].astype(np.int64)
        if where.max() >= count:
            raise self.doc.error(f"accessor {index}: sparse index {int(where.max())} is past "
                                 f"its {count} elements")
        if n > 1 and np.any(np.diff(where) <= 0):
            raise self.doc.error(f"accessor {index}: sparse indices must strictly increase")
        values = self._strided(index, val.bufferView, val.byteOffset, component, kind, n,
                               tight=True)
        out = base.copy()
        out[where] = values
        return out

    def floats(self, index: Any, what: str, types: tuple[str, ...] = ()) -> np.ndarray:
        """Accessor `index` as float64 (normalized integers mapped to [0, 1] or [-1, 1],
        other integers as their values), with its type checked against `types`."""
        component, kind, normalized, _ = self.info(index, what)
        if types and kind not in types:
            raise self.doc.error(f"{what} (accessor {index}) has type {kind}, expected "
                                 f"{' or '.join(types)}")
        data = self.raw(index, what).astype(np.float64)
        if normalized:
            data = np.maximum(data / _NORMALIZE[component], -1.0)
        return data

    def integers(self, index: Any, what: str, types: tuple[str, ...] = ("SCALAR",)) -> np.ndarray:
        """Accessor `index` as int64, which must have an unsigned integer, unnormalized type."""
        component, kind, normalized, _ = self.info(index, what)
        if component not in INDEX_TYPES or normalized:
            raise self.doc.error(f"{what} (accessor {index}) must hold unsigned integers, not "
                                 f"{'normalized ' if normalized else ''}"
                                 f"{COMPONENT_NAMES[component]}")
        if kind not in types:
            raise self.doc.error(f"{what} (accessor {index}) has type {kind}, expected "
                                 f"{' or '.join(types)}")
        return self.raw(index, what).astype(np.int64)
