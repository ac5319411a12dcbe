"""The ray-traced ground truth (Embree) and the metrics that score AO effects against it."""

DEFAULT_SPP = 256  # reference rays per pixel (here so that command-line help need not load Embree)
WEIGHTINGS = ("cosine", "uniform")  # how reference rays are distributed (hemisphere.py)
