"""The fuzzing harness's command line (run from the repository root).

    python -m tests.fuzz run [--seed S] [--cases N] [--start I] [--jobs 2] [--mode fork]
                             [--timeout 30] [--family F] [--jsonl FILE] [--save-failures]
    python -m tests.fuzz replay SEED INDEX [--keep DIR] [--mode subprocess]
    python -m tests.fuzz replay CORPUS_FILE.json [--keep DIR]
    python -m tests.fuzz corpus          # rerun every case of the regression corpus

``run`` prints the outcome table by family and the failures grouped by cause. ``replay`` builds
one case into a folder (kept with ``--keep``), prints the equivalent ``kurv render`` command,
runs it and prints how it ended with its stderr. ``--save-failures`` writes each failing case
into corpus/ (its operations, so it is rebuilt exactly even after the drawing code changes).
"""

from __future__ import annotations

import argparse
import json
import shlex
import shutil
import sys
import tempfile
from pathlib import Path

from . import harness
from .mutations import FAMILIES, SCHEDULE, build_case, describe, draw_case

CORPUS = Path(__file__).resolve().parent / "corpus"


def corpus_cases() -> list[dict]:
    """Every case of the regression corpus, in file-name order."""
    return [json.loads(p.read_text()) for p in sorted(CORPUS.glob("*.json"))]


def save_to_corpus(case: dict, result: harness.Result) -> Path:
    """Write a failing case (and how it failed when found) into the corpus."""
    CORPUS.mkdir(exist_ok=True)
    path = CORPUS / f"{case['family']}-{case['seed']}-{case['index']}.json"
    entry = dict(case, found={"outcome": result.outcome, "cause": result.cause})
    path.write_text(json.dumps(entry, indent=1, ensure_ascii=True) + "\n")
    return path


def _progress(result, done, total):
    mark = "." if result.ok else "F"
    print(mark, end="" if done % 100 else f" {done}/{total}\n", flush=True, file=sys.stderr)


def cmd_run(args) -> int:
    indexes = range(args.start, args.start + args.cases)
    if args.family:
        indexes = [i for i in range(args.start, args.start + args.cases * len(SCHEDULE))
                   if SCHEDULE[i % len(SCHEDULE)] == args.family][:args.cases]
    results = harness.run_many([(args.seed, i) for i in indexes], args.jobs, args.mode,
                               args.timeout, _progress)
    print(file=sys.stderr)
    print(f"seed {args.seed}, cases {args.start} to {args.start + args.cases - 1}, "
          f"mode {args.mode}: {harness.summary_line(results)}\n")
    print(harness.table(results) + "\n")
    if any(not r.ok for r in results):
        print(harness.catalogue(results))
    if args.jsonl:
        harness.save_jsonl(results, Path(args.jsonl))
    if args.save_failures:
        for r in results:
            if not r.ok:
                save_to_corpus(draw_case(r.seed, r.index), r)
    return 1 if any(not r.ok for r in results) else 0


def cmd_replay(args) -> int:
    if args.case.endswith(".json"):
        case = json.loads(Path(args.case).read_text())
    else:
        case = draw_case(int(args.case), int(args.index))
    print(describe(case))
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="kurv-fuzz-"))
    folder = root / f"case-{case['seed']}-{case['index']}"
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    built = build_case(case, folder)
    print(f"files:   {folder}")
    print(f"command: cd {shlex.quote(str(folder))} && "
          f"{shlex.join(['kurv', *harness.command(folder, built)])}")
    result = harness.execute(case, folder, built, args.mode, args.timeout)
    print(f"outcome: {result.outcome} (status {result.status}, {result.seconds:.2f} s, "
          f"peak {result.peak_mib:.0f} MiB){': ' + result.cause if result.cause else ''}")
    if result.stderr:
        print("stderr:\n" + result.stderr.rstrip())
    return 0 if result.ok else 1


def cmd_corpus(args) -> int:
    cases = corpus_cases()
    results = harness.run_many(cases, args.jobs, args.mode, args.timeout)
    print(f"corpus: {harness.summary_line(results)}\n")
    print(harness.table(results))
    bad = [r for r in results if not r.ok]
    if bad:
        print("\n" + harness.catalogue(bad))
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__.split(
        "\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--timeout", type=float, default=harness.TIMEOUT_S)
    run = sub.add_parser("run", parents=[common])
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--cases", type=int, default=600)
    run.add_argument("--start", type=int, default=0)
    run.add_argument("--jobs", type=int, default=2)
    run.add_argument("--mode", choices=harness.MODES, default="fork")
    run.add_argument("--family", choices=FAMILIES)
    run.add_argument("--jsonl")
    run.add_argument("--save-failures", action="store_true")
    run.set_defaults(func=cmd_run)
    replay = sub.add_parser("replay", parents=[common])
    replay.add_argument("case", help="a seed (then INDEX) or a corpus .json file")
    replay.add_argument("index", nargs="?", default="0")
    replay.add_argument("--keep", metavar="DIR")
    replay.add_argument("--mode", choices=harness.MODES, default="subprocess")
    replay.set_defaults(func=cmd_replay)
    corpus = sub.add_parser("corpus", parents=[common])
    corpus.add_argument("--jobs", type=int, default=2)
    corpus.add_argument("--mode", choices=harness.MODES, default="fork")
    corpus.set_defaults(func=cmd_corpus)
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
