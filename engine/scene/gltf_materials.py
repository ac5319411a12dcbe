"""glTF materials, textures and samplers, as far as an AO renderer uses them.

A material gives the base colour (factor times texture times COLOR_0), the alpha mode (OPAQUE,
MASK with its cutoff, BLEND), doubleSided, the normal, emissive and occlusion textures. A
texture reference names a texture (an image and a sampler), the TEXCOORD_n set it reads and,
with KHR_texture_transform, an offset, rotation and scale applied to that set:
uv' = T(offset) * R(rotation) * S(scale) * uv, with R turning (u, v) by -rotation as the
extension's matrix [[cos, sin], [-sin, cos]] says.
Samplers give GL's filter and wrap enums (REPEAT 10497, CLAMP_TO_EDGE 33071,
MIRRORED_REPEAT 33648); a texture without a sampler repeats and filters linearly with mipmaps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from kurv.engine.scene.gltf_container import Document, quote

REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT = 10497, 33071, 33648
WRAPS = (REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT)
NEAREST, LINEAR = 9728, 9729
MIN_FILTERS = (9728, 9729, 9984, 9985, 9986, 9987)  # NEAREST, LINEAR, the four MIPMAP ones
ALPHA_MODES = ("OPAQUE", "MASK", "BLEND")


@dataclass(frozen=True)
class Sampler:
    """GL filter and wrap enums of a texture (glTF's defaults when the file has none)."""

    mag_filter: int = LINEAR
    min_filter: int = 9987  # LINEAR_MIPMAP_LINEAR
    wrap_s: int = REPEAT
    wrap_t: int = REPEAT


@dataclass(frozen=True)
class TextureRef:
    """A material's use of a texture: which image, sampler and uv set, and the uv transform."""

    image: int
    sampler: Sampler
    texcoord: int = 0
    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0
    scale: tuple[float, float] = (1.0, 1.0)
    strength: float = 1.0  # normalTexture.scale or occlusionTexture.strength

    def transform_uv(self, uv: np.ndarray) -> np.ndarray:
        """KHR_texture_transform applied to (n, 2) texture coordinates."""
        if self.offset == (0.0, 0.0) and self.rotation == 0.0 and self.scale == (1.0, 1.0):
            return uv
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        scaled = uv * np.asarray(self.scale)
        rotated = np.stack([c * scaled[:, 0] + s * scaled[:, 1],
                            -s * scaled[:, 0] + c * scaled[:, 1]], axis=1)
        return rotated + np.asarray(self.offset)


@dataclass(frozen=True)
class Material:
    """What kurv draws of a glTF material."""

    base_color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)  # linear RGBA
    base_texture: TextureRef | None = None
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float = 0.5
    double_sided: bool = False
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    emissive_texture: TextureRef | None = None
    normal_texture: TextureRef | None = None
    occlusion_texture: TextureRef | None = None


def _number(doc: Document, value: Any, default: float, what: str, lo: float = -math.inf,
            hi: float = math.inf) -> float:
    if value is None:
        return default
    if (not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value)
            or not lo <= value <= hi):
        raise doc.error(f"{what} must be a number from {lo:g} to {hi:g}, not {quote(value)}")
    return float(value)


def _vector(doc: Document, value: Any, default: tuple, what: str, lo: float = -math.inf,
            hi: float = math.inf) -> tuple:
    if value is None:
        return default
    if not isinstance(value, list) or len(value) != len(default):
        raise doc.error(f"{what} must be an array of {len(default)} numbers")
    return tuple(_number(doc, v, 0.0, what, lo, hi) for v in value)


def read_sampler(doc: Document, index: Any) -> Sampler:
    """Sampler `index` (None: the default sampler)."""
    if index is None:
        return Sampler()
    samplers = doc.gltf.samplers
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(samplers):
        raise doc.error(f"sampler {quote(index)} does not exist ({len(samplers)} samplers)")
    s = samplers[index]
    what = f"sampler {index}"
    mag = s.magFilter if s.magFilter is not None else LINEAR
    mini = s.minFilter if s.minFilter is not None else 9987
    wrap_s = s.wrapS if s.wrapS is not None else REPEAT
    wrap_t = s.wrapT if s.wrapT is not None else REPEAT
    if mag not in (NEAREST, LINEAR) or mini not in MIN_FILTERS:
        raise doc.error(f"{what} has an unknown filter ({quote(mag)}, {quote(mini)})")
    if wrap_s not in WRAPS or wrap_t not in WRAPS:
        raise doc.error(f"{what} has an unknown wrap mode ({quote(wrap_s)}, {quote(wrap_t)})")
    return Sampler(mag, mini, wrap_s, wrap_t)


def read_texture_ref(doc: Document, info: Any, what: str, strength_key: str | None = None
                     ) -> TextureRef | None:
    """A material's texture reference, or None (with a warning) when its image is missing."""
    if info is None:
        return None
    index = getattr(info, "index", None)
    textures = doc.gltf.textures
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(textures):
        raise doc.error(f"{what} uses texture {quote(index)}, which does not exist "
                        f"({len(textures)} textures)")
    texture = textures[index]
    source = texture.source
    if source is None:
        doc.warn(f"texture {index} has no PNG or JPEG source (an extension's image format?); "
                 "drawn without it")
        return None
    if not isinstance(source, int) or isinstance(source, bool) or not 0 <= source < len(
            doc.gltf.images):
        raise doc.error(f"texture {index} uses image {quote(source)}, which does not exist")
    texcoord = getattr(info, "texCoord", None) or 0
    if not isinstance(texcoord, int) or isinstance(texcoord, bool) or texcoord < 0:
        raise doc.error(f"{what} has texCoord {quote(texcoord)}")
    offset, rotation, scale = (0.0, 0.0), 0.0, (1.0, 1.0)
    extensions = getattr(info, "extensions", None) or {}
    transform = extensions.get("KHR_texture_transform") if isinstance(extensions, dict) else None
    if transform is not None:
        if not isinstance(transform, dict):
            raise doc.error(f"{what}'s KHR_texture_transform must be an object")
        where = f"{what}'s KHR_texture_transform"
        offset = _vector(doc, transform.get("offset"), offset, f"{where} offset")
        rotation = _number(doc, transform.get("rotation"), 0.0, f"{where} rotation")
        scale = _vector(doc, transform.get("scale"), scale, f"{where} scale")
        override = transform.get("texCoord")
        if override is not None:
            if not isinstance(override, int) or isinstance(override, bool) or override < 0:
                raise doc.error(f"{where} has texCoord {quote(override)}")
            texcoord = override
    strength = 1.0
    if strength_key is not None:
        strength = _number(doc, getattr(info, strength_key, None), 1.0, f"{what} {strength_key}")
    return TextureRef(image=source, sampler=read_sampler(doc, texture.sampler),
                      texcoord=texcoord, offset=offset, rotation=rotation, scale=scale,
                      strength=strength)


SPECULAR_GLOSSINESS = "KHR_materials_pbrSpecularGlossiness"


def read_materials(doc: Document) -> list[Material]:
    """Every material of the file, checked. A KHR_materials_pbrSpecularGlossiness material is
    read as its diffuse colour (factor and texture), the base colour the other effects need:
    kurv draws no specular, so its specular and glossiness are not used."""
    out = []
    for index, m in enumerate(doc.gltf.materials):
        what = f"material {index}"
        pbr = m.pbrMetallicRoughness
        base = (1.0, 1.0, 1.0, 1.0)
        base_texture = None
        if pbr is not None:
            base = _vector(doc, pbr.baseColorFactor, base, f"{what} baseColorFactor", 0, 1)
            base_texture = read_texture_ref(doc, pbr.baseColorTexture,
                                            f"{what} baseColorTexture")
        extensions = m.extensions if isinstance(m.extensions, dict) else {}
        gloss = extensions.get(SPECULAR_GLOSSINESS)
        if gloss is not None:
            if not isinstance(gloss, dict):
                raise doc.error(f"{what}'s {SPECULAR_GLOSSINESS} must be an object")
            base = _vector(doc, gloss.get("diffuseFactor"), (1.0, 1.0, 1.0, 1.0),
                           f"{what} diffuseFactor", 0, 1)
            texture = gloss.get("diffuseTexture")
            base_texture = read_texture_ref(
                doc, SimpleNamespace(**texture) if isinstance(texture, dict) else texture,
                f"{what} diffuseTexture")
        mode = m.alphaMode or "OPAQUE"
        if mode not in ALPHA_MODES:
            raise doc.error(f"{what} has alphaMode {quote(mode)} (glTF allows "
                            f"{', '.join(ALPHA_MODES)})")
        cutoff = _number(doc, m.alphaCutoff, 0.5, f"{what} alphaCutoff", 0)
        double = m.doubleSided if m.doubleSided is not None else False
        if not isinstance(double, bool):
            raise doc.error(f"{what} doubleSided must be true or false")
        emissive = _vector(doc, m.emissiveFactor, (0.0, 0.0, 0.0), f"{what} emissiveFactor",
                           0, 1)
        strength = extensions.get("KHR_materials_emissive_strength")
        if isinstance(strength, dict):
            factor = _number(doc, strength.get("emissiveStrength"), 1.0,
                             f"{what} emissiveStrength", 0)
            emissive = tuple(e * factor for e in emissive)
        out.append(Material(
            base_color=base, base_texture=base_texture, alpha_mode=mode, alpha_cutoff=cutoff,
            double_sided=double, emissive=emissive,
            emissive_texture=read_texture_ref(doc, m.emissiveTexture, f"{what} emissiveTexture"),
            normal_texture=read_texture_ref(doc, m.normalTexture, f"{what} normalTexture",
                                            "scale"),
            occlusion_texture=read_texture_ref(doc, m.occlusionTexture,
                                               f"{what} occlusionTexture", "strength"),
        ))
    return out
