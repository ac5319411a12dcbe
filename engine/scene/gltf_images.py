"""glTF images decoded by Pillow, with their size checked from the header before decoding.

An image comes from a URI (a file inside the model's folder, or a data: URI) or from a buffer
view with a mimeType. Only PNG and JPEG are decoded (glTF 2.0's two image formats; WebP with
EXT_texture_webp is not implemented). Pillow reads the width and height from the header
without decoding; an image wider or taller than MAX_IMAGE_SIDE, larger than MAX_IMAGE_BYTES
as RGBA8 or past MAX_TOTAL_IMAGE_BYTES with the images before it is refused before any pixel
is decoded (this is kurv's own decompression-bomb limit, well below Pillow's default). Corrupt
or truncated image data is one SceneError, whatever Pillow raised.
"""

from __future__ import annotations

import io
import warnings

from PIL import Image

from kurv.engine.errors import SceneError
from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_document import Document, quote

FORMATS = ("PNG", "JPEG")


def image_bytes(doc: Document, index: int) -> bytes:
    """The encoded bytes of image `index`."""
    images = doc.gltf.images
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(images):
        raise doc.error(f"image {quote(index)} does not exist ({len(images)} images)")
    image = images[index]
    if image.uri is not None:
        return doc.read_uri(image.uri, f"image {index}", limits.MAX_BUFFER_BYTES)
    if image.bufferView is None:
        raise doc.error(f"image {index} has neither a uri nor a bufferView")
    data, _ = doc.buffer_view(image.bufferView, f"image {index}")
    return bytes(data)


class ImageDecoder:
    """Decodes a document's images once each, keeping count of the decoded bytes."""

    def __init__(self, doc: Document):
        self.doc = doc
        self.decoded_bytes = 0
        self._cache: dict[int, Image.Image] = {}

    def rgba(self, index: int) -> Image.Image:
        """Image `index` decoded to RGBA8, its first row the image's top."""
        if index in self._cache:
            return self._cache[index]
        doc = self.doc
        data = image_bytes(doc, index)
        what = f"image {index}"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Pillow warns on oddities it decodes anyway
                image = Image.open(io.BytesIO(data), formats=FORMATS)
                width, height = image.size
                self._check_size(width, height, what)
                image.load()
                rgba = image.convert("RGBA")
        except SceneError:
            raise
        except Image.UnidentifiedImageError:
            raise doc.error(f"{what} is not a PNG or JPEG image") from None
        except Image.DecompressionBombError:
            raise doc.error(f"{what} is too large to decode (Pillow's decompression-bomb "
                            "limit)") from None
        except Exception as err:  # noqa: BLE001 - Pillow raises many types for corrupt data
            raise doc.error(f"{what} cannot be decoded ({type(err).__name__}: "
                            f"{quote(str(err) or 'corrupt data')[1:-1]})") from None
        self.decoded_bytes += width * height * 4
        self._cache[index] = rgba
        return rgba

    def _check_size(self, width: int, height: int, what: str) -> None:
        if max(width, height) > limits.MAX_IMAGE_SIDE or min(width, height) < 1:
            raise self.doc.error(f"{what} is {width}x{height} pixels; kurv reads images up to "
                                 f"{limits.MAX_IMAGE_SIDE} on a side (MAX_IMAGE_SIDE)")
        size = width * height * 4
        if size > limits.MAX_IMAGE_BYTES:
            raise self.doc.error(f"{what} is {width}x{height} pixels, {size} bytes decoded, "
                                 f"more than MAX_IMAGE_BYTES = {limits.MAX_IMAGE_BYTES}")
        if self.decoded_bytes + size > limits.MAX_TOTAL_IMAGE_BYTES:
            raise self.doc.error(f"{what} brings the decoded images past "
                                 f"MAX_TOTAL_IMAGE_BYTES = {limits.MAX_TOTAL_IMAGE_BYTES}")
