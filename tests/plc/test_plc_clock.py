import time

import pytest

from plc.clock import RealClock, VirtualClock, realtime_priority


def test_virtual_clock_cycle_consume_and_wait():
    c = VirtualClock(2_000, start_ns=100)
    start = c.begin_cycle()
    c.consume(500)
    assert c.now_ns() == 600
    assert c.end_cycle(start) == 2_600
    c.wait_until(2_000)                       # already past: no going back
    assert c.now_ns() == 2_600
    c.wait_until(10_000)
    assert c.now_ns() == 10_000
    with pytest.raises(ValueError):
        VirtualClock(-1)


def test_virtual_clock_can_count_the_hosts_cpu_time():
    c = VirtualClock(1_000, count_cpu_time=True)
    start = c.begin_cycle()
    sum(range(20_000))
    end = c.end_cycle(start)
    assert end - start > 1_000               # the cycle took its virtual time plus real work
    assert c.now_ns() >= end


def test_real_clock_never_wakes_before_the_deadline():
    c = RealClock()
    for delay in (0, 200_000, 1_500_000):
        deadline = c.now_ns() + delay
        c.wait_until(deadline)
        assert time.monotonic_ns() >= deadline


def test_realtime_priority_restores_the_policy():
    import os
    before = os.sched_getscheduler(0)
    with realtime_priority() as granted:
        assert isinstance(granted, bool)
    assert os.sched_getscheduler(0) == before
