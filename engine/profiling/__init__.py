"""GPU and CPU timing of every pass: the profiler, its three timer modes and their calibration."""
