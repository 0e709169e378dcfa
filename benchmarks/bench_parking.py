"""Parking: one BayParker case, one report-method case and a 50-case two-method sweep, this
checkout against another revision of the package (default ``main``) in the same run.

The other revision is exported with ``git archive`` into a temporary folder and imported in
a worker process of its own (two versions of one package cannot share an interpreter); this
checkout runs in a second worker. The workers take turns case by case (``timing.interleaved``
in spirit: every round times each case in both, in a rotating order) and each times its own
calls with ``time.perf_counter`` and ``time.process_time`` (wall and CPU time: on a shared
machine the CPU time moves less with the other jobs), so process start-up and imports are
not counted. Both run on one core each, one at a time; the load average is printed before
and after the timing.

Before timing, each worker's results are printed: a case must park in both, and the sweep's
success rates are shown side by side. Each result's digest (every trace row, event and
outcome; every row of the sweep) is compared: a change that only makes the code faster
keeps them bit for bit (a change of the parker may change them; the report method's must not).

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
import hashlib, json, sys, time
import numpy as np
from turtlelab.sim.parking import run_parking, sweep

def timed(work):
    start, cpu = time.perf_counter(), time.process_time()
    result = work()
    return time.perf_counter() - start, time.process_time() - cpu, result

def case(method):
    wall, cpu, (trace, outcome, _) = timed(lambda: run_parking(method, "parking", seed=0))
    digest = hashlib.sha256(np.column_stack([trace.t_s, trace.command, trace.sent, trace.odometry, trace.truth]).tobytes())
    digest.update(repr([(e.stamp_s, e.kind, e.detail) for e in trace.events]).encode() + repr(outcome.row()).encode())
    return wall, cpu, {"success": bool(outcome.success), "simulated_s": float(trace.duration_s), "digest": digest.hexdigest()}

def sweep50():
    wall, cpu, result = timed(lambda: sweep(50, methods=("report", "bay"), workers=1, seed=0))
    rates = {m: result.success_rate(m) for m in result.methods}
    return wall, cpu, {"rates": rates, "digest": hashlib.sha256(repr(result.rows).encode()).hexdigest()}

CASES = {"bay case": lambda: case("bay"), "report case": lambda: case("report"), "sweep": sweep50}
for line in sys.stdin:
    wall, cpu, info = CASES[line.strip()]()
    print(json.dumps({"seconds": wall, "cpu_s": cpu, "info": info}), flush=True)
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

    def run(self, case: str) -> tuple[float, float, dict]:
        """(wall time [s], CPU time [s], what the case reports) of one run of ``case``."""
        self.process.stdin.write(case + "\n")
        self.process.stdin.flush()
        answer = json.loads(self.process.stdout.readline())
        return answer["seconds"], answer["cpu_s"], answer["info"]

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait(timeout=60)


def timed(workers: dict[str, Worker], case: str, rounds: int) -> tuple[dict[str, list[float]], dict[str, list[float]], dict[str, dict]]:
    """(wall, CPU) samples [s] of ``case`` in each worker, the workers taking turns; and each worker's last report."""
    wall, cpu, info = {name: [] for name in workers}, {name: [] for name in workers}, {}
    names = list(workers)
    for r in range(rounds):
        for name in names[r % 2 :] + names[: r % 2]:
            seconds, cpu_s, info[name] = workers[name].run(case)
            wall[name].append(seconds)
            cpu[name].append(cpu_s)
    return wall, cpu, info


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1, 5, 15 min) on {os.cpu_count()} CPUs"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="the git revision to compare with (default: main)")
    parser.add_argument("--rounds", type=int, default=9, help="samples of each single case")
    parser.add_argument("--sweep-rounds", type=int, default=1, help="samples of the 50-case sweep (0: none)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        workers = {args.against: Worker(export(args.against, Path(folder))), "this checkout": Worker(ROOT)}
        try:
            digests, simulated_s = {}, {}
            for name, worker in workers.items():
                for case in ("bay case", "report case"):
                    worker.run(case)  # warm-up: imports, caches
                    _, _, info = worker.run(case)
                    if not info["success"]:
                        raise SystemExit(f"{name}: the {case} did not park")
                    digests[name, case], simulated_s[name, case] = info["digest"], info["simulated_s"]
                    print(f"{name:>16}: {case}, {info['simulated_s']:.1f} s simulated")
            print(f"before: {load()}")
            results = {}
            for case, rounds in (("bay case", args.rounds), ("report case", args.rounds), ("sweep", args.sweep_rounds)):
                if rounds:
                    *results[case], infos = timed(workers, case, rounds)
                    if case == "sweep":  # its results: from the timed runs (a sweep takes long)
                        for name, info in infos.items():
                            digests[name, case] = info["digest"]
                            print(f"{name:>16}: 50-case sweep success rates {info['rates']}")
            print(f"after:  {load()}")
            for case in ("bay case", "report case", "sweep"):
                if (args.against, case) in digests:
                    same = digests[args.against, case] == digests["this checkout", case]
                    print(f"{case}: the two revisions' results {'agree bit for bit' if same else 'DIFFER'} (trace, events, outcome{', every row' if case == 'sweep' else ''})")
        finally:
            for worker in workers.values():
                worker.close()
    print(f"\n{'case':<14} {'revision':<16} {'wall median':>11} {'q1..q3':>19} {'CPU median':>11}  wall ratio, CPU ratio to {args.against}")
    for case, (wall, cpu) in results.items():
        base, base_cpu = median(wall[args.against]), median(cpu[args.against])
        for name, values in wall.items():
            q1, q3 = spread(values) if len(values) > 1 else (values[0], values[0])
            print(f"{case:<14} {name:<16} {median(values):9.3f} s {q1:8.3f}..{q3:<8.3f} {median(cpu[name]):9.3f} s  "
                  f"{median(values) / base:5.2f}x {median(cpu[name]) / base_cpu:5.2f}x")
    bay_wall, bay_cpu = results["bay case"]
    ours, ours_cpu = median(bay_wall["this checkout"]), median(bay_cpu["this checkout"])
    print(f"\nthis checkout: a BayParker case {ours:.3f} s wall ({simulated_s['this checkout', 'bay case'] / ours:.0f}x real time), "
          f"{ours_cpu:.3f} s CPU (target: at most 0.15 s, 200x real time); "
          f"a report-method case {median(results['report case'][0]['this checkout']):.3f} s wall")
    if "sweep" in results:
        sweep_wall, sweep_cpu = results["sweep"]
        print(f"this checkout: the 50-case two-method sweep on one core {median(sweep_wall['this checkout']):.2f} s wall, "
              f"{median(sweep_cpu['this checkout']):.2f} s CPU (target: at most 10 s)")
    print(f"measured {time.strftime('%Y-%m-%d %H:%M')}, rounds {args.rounds} (cases) and {args.sweep_rounds} (sweep)")


if __name__ == "__main__":
    main()
