"""Interleaved timing: every case runs once per round, in a rotating order, so that a slow
spell of the machine (another process, a frequency change) hits all cases alike."""

from __future__ import annotations

import gc
import statistics
import time
from collections.abc import Callable


def interleaved(cases: dict[str, Callable[[], object]], *, rounds: int, calls: int = 1, warmup: int = 1) -> dict[str, list[float]]:
    """Seconds per call of each case: ``rounds`` samples each, every sample the mean over ``calls`` calls."""
    names = list(cases)
    for name in names:
        for _ in range(warmup):
            cases[name]()
    samples: dict[str, list[float]] = {name: [] for name in names}
    for r in range(rounds):
        order = names[r % len(names) :] + names[: r % len(names)]
        for name in order:
            case = cases[name]
            gc.collect()
            start = time.perf_counter()
            for _ in range(calls):
                case()
            samples[name].append((time.perf_counter() - start) / calls)
    return samples


def interleaved_cpu(cases: dict[str, Callable[[], object]], *, rounds: int) -> dict[str, list[float]]:
    """CPU seconds of this process per call of each case, ``rounds`` samples each, the order
    reversed every other round: on a shared machine CPU time moves less with the other jobs
    than wall time does."""
    samples: dict[str, list[float]] = {name: [] for name in cases}
    for k in range(rounds):
        for name in list(cases)[:: 1 if k % 2 == 0 else -1]:
            start = time.process_time()
            cases[name]()
            samples[name].append(time.process_time() - start)
    return samples


def median(values: list[float]) -> float:
    return statistics.median(values)


def spread(values: list[float]) -> tuple[float, float]:
    """(first quartile, third quartile) of the samples."""
    q = statistics.quantiles(values, n=4, method="inclusive")
    return q[0], q[2]


def report(samples: dict[str, list[float]], *, unit: str, scale: float, baseline: str | None = None) -> str:
    """A table: median, quartiles and best sample per case, and each median's ratio to ``baseline``."""
    lines = [f"{'case':<44} {'median':>11} {'q1..q3':>21} {'best':>10}" + ("   ratio" if baseline else "")]
    base = median(samples[baseline]) if baseline else None
    for name, values in samples.items():
        q1, q3 = spread(values)
        line = f"{name:<44} {median(values) * scale:>8.3f} {unit} {q1 * scale:>8.3f}..{q3 * scale:<8.3f}{unit} {min(values) * scale:>7.3f} {unit}"
        if base is not None:
            line += f"  {median(values) / base:6.1f}x"
        lines.append(line)
    return "\n".join(lines)
