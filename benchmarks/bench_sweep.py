"""The parking sweep on one worker against two: a process pool, and a Dask LocalCluster.

    pip install -e ".[scale]"
    python benchmarks/bench_sweep.py [--cases 16] [--rounds 3]

Each kind of executor is timed in a phase of its own: its 1-worker and 2-worker executors
are started and warmed up (a cluster's start-up is not what a long sweep pays per case),
then each round runs the same sweep (``--cases`` cases of the report's method and BayParker)
on both, in a rotating order, and the rows must equal the serial run's every time; then they
are closed before the next kind starts. The speed-up is the 1-worker median over the 2-worker
median. The machine's load average is printed before and after: on a shared machine the
other jobs take cores from both runs, and the 2-worker run suffers more.

A LocalCluster's scheduler and nannies run in this process, beside the workers it times;
with Dask's default intervals (an event-loop tick every 20 ms in every server, a system
monitor every 0.5 s, a nanny's memory check every 0.1 s, a statistical profile of every
worker's thread every 10 ms) they took about 10 % of a core while idle, and did so through
the whole run while both clusters stood (they are why the sweep's own process used 11.7 s
of CPU beside the workers). The clusters here run with ``QUIET_DASK``: intervals of a
batch job, no profiler. ``--dask-defaults`` times Dask as it comes.

So the CPU time of every worker process is read too (psutil, before and after each sweep),
and of this process. The CPU-time speed-up is the 1-worker sweep's CPU seconds over the
busiest of the 2 workers' CPU seconds: the speed-up the sweep would have with a core to each
worker, which load balance and per-worker overhead decide and the other jobs on the machine
do not.
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import psutil

import timing
from turtlelab.sim.parking import sweep

METHODS = ("report", "bay")
KINDS = ("process pool", "Dask LocalCluster")

QUIET_DASK = {
    "distributed.admin.tick.interval": "1s",  # event-loop health check (default 20 ms)
    "distributed.admin.system-monitor.interval": "5s",  # CPU / memory / network sampling (0.5 s)
    "distributed.worker.memory.monitor-interval": "1s",  # the nanny's memory-limit check (0.1 s)
    "distributed.worker.profile.enabled": False,  # the workers' 10 ms stack sampling
    "distributed.client.scheduler-info-interval": "10s",  # (2 s)
}
"""Dask's settings for a batch of long tasks: what a sweep's cluster does not need done often."""


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1, 5, 15 min) on {os.cpu_count()} CPUs"


def label(kind: str, n: int) -> str:
    return f"{kind}, {n} worker{'s' * (n > 1)}"


@contextlib.contextmanager
def executors_of(kind: str):
    """{label: (executor, its worker processes)} for 1 and 2 workers of ``kind``, closed on exit."""
    with contextlib.ExitStack() as stack:
        made = {}
        for n in (1, 2):
            if kind == "process pool":
                pool = stack.enter_context(ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn")))
                made[label(kind, n)] = (pool, lambda pool=pool: list(pool._processes))
            else:
                import distributed

                cluster = stack.enter_context(distributed.LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0", silence_logs=40))
                client = stack.enter_context(distributed.Client(cluster))
                made[label(kind, n)] = (client.get_executor(), lambda client=client: list(client.run(os.getpid).values()))
        for executor, _ in made.values():  # warm up: workers started, the package imported
            sweep(2, methods=METHODS, executor=executor)
        yield {name: (executor, [psutil.Process(pid) for pid in pids()]) for name, (executor, pids) in made.items()}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=16, help="cases per sweep")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved sweeps per executor")
    parser.add_argument("--dask-defaults", action="store_true", help="run the clusters with Dask's default intervals, not QUIET_DASK")
    args = parser.parse_args(argv)
    if args.rounds < 2:
        parser.error("--rounds must be at least 2 (the table gives quartiles)")
    import dask

    reference = repr(sweep(args.cases, methods=METHODS).rows)  # repr: NaN (no desired path) equals NaN
    print(f"{args.cases} cases x {len(METHODS)} methods per sweep; every sweep's rows equal the serial run's; "
          f"Dask {'defaults' if args.dask_defaults else 'QUIET_DASK'}")
    samples, cpu, own_cpu = {}, {}, {}

    def cpu_seconds(processes) -> list[float]:
        return [sum(p.cpu_times()[:2]) for p in processes]  # user + system

    with dask.config.set({} if args.dask_defaults else QUIET_DASK):
        for kind in KINDS:
            with executors_of(kind) as executors:
                def case(name):
                    executor, workers = executors[name]

                    def run():
                        before = cpu_seconds(workers)
                        assert repr(sweep(args.cases, methods=METHODS, executor=executor).rows) == reference, "an executor changed the rows"
                        cpu.setdefault(name, []).append([b - a for a, b in zip(before, cpu_seconds(workers))])

                    return run

                print(f"{kind}: before: {load()}")
                start, wall = time.process_time(), time.perf_counter()
                samples.update(timing.interleaved({name: case(name) for name in executors}, rounds=args.rounds, calls=1, warmup=0))
                own_cpu[kind] = (time.process_time() - start, time.perf_counter() - wall)
                print(f"{kind}: after:  {load()} (this process used {own_cpu[kind][0]:.2f} s CPU in {own_cpu[kind][1]:.1f} s)")
    print()
    print(timing.report(samples, unit="s ", scale=1.0))
    med = {name: timing.median(v) for name, v in samples.items()}
    for kind in KINDS:
        one, two = label(kind, 1), label(kind, 2)
        cpu_one = timing.median([sum(sample) for sample in cpu[one]])
        cpu_busiest = timing.median([max(sample) for sample in cpu[two]])
        print(f"{kind}: 2 workers are {med[one] / med[two]:.2f}x as fast as 1 in wall time ({med[one] / args.cases:.3f} and "
              f"{med[two] / args.cases:.3f} s per case); CPU-time speed-up {cpu_one / cpu_busiest:.2f}x "
              f"({cpu_one:.2f} s CPU on 1 worker, {cpu_busiest:.2f} s on the busier of 2; target 1.8x); "
              f"this process {own_cpu[kind][0]:.2f} s CPU")


if __name__ == "__main__":
    main()
