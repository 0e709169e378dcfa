"""Parking: one BayParker case, one report-method case and a 50-case two-method sweep, this
checkout against another revision of the package (default ``main``) in the same run.

The other revision is exported with ``git archive`` into a temporary folder and imported in
a worker process of its own (two versions of one package cannot share an interpreter); this
checkout runs in a second worker. The workers take turns case by case (``timing.interleaved``
in spirit: every round times each case in both, in a rotating order) and each times its own
calls with ``time.perf_counter``, so process start-up and imports are not counted. Both run
on one core each, one at a time.

Before timing, each worker's results are printed: a case must park in both, and the sweep's
success rates are shown side by side (the parker may have changed; the report method must not).

    python benchmarks/bench_parking.py                 # ~3 min on a quiet machine
    python benchmarks/bench_parking.py --against HEAD~3 --rounds 5 --sweep-rounds 1
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from timing import median, spread  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

WORKER = r"""
import json, sys, time
from turtlelab.sim.parking import run_parking, sweep

def case(method):
    start = time.perf_counter()
    trace, outcome, _ = run_parking(method, "parking", seed=0)
    return time.perf_counter() - start, {"success": outcome.success, "simulated_s": trace.duration_s}

def sweep50():
    start = time.perf_counter()
    result = sweep(50, methods=("report", "bay"), workers=1, seed=0)
    rates = {m: result.success_rate(m) for m in result.methods}
    return time.perf_counter() - start, rates

CASES = {"bay case": lambda: case("bay"), "report case": lambda: case("report"), "sweep": sweep50}
for line in sys.stdin:
    seconds, info = CASES[line.strip()]()
    print(json.dumps({"seconds": seconds, "info": info}), flush=True)
"""


def export(revision: str, folder: Path) -> Path:
    """The package as it is at ``revision``, unpacked into ``folder``."""
    archive = folder / "tree.tar"
    subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", "-o", str(archive), revision, "turtlelab"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    return folder


class Worker:
    """A Python process that imports turtlelab from ``path`` and runs the cases it is sent."""

    def __init__(self, path: Path):
        env = {**os.environ, "PYTHONPATH": str(path)}
        self.process = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=path)

    def run(self, case: str) -> tuple[float, object]:
        self.process.stdin.write(case + "\n")
        self.process.stdin.flush()
        answer = json.loads(self.process.stdout.readline())
        return answer["seconds"], answer["info"]

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=60)


def timed(workers: dict[str, Worker], case: str, rounds: int) -> dict[str, list[float]]:
    samples = {name: [] for name in workers}
    names = list(workers)
    for r in range(rounds):
        for name in names[r % 2 :] + names[: r % 2]:
            samples[name].append(workers[name].run(case)[0])
    return samples


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="the git revision to compare with (default: main)")
    parser.add_argument("--rounds", type=int, default=9, help="samples of each single case")
    parser.add_argument("--sweep-rounds", type=int, default=1, help="samples of the 50-case sweep (0: none)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        workers = {args.against: Worker(export(args.against, Path(folder))), "this checkout": Worker(ROOT)}
        try:
            for name, worker in workers.items():
                for case in ("bay case", "report case"):
                    worker.run(case)  # warm-up: imports, caches
                    _, info = worker.run(case)
                    if not info["success"]:
                        raise SystemExit(f"{name}: the {case} did not park")
                    print(f"{name:>16}: {case}, {info['simulated_s']:.1f} s simulated")
            results = {}
            for case, rounds in (("bay case", args.rounds), ("report case", args.rounds), ("sweep", args.sweep_rounds)):
                if rounds:
                    results[case] = timed(workers, case, rounds)
            for name, worker in workers.items():
                if args.sweep_rounds:
                    print(f"{name:>16}: 50-case sweep success rates {worker.run('sweep')[1]}")
        finally:
            for worker in workers.values():
                worker.close()
    print(f"\n{'case':<14} {'revision':<16} {'median':>9} {'q1..q3':>19}  ratio to {args.against}")
    for case, samples in results.items():
        base = median(samples[args.against])
        for name, values in samples.items():
            q1, q3 = spread(values) if len(values) > 1 else (values[0], values[0])
            print(f"{case:<14} {name:<16} {median(values):8.3f} s {q1:8.3f}..{q3:<8.3f}  {median(values) / base:5.2f}x")
    ours = results["bay case"]["this checkout"]
    peer = results["report case"]["this checkout"]
    print(f"\nthis checkout: a BayParker case takes {median(ours) / median(peer):.2f}x a report-method case")
    print(f"measured {time.strftime('%Y-%m-%d %H:%M')}, rounds {args.rounds} (cases) and {args.sweep_rounds} (sweep)")


if __name__ == "__main__":
    main()
