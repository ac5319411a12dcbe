"""glTF images decoded by Pillow, with their size checked from the header before decoding.

An image comes from a URI (a file inside the model's folder, or a data: URI) or from a buffer
view with a mimeType. Only PNG and JPEG are decoded (glTF 2.0's two image formats; WebP with
EXT_texture_webp is not implemented). Pillow reads the width and height from the header
without decoding; an image wider or taller than MAX_IMAGE_SIDE, larger than MAX_IMAGE_BYTES
as RGBA8 or past MAX_TOTAL_IMAGE_BYTES with the images before it is refused before any pixel
is decoded (`gltf_limits.image_size_problem`, which the OBJ and PLY path shares, with
`header_size` below; Pillow's own decompression-bomb limit is set to MAX_IMAGE_PIXELS). Corrupt
or truncated image data is one SceneError, whatever Pillow raised.
"""

from __future__ import annotations

import io
import warnings

from PIL import Image

from kurv.engine.errors import SceneError
from kurv.engine.scene import gltf_limits as limits
from kurv.engine.scene.gltf_container import Document, quote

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
        except Image.DecompressionBombError as err:
            raise doc.error(f"{what} {limits.decompression_bomb_problem(err)}") from None
        except Exception as err:  # noqa: BLE001 - Pillow raises many types for corrupt data
            raise doc.error(f"{what} cannot be decoded ({type(err).__name__}: "
                            f"{quote(str(err) or 'corrupt data')[1:-1]})") from None
        self.decoded_bytes += width * height * 4
        self._cache[index] = rgba
        return rgba

    def _check_size(self, width: int, height: int, what: str) -> None:
        problem = limits.image_size_problem(width, height, self.decoded_bytes)
        if problem:
            raise self.doc.error(f"{what} {problem}")


def header_size(data: bytes) -> tuple[int, int] | None:
    """The (width, height) an encoded image declares in its header, read without decoding
    it; None when Pillow does not recognise `data` as an image.

    Raises:
        ValueError: the phrase for an image past Pillow's decompression-bomb limit.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the bomb warning: image_size_problem decides
            with Image.open(io.BytesIO(data)) as image:
                return image.size
    except Image.DecompressionBombError as err:
        raise ValueError(limits.decompression_bomb_problem(err)) from None
    except Exception:  # noqa: BLE001 - not an image Pillow knows (a material library, say)
        return None
