"""The legend of a colour-mapped view, drawn into the image `kurv render` writes.

The depth and curvature views show a buffer through a colour map (effects/colormaps.py); their
PNGs carry a colour bar with the map's title and five values of this frame (depths in world
units from far to near; mean curvatures in 1/world units around 0), on a translucent dark box in
the corner that hides the least of the model (bottom left when they tie). Images smaller than
`MIN_SIZE` get none (there is no room for it), nor does ``kurv render --no-legend``, nor the
frames of an animation (``--frames``). The arrays of ``--aov`` never carry one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from kurv.effects.colormaps import ColourScale, legend_ticks, lookup
from kurv.effects.composite import VIEW_BY_NAME

MIN_SIZE = (240, 120)  # pixels: smaller images get no legend
BACKGROUND = 128  # the debug views' background, grey 0.5 (shaders/composite.frag), 8 bits


def colour_scale(offscreen: Any, stage: Any) -> ColourScale | None:
    """The colour scale of `stage`'s view (an engine/render/offscreen.py `Stage`, just rendered
    by `offscreen`), with this frame's numbers (None for a view without a colour map)."""
    view = VIEW_BY_NAME[stage.config.settings.view]
    if view.colormap is None:
        return None
    radius, depth_range = offscreen.renderer.scene_extent(stage.camera)
    return legend_ticks(view.name, depth_range=depth_range, radius=radius,
                        curvature_scale=stage.config.of("composite").curvature_view_scale)


def with_legend(offscreen: Any, stage: Any, image: np.ndarray) -> np.ndarray:
    """`image`, just rendered of `stage` by `offscreen`, with the legend of its view if it has a
    colour map (else `image` itself). The model's pixels are told from the debug views' flat
    grey."""
    scale = colour_scale(offscreen, stage)
    if scale is None:
        return image
    grey = np.all(np.abs(image.astype(np.int16) - BACKGROUND) <= 1, axis=-1)
    return draw_legend(image, scale, covered=~grey)


def draw_legend(image: np.ndarray, scale: ColourScale,
                covered: np.ndarray | None = None) -> np.ndarray:
    """`image` (h, w, 3 uint8) with the colour bar of `scale`; the image itself when it is
    smaller than `MIN_SIZE`.

    Args:
        image: the rendered image, row 0 at the top.
        scale: the view's colour scale (`colour_scale`).
        covered: (h, w) bool, the pixels showing the model (depth > 0): the legend goes into the
            corner where it covers fewest of them. None: bottom left.
    """
    h, w = image.shape[:2]
    if w < MIN_SIZE[0] or h < MIN_SIZE[1]:
        return image
    text_px = max(11, round(h / 45))
    font = ImageFont.load_default(size=text_px)
    margin, pad = max(6, text_px // 2), max(4, text_px // 3)
    bar_w, bar_h = max(160, min(420, w // 3)), max(8, text_px)
    title_w = int(font.getlength(scale.title))
    box_w = max(bar_w, title_w) + 2 * pad
    box_h = 3 * text_px + bar_h + 4 * pad
    x0, y0 = _corner(covered, (w, h), (box_w, box_h), margin)
    canvas = Image.fromarray(image).convert("RGBA")
    overlay = Image.new("RGBA", canvas.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)
    draw.rectangle((x0, y0, x0 + box_w, y0 + box_h), fill=(20, 20, 24, 190))
    draw.text((x0 + pad, y0 + pad), scale.title, font=font, fill=(255, 255, 255, 255))
    bar_x, bar_y = x0 + pad, y0 + 2 * pad + int(1.4 * text_px)
    colours = np.round(lookup(scale.colormap, np.linspace(0.0, 1.0, bar_w)) * 255)
    strip = np.repeat(colours.astype(np.uint8)[None], bar_h, axis=0)
    overlay.paste(Image.fromarray(strip).convert("RGBA"), (bar_x, bar_y))
    for t, label in scale.ticks:
        x = bar_x + round(t * (bar_w - 1))
        draw.line((x, bar_y + bar_h, x, bar_y + bar_h + pad), fill=(255, 255, 255, 255))
        width = font.getlength(label)
        tx = min(max(x - width / 2, x0 + pad), x0 + box_w - pad - width)  # inside the box
        draw.text((tx, bar_y + bar_h + pad), label, font=font, fill=(255, 255, 255, 255))
    return np.asarray(Image.alpha_composite(canvas, overlay).convert("RGB"))


def _corner(covered: np.ndarray | None, size: tuple[int, int], box: tuple[int, int],
            margin: int) -> tuple[int, int]:
    """The top-left pixel of the box in the corner covering the fewest `covered` pixels."""
    (w, h), (bw, bh) = size, box
    corners = [(margin, h - margin - bh), (w - margin - bw, h - margin - bh),
               (margin, margin), (w - margin - bw, margin)]  # preference order on ties
    if covered is None:
        return corners[0]
    return min(corners, key=lambda c: int(np.count_nonzero(
        covered[max(c[1], 0):c[1] + bh + 1, max(c[0], 0):c[0] + bw + 1])))
