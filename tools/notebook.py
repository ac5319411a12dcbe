"""How kurv's results show in a Jupyter notebook (IPython's rich display protocol).

`Image` shows its PNG, `Frames` (a turntable or a clip) an animated GIF, `Profile` the summary
table and the stacked-bar plot of ``kurv profile``, `Comparison` the score table and the error
grid of ``kurv compare``; each has a one-line ``repr`` (size, effect, radius) instead of its
arrays. The HTML is built here, from the same numbers the command line prints; every name in it
is HTML-escaped.
"""

from __future__ import annotations

import base64
import html
import io
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _data_uri(kind: str, data: bytes) -> str:
    return f"data:{kind};base64,{base64.b64encode(data).decode('ascii')}"


def img_tag(kind: str, data: bytes, alt: str) -> str:
    """An ``<img>`` holding `data` (PNG or GIF bytes) inline."""
    return f'<img src="{_data_uri(kind, data)}" alt="{html.escape(alt)}"/>'


def gif_bytes(frames: Sequence[np.ndarray], frame_ms: float) -> bytes:
    """(h, w, 3) uint8 frames as an animated GIF that loops, in memory."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    out = io.BytesIO()
    images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                   duration=max(20, round(frame_ms)), loop=0)
    return out.getvalue()


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """An HTML table, every cell escaped (numbers as the command line prints them)."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>"
                   for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _file_bytes(write, suffix: str) -> bytes:
    """The bytes `write(path)` puts in a temporary file (the figure writers take paths)."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"figure{suffix}"
        write(path)
        return path.read_bytes()


def profile_html(doc: dict[str, Any]) -> str:
    """A profile's summary table and its stacked-bar plot of the passes."""
    from kurv.tools.profile_report import interval, plot_png

    def ms(x: float | None) -> str:
        return "-" if x is None else f"{x:.2f}"

    rows = [(name, ms(e["ao_cost_ms"]), interval(e["ao_cost_ci_ms"]), ms(e["ao_ratio"]),
             ms(e["frame_ms"]), f"{1000 / e['frame_ms']:.1f}")
            for name, e in doc["effects"].items()]
    w, h = doc["size"]
    title = (f"<p>kurv profile {html.escape(Path(doc['scene']).name)} at {w}x{h}, "
             f"{doc['frames']} frames; device {html.escape(doc['device'])}</p>")
    header = ["effect", "AO cost ms", "95% CI", f"/ {doc['baseline'] or 'base'}", "frame ms",
              "fps"]
    plot = img_tag("image/png", _file_bytes(lambda p: plot_png(doc, str(p)), ".png"), "passes")
    return title + table(header, rows) + plot


def comparison_html(result: Any) -> str:
    """A comparison's score table and its error grid (the picture of ``compare --out``)."""
    from kurv.tools.compare_figure import _figure

    s = result.reference.settings
    rows = [(name, *("-" if score.get(k) is None else f"{score[k]:.4f}"
                     for k in ("mae", "rmse", "bias", "ssim")))
            for name, score in result.scores.items()]
    w, h = result.size
    title = (f"<p>kurv compare {html.escape(Path(result.scene).name)} at {w}x{h}: radius "
             f"{s.radius:g}, {s.spp} spp, {html.escape(s.weighting)}</p>")
    grid = img_tag("image/png", _file_bytes(lambda p: _figure(result, p), ".png"), "errors")
    return title + table(["effect", "MAE", "RMSE", "bias", "SSIM"], rows) + grid
