"""kurv's results in a Jupyter notebook (issue 24, item 10): a small notebook, executed by a
real kernel through nbclient, shows a render as a PNG, a turntable as an animated GIF, a profile
and a comparison as tables with their pictures, and every result's text form is one line.
"""

from __future__ import annotations

import base64
import io

import pytest
from paths import REPO, SCENES

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

pytestmark = pytest.mark.gl

CELLS = [
    f"import kurv\nscene = kurv.open({str(SCENES / 'sphere_outside.toml')!r}, size=(64, 48), "
    "effect='curvature_ao', radius=0.5)",
    "scene.render()",
    "scene.turntable(3)",
    "scene.profile(['ssao'], frames=2, warmup=0, timer='fenced')",
    "scene.compare(['ssao'], spp=4, cache=False)",
    "scene.shot('depth')",
]


@pytest.fixture(scope="module")
def outputs():
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in CELLS])
    client = nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(REPO)}})
    client.execute()
    return [[o for o in cell.outputs if o.output_type == "execute_result"]
            for cell in notebook.cells]


def _data(outputs, i: int) -> dict:
    (result,) = outputs[i]
    text = result.data["text/plain"]
    assert "\n" not in text and len(text) < 120, text  # one line, no array dumped
    return result.data


def test_a_render_shows_its_picture(outputs):
    from PIL import Image

    data = _data(outputs, 1)
    assert data["text/plain"] == "Image(64x48, curvature_ao, radius 0.5)"
    png = Image.open(io.BytesIO(base64.b64decode(data["image/png"])))
    assert png.size == (64, 48)


def test_a_turntable_shows_an_animation(outputs):
    from PIL import Image

    data = _data(outputs, 2)
    assert data["text/plain"] == "Frames(3 x 64x48, curvature_ao, radius 0.5)"
    html = data["text/html"]
    gif = Image.open(io.BytesIO(base64.b64decode(html.split("base64,", 1)[1].split('"', 1)[0])))
    assert gif.format == "GIF" and gif.n_frames == 3 and gif.size == (64, 48)


def test_a_profile_shows_its_table_and_plot(outputs):
    data = _data(outputs, 3)
    assert data["text/plain"] == "Profile(sphere_outside.toml 64x48, 2 effects, 2 frames)"
    html = data["text/html"]
    assert "<table>" in html and "<td>ssao</td>" in html and "<td>none</td>" in html
    assert 'src="data:image/png;base64,' in html


def test_a_comparison_shows_its_table_and_error_grid(outputs):
    data = _data(outputs, 4)
    assert data["text/plain"] == "Comparison(sphere_outside 64x48, radius 0.5, 4 spp, 1 effects)"
    html = data["text/html"]
    assert "<td>ssao</td>" in html and "<th>MAE</th>" in html
    assert 'src="data:image/png;base64,' in html


def test_a_shot_is_one_line(outputs):
    assert _data(outputs, 5)["text/plain"] == "Shot(64x48, curvature_ao, radius 0.5, arrays depth)"
