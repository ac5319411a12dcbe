"""kurv's fuzzing harness: hostile variants of the shipped models and scene files, each run
through ``kurv render`` in its own process and classified (docs/reliability.md).

Modules: `sources` (the files mutated), `mutations` (the families: cases drawn from a seed and
an index, and rebuilt from their operations), `harness` (running and classifying cases),
``__main__`` (the command line: ``python -m tests.fuzz run|replay|corpus``). The regression
corpus is corpus/, one JSON file per case that ever failed.
"""
