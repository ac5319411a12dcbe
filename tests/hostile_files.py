"""Hostile model files the tests build: archive bombs, a decompression-bomb PNG, an oversize
data: URI, a huge bufferless accessor, and small broken models.

The bombs are real: their compressed streams are valid and expand to the sizes named (gigabytes
of zeros), built in milliseconds by repeating one compressed block (a deflate or bzip2 block
of 16 MiB of zeros, repeated, is the stream of the repeated zeros).
"""

from __future__ import annotations

import bz2
import io
import json
import struct
import zlib
from pathlib import Path

import numpy as np
from gltf_builder import GltfBuilder
from PIL import Image

CHUNK = 1 << 24  # 16 MiB of zeros per repeated block
TRIANGLE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
UV = np.array([[0, 0], [1, 0], [0, 1]], np.float32)


def zeros_deflate(size: int, wbits: int = 15) -> tuple[bytes, int]:
    """A zlib (wbits 15) or raw deflate (wbits -15) stream of `size` zero bytes, and the
    Adler-32 of those bytes (for zlib, already the stream's last four bytes)."""
    blocks, rest = divmod(size, CHUNK)
    zeros = bytes(CHUNK)
    compressor = zlib.compressobj(9, zlib.DEFLATED, wbits)
    parts = []
    if blocks:
        # After a full flush the compressor starts afresh: every further block is the same.
        parts.append(compressor.compress(zeros) + compressor.flush(zlib.Z_FULL_FLUSH))
        if blocks > 1:
            again = compressor.compress(zeros) + compressor.flush(zlib.Z_FULL_FLUSH)
            parts.extend([again] * (blocks - 1))
    tail = compressor.compress(bytes(rest)) + compressor.flush()
    adler = 1
    for _ in range(blocks):
        adler = zlib.adler32(zeros, adler)
    adler = zlib.adler32(bytes(rest), adler)
    if wbits > 0:  # the compressor's own checksum saw only the blocks it compressed
        tail = tail[:-4] + struct.pack(">I", adler)
    return b"".join(parts) + tail, adler


def png_bomb(width: int, height: int) -> bytes:
    """A valid 8-bit greyscale PNG of `width` x `height` black pixels (kilobytes on disk)."""
    stream, _ = zeros_deflate(height * (width + 1))  # each row: filter byte 0, then zeros

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data)))

    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", stream)
            + chunk(b"IEND", b""))


def zip_bomb(path: Path, size: int = 1 << 28, member: str = "model.obj") -> Path:
    """A ZIP archive whose one member, `member`, inflates to `size` zero bytes."""
    stream, _ = zeros_deflate(size, wbits=-15)
    crc = 0
    for _ in range(size // CHUNK):
        crc = zlib.crc32(bytes(CHUNK), crc)
    crc = zlib.crc32(bytes(size % CHUNK), crc)
    name = member.encode()
    # ZIP: local header, data, central directory, end record (sizes under 4 GiB: no ZIP64).
    local = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, crc, len(stream), size,
                        len(name), 0) + name
    central = struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0, crc,
                          len(stream), size, len(name), 0, 0, 0, 0, 0, 0) + name
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 1, 1, len(central),
                      len(local) + len(stream), 0)
    path.write_bytes(local + stream + central + end)
    return path


def bz2_bomb(path: Path, size: int = 4 << 30) -> Path:
    """A bzip2 file of concatenated streams that decompresses to `size` zero bytes."""
    one = bz2.compress(bytes(CHUNK), 9)
    path.write_bytes(one * (size // CHUNK))
    return path


def glb_with_png(path: Path, png: bytes) -> Path:
    """A textured triangle whose base-colour image is `png`, in the GLB's binary chunk."""
    b = GltfBuilder()
    b.add("images", {"bufferView": b.view(png), "mimeType": "image/png"})
    b.add("textures", {"source": 0})
    b.add("materials", {"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    mesh = b.mesh(TRIANGLE, TEXCOORD_0=b.accessor(UV))
    b.doc["meshes"][mesh]["primitives"][0]["material"] = 0
    b.scene(b.node(mesh=mesh))
    return b.write_glb(path)


def _triangle() -> GltfBuilder:
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE)))
    return b


def obj_with_texture(folder: Path, png: bytes, name: str = "model") -> Path:
    """A textured OBJ triangle (NAME.obj, NAME.mtl, NAME.png) whose texture is `png`."""
    (folder / f"{name}.png").write_bytes(png)
    (folder / f"{name}.mtl").write_text(f"newmtl m\nKd 1 1 1\nmap_Kd {name}.png\n")
    path = folder / f"{name}.obj"
    path.write_text(f"mtllib {name}.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                    "usemtl m\nf 1/1 2/2 3/3\n")
    return path


def data_uri_gltf(path: Path, payload_bytes: int) -> Path:
    """A .gltf whose buffer is a base64 data: URI declaring `payload_bytes` decoded bytes."""
    b = _triangle()
    doc = b._document(None)
    text = "A" * (-(-payload_bytes // 3) * 4)  # base64: 4 characters per 3 bytes
    doc["buffers"] = [{"byteLength": len(b.bin),
                       "uri": "data:application/octet-stream;base64," + text}]
    path.write_text(json.dumps(doc))
    return path


def bufferless_accessor_gltf(path: Path, count: int) -> Path:
    """A .gltf whose positions accessor has no buffer view (all zeros) and `count` elements."""
    b = _triangle()
    positions = b.doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    b.doc["accessors"][positions] = {"componentType": 5126, "count": count, "type": "VEC3",
                                     "min": [0, 0, 0], "max": [0, 0, 0]}
    return b.write_gltf(path)


def noise_png(size: int = 16, seed: int = 0) -> bytes:
    """A small valid RGB PNG of random pixels."""
    pixels = np.random.default_rng(seed).integers(0, 256, (size, size, 3), dtype=np.uint8)
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()


def broken_models(folder: Path) -> dict[str, Path]:
    """Model files every loader must refuse, by what is wrong with them, built in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    models: dict[str, Path] = {}
    glb = _triangle().write_glb(folder / "good.glb").read_bytes()
    models["truncated GLB"] = folder / "truncated.glb"
    models["truncated GLB"].write_bytes(glb[: len(glb) // 2])
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE, indices=[0, 1, 4294967295])))
    models["index past the vertices"] = b.write_glb(folder / "index.glb")
    b = GltfBuilder()
    b.scene(b.node(mesh=b.mesh(TRIANGLE), scale=[1e300, 1e300, 1e300]))
    models["overflowing node transform"] = b.write_gltf(folder / "overflow.gltf")
    png = noise_png()
    models["corrupt embedded PNG"] = glb_with_png(folder / "corrupt.glb",
                                                  png[:40] + b"\xff" * 24 + png[64:])
    sub = folder / "obj"
    sub.mkdir(exist_ok=True)
    models["truncated OBJ texture"] = obj_with_texture(sub, png[: len(png) // 2])
    models["decompression-bomb PNG"] = glb_with_png(folder / "bomb.glb", png_bomb(12000, 12000))
    models["bufferless accessor"] = bufferless_accessor_gltf(folder / "accessor.gltf", 10**8)
    models["archive"] = zip_bomb(folder / "model.zip")
    models["NaN positions"] = folder / "nan.obj"
    models["NaN positions"].write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    models["not a model"] = folder / "garbage.glb"
    models["not a model"].write_bytes(bytes(range(256)) * 4)
    models["missing"] = folder / "missing.glb"
    return models

