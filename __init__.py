"""kurv: real-time ambient occlusion side by side, in one render graph.

The repository root is this package: ``kurv.engine`` (GL core, render graph, scenes, profiling,
the ray-traced reference), ``kurv.effects`` (the G-buffer, the AO effects, blur, composite and
the frame recipe), ``kurv.tools`` (the ``kurv`` command), with ``kurv.shaders`` and
``kurv.scenes`` as package data. Importing ``kurv`` imports nothing else.
"""

__version__ = "0.2.0"
