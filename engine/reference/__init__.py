"""The ray-traced ground truth (Embree) and the metrics that score AO effects against it."""
