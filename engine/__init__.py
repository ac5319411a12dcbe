"""kurv's engine: the GL and render-graph core (render/), profiling (profiling/), scenes and
loading (scene/) and the ray-traced reference with its metrics (reference/).

Nothing here names an effect: a renderer is handed a `Pipeline` (render/pipeline.py), kurv's being
`kurv.effects.pipeline()`.
"""
