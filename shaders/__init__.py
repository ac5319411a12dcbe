"""GLSL sources, one file per pass; shared snippets in lib/. Loaded by engine/render/shaders.py."""
