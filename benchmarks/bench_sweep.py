"""The parking sweep on one worker against two: a process pool, and a Dask LocalCluster.

    pip install -e ".[scale]"
    python benchmarks/bench_sweep.py [--cases 16] [--rounds 3]

Every executor is started and warmed up before the timing (a cluster's start-up is not what
a long sweep pays per case). Each round runs the same sweep (``--cases`` cases of the report's
method and BayParker) on every executor, in a rotating order; the rows must equal the serial
run's every time. The speed-up is the 1-worker median over the 2-worker median of the same
kind of executor. The machine's load average is printed before and after: on a shared
machine the other jobs take cores from both runs, and the 2-worker run suffers more.

So the CPU time of every worker process is read too (psutil, before and after each sweep).
The CPU-time speed-up is the 1-worker sweep's CPU seconds over the busiest of the 2 workers'
CPU seconds: the speed-up the sweep would have with a core to each worker, which load balance
and per-worker overhead decide and the other jobs on the machine do not.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor

import psutil

import timing
from turtlelab.sim.parking import sweep

METHODS = ("report", "bay")


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} / {five:.2f} / {fifteen:.2f} (1, 5, 15 min) on {os.cpu_count()} CPUs"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=16, help="cases per sweep")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved sweeps per executor")
    args = parser.parse_args(argv)
    if args.rounds < 2:
        parser.error("--rounds must be at least 2 (the table gives quartiles)")
    import distributed

    spawn = multiprocessing.get_context("spawn")
    pools = {f"process pool, {n} worker{'s' * (n > 1)}": ProcessPoolExecutor(n, mp_context=spawn) for n in (1, 2)}
    clusters = {n: distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0") for n in (1, 2)}
    clients = {n: distributed.Client(cluster) for n, cluster in clusters.items()}
    executors = {**pools, **{f"Dask LocalCluster, {n} worker{'s' * (n > 1)}": client.get_executor() for n, client in clients.items()}}
    try:
        reference = repr(sweep(args.cases, methods=METHODS).rows)  # repr: NaN (no desired path) equals NaN
        for name, executor in executors.items():  # warm up: workers started, the package imported
            sweep(2, methods=METHODS, executor=executor)

        worker_pids = {name: list(pool._processes) for name, pool in pools.items()}  # the pool's worker processes (started by the warm-up)
        for n, client in clients.items():
            worker_pids[f"Dask LocalCluster, {n} worker{'s' * (n > 1)}"] = list(client.run(os.getpid).values())
        workers = {name: [psutil.Process(pid) for pid in pids] for name, pids in worker_pids.items()}
        cpu = {name: [] for name in executors}  # per sweep: the CPU seconds of each worker

        def cpu_seconds(processes) -> list[float]:
            return [sum(p.cpu_times()[:2]) for p in processes]  # user + system

        def case(name, executor):
            def run():
                before = cpu_seconds(workers[name])
                assert repr(sweep(args.cases, methods=METHODS, executor=executor).rows) == reference, "an executor changed the rows"
                cpu[name].append([b - a for a, b in zip(before, cpu_seconds(workers[name]))])

            return run

        print(f"{args.cases} cases x {len(METHODS)} methods per sweep; every sweep's rows equal the serial run's")
        print(f"before: {load()}")
        start = time.process_time()
        samples = timing.interleaved({name: case(name, ex) for name, ex in executors.items()}, rounds=args.rounds, calls=1, warmup=0)
        print(f"after:  {load()} (this process used {time.process_time() - start:.1f} s CPU)\n")
        print(timing.report(samples, unit="s ", scale=1.0))
        med = {name: timing.median(v) for name, v in samples.items()}
        for kind in ("process pool", "Dask LocalCluster"):
            one, two = f"{kind}, 1 worker", f"{kind}, 2 workers"
            cpu_one = timing.median([sum(sample) for sample in cpu[one]])
            cpu_busiest = timing.median([max(sample) for sample in cpu[two]])
            print(f"{kind}: 2 workers are {med[one] / med[two]:.2f}x as fast as 1 in wall time ({med[one] / args.cases:.3f} and "
                  f"{med[two] / args.cases:.3f} s per case); CPU-time speed-up {cpu_one / cpu_busiest:.2f}x "
                  f"({cpu_one:.2f} s CPU on 1 worker, {cpu_busiest:.2f} s on the busier of 2; target 1.8x)")
    finally:
        for pool in pools.values():
            pool.shutdown()
        for n in clients:
            clients[n].close()
            clusters[n].close()


if __name__ == "__main__":
    main()
