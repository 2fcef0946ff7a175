"""Time for the CPU: virtual (deterministic) or real (monotonic, absolute deadlines).

The CPU asks a clock four things per cycle: `begin_cycle()` (the cycle's start),
`end_cycle(start)` (the time when the cycle's work is done), `wait_until(t)`
(the minimum cycle time) and `now_ns()`. The same program runs unchanged on
both clocks. All times are integer nanoseconds.
"""
from __future__ import annotations

import contextlib
import os
import time
from typing import Iterator


class VirtualClock:
    """Each cycle's work takes `cycle_ns` of virtual time, and runs as fast as the host allows.

    `consume(ns)` lets a test (or a model of a slow instruction) spend extra virtual
    time inside a cycle. With `count_cpu_time` the host's real CPU time for the cycle
    is added too; leave it off and a run with the same inputs is bit-for-bit repeatable.
    """

    def __init__(self, cycle_ns: int = 1_000_000, start_ns: int = 0,
                 count_cpu_time: bool = False) -> None:
        if cycle_ns < 0:
            raise ValueError("cycle_ns must be >= 0")
        self.cycle_ns = int(cycle_ns)
        self.count_cpu_time = count_cpu_time
        self._now = int(start_ns)
        self._cpu_start = 0

    def now_ns(self) -> int:
        if self.count_cpu_time:
            return self._now + time.perf_counter_ns() - self._cpu_start
        return self._now

    def begin_cycle(self) -> int:
        if self.count_cpu_time:
            self._cpu_start = time.perf_counter_ns()
        return self._now

    def consume(self, ns: int) -> None:
        """Spend `ns` of virtual time now (a long loop, a slow instruction)."""
        self._now += int(ns)

    def end_cycle(self, start_ns: int) -> int:
        self._now = self.now_ns() + self.cycle_ns
        self._cpu_start = time.perf_counter_ns()
        return self._now

    def wait_until(self, t_ns: int) -> None:
        self._now = max(self.now_ns(), t_ns)
        self._cpu_start = time.perf_counter_ns()


class RealClock:
    """The host's monotonic clock. `wait_until` sleeps to an absolute deadline.

    The CPU schedules deadlines as start + k * period, never as "now + period", so
    lateness in one cycle does not accumulate. The last `spin_ns` before a deadline
    are spent polling the clock, because a sleep can overshoot by a scheduler tick.
    """

    def __init__(self, spin_ns: int = 300_000) -> None:
        self.spin_ns = spin_ns

    def now_ns(self) -> int:
        return time.monotonic_ns()

    def begin_cycle(self) -> int:
        return time.monotonic_ns()

    def end_cycle(self, start_ns: int) -> int:
        return time.monotonic_ns()

    def wait_until(self, t_ns: int) -> None:
        remaining = t_ns - time.monotonic_ns()
        if remaining > self.spin_ns:
            time.sleep((remaining - self.spin_ns) / 1e9)
        while time.monotonic_ns() < t_ns:
            pass


@contextlib.contextmanager
def realtime_priority(priority: int = 10) -> Iterator[bool]:
    """Run the calling thread under SCHED_FIFO while inside the block, if the OS allows it.

    Yields whether it did. A soft-PLC on a shared Linux host is otherwise preempted by
    any busy neighbour and wakes late; with FIFO priority it wakes on time. The cycle
    sleeps most of its period, so it does not starve the host. Restores the old policy.
    """
    try:
        old_policy, old_param = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError):
        yield False
        return
    try:
        yield True
    finally:
        os.sched_setscheduler(0, old_policy, old_param)
