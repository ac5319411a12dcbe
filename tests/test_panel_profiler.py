"""The panel's profiler table shows the passes of the frame being drawn (issue 24, item 12):
after the AO effect is switched, the old effect's pass leaves the table and its sum at once,
while the rolling window and the plot's history still hold it.

Runs the real profiler on the tests' headless context (no window): the table's rows are
`pass_timings`, what tools/demo/panel_profiler.py draws.
"""

from __future__ import annotations

import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.engine.profiling.profiler import create_profiler
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.demo.panel_profiler import current_passes, pass_timings, time_series

pytestmark = pytest.mark.gl


def test_a_pass_that_stopped_running_leaves_the_table_at_once(offscreen, gl):
    scene = SceneFile.load(SCENES / "sphere_outside.toml", default_config())
    previous = offscreen.renderer.profiler
    profiler = create_profiler(gl, "fenced")
    offscreen.renderer.profiler = profiler
    try:
        stage = offscreen.stage(scene, effect="curvature_ao", size=(48, 36))
        for _ in range(3):
            offscreen.render(stage)
        profiler.resolve()
        before = set(pass_timings(profiler))
        stage = offscreen.stage(scene, effect="gtao", size=(48, 36))
        offscreen.render(stage)
        profiler.resolve()
        table = pass_timings(profiler)
        stopped = before - set(table)  # curvature AO's own passes
        assert stopped and "gtao" in table and "gbuffer" in table  # the G-buffer runs on
        assert stopped <= set(profiler.rolling())  # still in the rolling window ...
        assert set(table) == current_passes(profiler)  # ... but not in the table
        series = time_series(profiler, [])  # the plot keeps its history, 0 since it stopped
        for name in stopped:
            assert series[name][-1] == 0.0 and series[name][0] > 0
    finally:
        offscreen.renderer.profiler = previous
        profiler.close()
