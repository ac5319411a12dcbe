"""The GL and render-graph core: context, shaders, texture pool, graph, effects' interface, the
frame, its configuration and the renderers that run it."""
