"""Passes of known cost: a full-screen loop of N ``sin * cos`` iterations per pixel.

The cost grows linearly with N, so these passes give the profiler something to measure whose
answer is known: the auto-mode calibration times one, the profiler tests check that twice the
iterations take about twice the time, and the overhead benchmark builds frames of them.
"""

from __future__ import annotations

from typing import Any

from kurv.engine.render.resources import TextureDesc

SHADER = "workload.frag"
OUTPUT = TextureDesc(4, "f1")


def workload_program(shaders: Any, chained: bool = False) -> Any:
    """The workload program from a ShaderLibrary; `chained` adds the ``u_input`` sampler."""
    return shaders.program(SHADER, defines={"HAS_INPUT": int(chained)})


def add_workload_pass(graph: Any, rc: Any, name: str, iterations: int, *,
                      output: str | None = None, desc: TextureDesc | None = OUTPUT,
                      source: str | None = None) -> str:
    """Add a workload pass to a RenderGraph.

    Args:
        graph: the RenderGraph.
        rc: the RenderContext to draw with.
        name: the pass name.
        iterations: loop iterations per pixel (0: the cost of a plain full-screen draw).
        output: the resource written (default: the pass name).
        desc: its descriptor, or None when `output` is an imported target.
        source: a resource read at each pixel (so that the pass keeps `source` live).

    Returns:
        The name of the resource written.
    """
    output = output or name
    program = workload_program(rc.shaders, chained=source is not None)

    def run(pc):
        program["u_iterations"] = iterations
        rc.draw_fullscreen(program)

    graph.add_pass(name, reads={"u_input": source} if source else None,
                   writes={output: desc}, run=run, program=program)
    return output
