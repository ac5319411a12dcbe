"""The limits kurv's model loaders set on a file, so that a hostile or broken one is refused
quickly: the glTF reader's, and the image limits that the OBJ and PLY path (trimesh) shares.

Every limit is checked before the work it bounds (a count read from the JSON, an image's size
read from its header, a data: URI's length before decoding it), and each one has its own
one-line `SceneError`. They are far above what real models need: Sponza has 262,267 triangles
and 381 nodes, the Khronos samples have at most a few hundred nodes and 4096x4096 images; the
geometry limits are sized to what a 24 GiB machine loads, renders and traces (docs/performance.md,
"Scale": the 30-million-triangle sphere, Lucy's 28 million fit).
"""

from __future__ import annotations

import re

from PIL import Image

# The JSON text (a .gltf file, or a .glb's JSON chunk), bytes. Embedded data: URIs count.
MAX_JSON_BYTES = 256 * 1024 * 1024
# Nesting of JSON arrays and objects. glTF itself nests about 8 deep (a material's texture's
# KHR_texture_transform offset); `extras` may nest more. Python's JSON parser recurses.
MAX_JSON_DEPTH = 64
# JSON objects in the whole text (counted before parsing: Python's parser takes about 4 s for a
# million). A node, an accessor or a primitive is one to three objects.
MAX_JSON_OBJECTS = 500_000
# A buffer read from a file next to the model, or the .glb's BIN chunk, bytes.
MAX_BUFFER_BYTES = 2 * 1024 * 1024 * 1024
# A data: URI's decoded payload, bytes (a buffer or an image embedded in the JSON).
MAX_DATA_URI_BYTES = 64 * 1024 * 1024
# A URI naming a file, characters (Linux's PATH_MAX is 4096 bytes); checked before it is
# resolved, for glTF buffers and images and for the files an OBJ or PLY refers to.
MAX_URI_CHARS = 4096
# Nodes in the file.
MAX_NODES = 100_000
# Depth of the node hierarchy (a root is at depth 1).
MAX_NODE_DEPTH = 256
# Primitives drawn: every mesh primitive once per node that uses its mesh. A primitive drawn
# by several nodes of a static model is read once and drawn instanced; each other one costs
# the reader 0.1 to 1 ms on 2 busy cores.
MAX_PRIMITIVES = 20_000
# Elements of one accessor (its `count`: vertices, indices, keyframes, ...): the indices of
# a 44-million-triangle mesh.
MAX_ACCESSOR_ELEMENTS = 1 << 27
# One accessor's data as stored, bytes (count x element size): what decoding it allocates,
# also for an accessor without a buffer view (all zeros), whose size the file does not pay.
MAX_ACCESSOR_BYTES = 1 << 30
# Triangles drawn over the whole scene, instances counted (150 times Sponza's). The loader
# peaks at about 140 bytes a triangle of a closed mesh, 4 to 5 GB here.
MAX_TRIANGLES = 32_000_000
# Vertices over the whole scene, instances counted (a closed mesh has half as many vertices
# as triangles; an unindexed one three times as many).
MAX_VERTICES = 32_000_000
# Morph targets of one primitive.
MAX_MORPH_TARGETS = 256
# Joints of one skin (skinning runs on the CPU; 256 mat4 would also fit the 16 KiB uniform
# block every OpenGL 3.3 implementation guarantees, should it move to the vertex shader).
MAX_JOINTS = 256
# Width or height of one image, pixels (GL's texture size limit on most drivers).
MAX_IMAGE_SIDE = 16384
# One image decoded to RGBA8, bytes (a 16384 x 4096 or 8192 x 8192 texture).
MAX_IMAGE_BYTES = 256 * 1024 * 1024
# All images decoded, bytes.
MAX_TOTAL_IMAGE_BYTES = 1024 * 1024 * 1024
# Pixels of one image: Pillow's decompression-bomb limit, set process-wide below, so that an
# image any library opens (trimesh's OBJ and PLY textures too) stops there, far below what the
# GL texture size allows (16384 x 16384 = 268,435,456 on llvmpipe). It is MAX_IMAGE_BYTES as
# RGBA8. Pillow warns above it and refuses above twice it; kurv refuses above it.
MAX_IMAGE_PIXELS = MAX_IMAGE_BYTES // 4

Image.MAX_IMAGE_PIXELS = MAX_IMAGE_PIXELS


def image_size_problem(width: int, height: int, decoded_before: int = 0) -> str | None:
    """What stops a `width` x `height` image from being decoded after `decoded_before` bytes
    of other images (a phrase: "is 20000x20000 pixels, ..."), or None when it may be."""
    if max(width, height) > MAX_IMAGE_SIDE or min(width, height) < 1:
        return (f"is {width}x{height} pixels; kurv reads images up to {MAX_IMAGE_SIDE} on a "
                "side (MAX_IMAGE_SIDE)")
    size = width * height * 4
    if size > MAX_IMAGE_BYTES:
        return (f"is {width}x{height} pixels, {size} bytes decoded, more than "
                f"MAX_IMAGE_BYTES = {MAX_IMAGE_BYTES}")
    if decoded_before + size > MAX_TOTAL_IMAGE_BYTES:
        return f"brings the decoded images past MAX_TOTAL_IMAGE_BYTES = {MAX_TOTAL_IMAGE_BYTES}"
    return None


def decompression_bomb_problem(err: Exception) -> str:
    """The phrase for an image Pillow refused to open as a decompression bomb (`err`)."""
    pixels = re.search(r"\((\d+) pixels\)", str(err))
    count = f"{pixels.group(1)} pixels" if pixels else "too many pixels"
    return (f"has {count}, more than kurv decodes (MAX_IMAGE_PIXELS = {MAX_IMAGE_PIXELS}, "
            "Pillow's decompression-bomb limit)")
