"""Time of each lab's exercise checks, run with the reference answers, against the 2 s budget a lab has.

    python benchmarks/bench_exercises.py [--rounds 5]

What a student waits for: each lab's check cells in a fresh kernel, so the first check of a
lab computes the reference's answers. Each lab runs in its own fresh process, which first
imports the lab's exercise module (timed apart: filterpy and scipy for lab 04, which the
lab's own cells have imported before its first check) (wall and CPU time: the machine is shared, CPU is the steadier figure).
Then, in this process, every exercise's check is timed again ``--rounds`` times, interleaved
(``timing.interleaved``), with a new function object each time, as when a student edits the
cell and runs the check again: the report of an unchanged function is remembered, so the
lab's ``use`` cell after a check costs nothing (timed too). The ratio column compares each
check with the cheapest exercise of the run.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import types
from collections import defaultdict

from timing import interleaved, median

from turtlelab.exercises import all_exercises

FRESH_KERNEL = r"""
import importlib, json, sys, time
ids = sys.argv[1:]
start = time.perf_counter()
importlib.import_module(f"turtlelab.exercises.lab{int(ids[0].split('.')[0]):02d}")  # what the lab's own cells mostly import already
import_s = time.perf_counter() - start
from turtlelab.exercises import exercise
start, cpu = time.perf_counter(), time.process_time()
for exercise_id in ids:
    item = exercise(exercise_id)
    report = item.evaluate(item.reference)
    assert report.passed, report.text
checks = (time.perf_counter() - start, time.process_time() - cpu)
start = time.perf_counter()
for exercise_id in ids:  # the lab's use cells: the same functions again
    exercise(exercise_id).evaluate(exercise(exercise_id).reference)
print(json.dumps({"import_s": import_s, "wall_s": checks[0], "cpu_s": checks[1], "use_s": time.perf_counter() - start}))
"""


def copy_of(function):
    """A new function object with the same code: what re-running a student's cell makes."""
    return types.FunctionType(function.__code__, function.__globals__, function.__name__, function.__defaults__, function.__closure__)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args(argv)

    exercises = all_exercises()
    by_lab: dict[str, list[str]] = defaultdict(list)
    for exercise_id in exercises:
        by_lab[exercise_id.split(".")[0]].append(exercise_id)

    print("| lab | exercises | import of its exercises | its checks in a fresh kernel, wall | their CPU | the use cells after them | budget 2 s |")
    print("|---|---|---|---|---|---|---|")
    for lab, ids in by_lab.items():
        done = subprocess.run([sys.executable, "-c", FRESH_KERNEL, *ids], capture_output=True, text=True, check=True)
        fresh = json.loads(done.stdout.splitlines()[-1])
        verdict = "met" if fresh["cpu_s"] < 2.0 else "NOT met"
        print(f"| {int(lab):02d} | {len(ids)} | {fresh['import_s']:.2f} s | {fresh['wall_s']:.2f} s | {fresh['cpu_s']:.2f} s | {fresh['use_s'] * 1e3:.1f} ms | {verdict} (CPU) |")

    cases = {eid: (lambda item=item: item.evaluate(copy_of(item.reference))) for eid, item in exercises.items()}
    samples = interleaved(cases, rounds=args.rounds, warmup=1)
    cheapest = min(median(s) for s in samples.values())
    print(f"\n| exercise | cases / runs | a check again, median of {args.rounds} | ratio to the cheapest |")
    print("|---|---|---|---|")
    for eid, values in samples.items():
        item = exercises[eid]
        n = len(item.cases) if hasattr(item, "cases") else f"{item.n_runs} runs"
        print(f"| {eid} | {n} | {median(values) * 1e3:.1f} ms | {median(values) / cheapest:.0f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
