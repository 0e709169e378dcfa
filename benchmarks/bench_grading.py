"""Time to make the student versions and to autograde a class, with nbgrader's own commands.

    python benchmarks/bench_grading.py [--students 30] [--lab 02_move_to ...] [--quick] [--keep DIR]

Lays out a course from ``labs/`` (``turtlelab assignments make``), times ``nbgrader
generate_assignment`` over every lab in one run, then for each lab submits a class made from
the source: student 1 hands in the source as it is, student 2 the student version blank, and
every other student the source with one exercise answered by one of its listed wrong answers
(cycling through them), every third student leaving a second exercise unfinished too. It
times ``nbgrader autograde`` of the whole class, lab by lab, beside the peer that sets its
floor: running the same notebook once in a fresh kernel (nbclient). The scores must come
out as the answers say (full marks for a right answer, zero for a wrong or unfinished one),
else the script stops with the mismatches.

``--quick`` sets TURTLELAB_QUICK=1 for the kernels (the labs' long sweeps run short, as in the
tests); without it the labs run as in class.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

import nbclient
import nbformat

from turtlelab import teaching
from turtlelab.exercises import exercise


def class_of(source: dict, release: dict, students: int) -> list[tuple[str, dict, dict[str, float]]]:
    """(student id, notebook, expected score per grade id) for a class of ``students``."""
    graded = teaching.graded_cells(source)
    full = {cell.grade_id: cell.points for cell in graded}
    wrongs = [(cell, k) for cell in graded if cell.exercise_id for k in range(len(exercise(cell.exercise_id).mistakes))]
    made = [("s01", source, dict(full)), ("s02", release, dict.fromkeys(full, 0.0))]
    for i in range(2, students):
        if not wrongs:  # a lab without exercises yet: right and blank alternate
            made.append((f"s{i + 1:02d}", *((source, full) if i % 2 else (release, dict.fromkeys(full, 0.0)))))
            continue
        cell, k = wrongs[i % len(wrongs)]
        notebook, expected = teaching.with_answer(source, cell, teaching.mistake_source(cell, k)), dict(full, **{cell.grade_id: 0.0})
        others = [other for other in graded if other.grade_id != cell.grade_id and other.function]
        if i % 3 == 0 and others:
            blank = others[i % len(others)]
            notebook = teaching.with_answer(notebook, blank, f"def {blank.function}(*args, **kwargs):\n    raise NotImplementedError()\n")
            expected[blank.grade_id] = 0.0
        made.append((f"s{i + 1:02d}", notebook, expected))
    return made


def children_cpu_s() -> float:
    """CPU seconds used so far by finished child processes (nbgrader and the kernels it ran)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(folder: Path, name: str) -> float:
    notebook = nbformat.read(folder / f"{name}.ipynb", as_version=4)
    start = time.perf_counter()
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3", allow_errors=True, resources={"metadata": {"path": str(folder)}}).execute()
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--students", type=int, default=30)
    parser.add_argument("--lab", action="append", default=None, help="only this lab (repeatable; default every lab)")
    parser.add_argument("--quick", action="store_true", help="TURTLELAB_QUICK=1: the labs' long sweeps run short")
    parser.add_argument("--keep", default=None, help="make the course in this folder and keep it")
    args = parser.parse_args(argv)
    if args.quick:
        os.environ["TURTLELAB_QUICK"] = "1"
    else:
        os.environ.pop("TURTLELAB_QUICK", None)
    teaching.poll_replies_every_second()  # the peer run below uses the same client as nbgrader
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="turtlelab-course-"))
    labs = teaching.make_course(root, labs=args.lab)

    start, cpu = time.perf_counter(), children_cpu_s()
    teaching.generate_assignments(root)
    generate_s = time.perf_counter() - start
    print(f"generate_assignment, {len(labs)} labs in one run: {generate_s:.1f} s ({children_cpu_s() - cpu:.1f} s of CPU)")
    print(f"\n| lab | exercises | one run (nbclient) | autograde {args.students} | its CPU | per submission | scores as expected |")
    print("|---|---|---|---|---|---|---|")
    total_s, failures = 0.0, []
    for lab in labs:
        source = json.loads((root / "source" / lab / f"{lab}.ipynb").read_text(encoding="utf-8"))
        release = json.loads((root / "release" / lab / f"{lab}.ipynb").read_text(encoding="utf-8"))
        expected = {}
        for student, notebook, score in class_of(source, release, args.students):
            teaching.submit(root, lab, student, notebook)
            expected[student] = score
        once_s = run_once(root / "source" / lab, lab)
        start, cpu = time.perf_counter(), children_cpu_s()
        teaching.autograde(root, lab)
        grade_s, grade_cpu_s = time.perf_counter() - start, children_cpu_s() - cpu
        total_s += grade_s
        got = teaching.scores(root, lab)
        wrong = {s: (got.get(s), e) for s, e in expected.items() if got.get(s) != e}
        failures += [f"{lab} {s}: got {g}, expected {e}" for s, (g, e) in wrong.items()]
        n_ex = len(teaching.graded_cells(source))
        print(f"| `{lab}` | {n_ex} | {once_s:.1f} s | {grade_s:.1f} s | {grade_cpu_s:.1f} s | {grade_s / args.students:.2f} s | {'yes' if not wrong else f'NO ({len(wrong)})'} |")
    print(f"\nautograde, {args.students} submissions x {len(labs)} labs: {total_s:.1f} s; course in {root}")
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)
    if failures:
        print("\n".join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
