"""The virtual robot's clock: simulated time paced by the wall clock, and each topic on its rate.

:func:`run_in_real_time` advances simulated time in steps of ``tick_s`` so that it keeps up
with the wall clock (times ``real_time_factor``). A server that fell more than
``MAX_CATCH_UP_S`` behind (a starved CPU) does not replay every step. Without /clock, time
jumps in one long step, so stamps keep with the wall clock its clients measure in, and the
topics' schedules (:class:`Rates`) skip to the next period after it. With /clock
(``jump=False``), simulated time never jumps, as in Gazebo: the simulation runs slower than
asked for a while, and the clients, who follow /clock, see a robot that never went blind.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable

__all__ = ["Rates", "run_in_real_time", "MAX_CATCH_UP_S", "CLOCK_HZ"]

MAX_CATCH_UP_S = 0.5  # if the loop fell further behind than this, time jumps instead of replaying
CLOCK_HZ = 100.0  # /clock per simulated second: a client's sleep ends within 10 ms of simulated time


class Rates:
    """When each topic is due next, on the grid of its period: stamps evenly spaced, also after time jumped."""

    def __init__(self):
        self._next_due_s: dict[str, float] = {}

    def due(self, topic: str, rate_hz: float, now_s: float) -> bool:
        """True once per period ``1 / rate_hz`` of simulated time ``now_s``."""
        period_s = 1.0 / rate_hz
        if now_s + 1e-9 < self._next_due_s.get(topic, period_s):
            return False
        # the next multiple of the period after now
        self._next_due_s[topic] = next_multiple(now_s, period_s)
        return True

    def clear(self) -> None:
        self._next_due_s.clear()


def next_multiple(t_s: float, period_s: float) -> float:
    """The first multiple of ``period_s`` after ``t_s`` (a multiple itself counts as passed)."""
    return (math.floor(t_s / period_s + 1e-9) + 1) * period_s


async def run_in_real_time(
    step: Callable[[float], None],
    tick_s: float,
    real_time_factor: float = 1.0,
    on_jump: Callable[[float], None] = lambda behind_s: None,
    jump: bool = True,
) -> None:
    """Call ``step(dt_s)`` for ever, keeping simulated time with the wall clock; cancel the task to stop.

    After tick k the wall clock should read ``start + k tick / real_time_factor``; the loop
    sleeps until then; while it catches up, it lets the loop's other tasks (the clients)
    run between steps. ``on_jump(behind_s)`` is told when time jumps, or, with ``jump=False``,
    when the clock slips (falls behind for good, the simulation running slower than asked).
    """
    loop = asyncio.get_running_loop()
    wall_start_s, ticks_done = loop.time(), 0
    while True:
        due = int((loop.time() - wall_start_s) * real_time_factor / tick_s)
        behind_s = (due - ticks_done) * tick_s
        if behind_s > MAX_CATCH_UP_S:
            on_jump(behind_s)
            if jump:
                step(behind_s - tick_s)
                ticks_done = due - 1
            else:  # slip: the wall clock's schedule starts again from here
                wall_start_s += (due - ticks_done - 1) * tick_s / real_time_factor
                due = ticks_done + 1
        while ticks_done < due:
            step(tick_s)
            ticks_done += 1
            if ticks_done < due:
                await asyncio.sleep(0)  # catching up: the clients get their turn between steps
        next_wall_s = wall_start_s + (ticks_done + 1) * tick_s / real_time_factor
        await asyncio.sleep(max(0.0, next_wall_s - loop.time()))
