"""The ray-traced ground truth (Embree) and the metrics that score AO effects against it."""

DEFAULT_SPP = 256  # reference rays per pixel (here so that command-line help need not load Embree)
WEIGHTINGS = ("cosine", "uniform")  # how reference rays are distributed (hemisphere.py)
MAX_TEMPORAL_VIEWS = 16  # views of one temporal error (each traces and keeps a reference)
