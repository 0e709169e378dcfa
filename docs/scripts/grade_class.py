"""Grade a class's docking steps (lab 06, exercise 6.2) over many docking scenarios, on any executor.

    python docs/scripts/grade_class.py SUBMISSIONS_DIR [--scenarios 200] [--workers 4]

SUBMISSIONS_DIR holds one file per student, ``<student>.py``, defining ``dock_step(pose_BR)``
(what the student wrote in lab 06; nbgrader's ``feedback``/``autograded`` folders, or a cell
exported by hand). Each (student, scenario) pair is one task: the student's source travels
with the task, so workers need turtlelab but not the submissions folder. Scenario i is the
same world, start and seed for every student and on every machine.

Run as a script it starts a Dask LocalCluster on this machine; ``grade_class(executor, ...)``
takes any concurrent.futures executor (docs/grading_at_scale.md: dask-gateway, Slurm).
"""

from __future__ import annotations

import argparse
import os
from collections import Counter, defaultdict
from concurrent.futures import Executor, as_completed
from pathlib import Path


def grade_one(student: str, source: str, index: int) -> tuple[str, int, bool, str]:
    """(student, scenario, success, kind) of the student's ``dock_step`` on docking scenario ``index``."""
    from turtlelab.sim.docking import run_docking

    namespace: dict = {}
    try:
        exec(compile(source, f"<{student}>", "exec"), namespace)  # noqa: S102 - the instructor runs the class's own code
        result = run_docking(namespace["dock_step"], index)
    except Exception as error:  # noqa: BLE001 - a student's bug is a failed run, named
        return student, index, False, f"error: {type(error).__name__}: {error}"
    return student, index, result.success, result.kind


def grade_class(executor: Executor, submissions: dict[str, str], n_scenarios: int = 200, progress: bool = True) -> dict[str, dict]:
    """Per student: runs, successes, and the failure kinds counted, over ``n_scenarios`` docking scenarios."""
    futures = [executor.submit(grade_one, student, source, i) for student, source in submissions.items() for i in range(n_scenarios)]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(futures), desc="grading", unit="run")
    runs: dict[str, list] = defaultdict(list)
    try:
        for future in as_completed(futures):
            student, index, success, kind = future.result()
            runs[student].append((index, success, kind))
            if bar is not None:
                bar.update()
    finally:
        for future in futures:
            future.cancel()
        if bar is not None:
            bar.close()
    return {
        student: {"runs": len(r), "successes": sum(s for _, s, _ in r), "failures": dict(Counter(k for _, s, k in r if not s))}
        for student, r in sorted(runs.items())
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("submissions", type=Path, help="folder of <student>.py files, each defining dock_step(pose_BR)")
    parser.add_argument("--scenarios", type=int, default=200)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args(argv)
    from distributed import Client, LocalCluster

    submissions = {path.stem: path.read_text() for path in sorted(args.submissions.glob("*.py"))}
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        grades = grade_class(client.get_executor(), submissions, args.scenarios)
    for student, grade in grades.items():
        print(f"{student:<20} {grade['successes']:4d} / {grade['runs']} docked   {grade['failures'] or ''}")


if __name__ == "__main__":
    main()
