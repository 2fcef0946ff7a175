"""BLAS held to one thread while the discovery fits.

The fits solve many small dense problems (a few dozen unknowns against thousands of
samples); a multi-threaded BLAS spends more time waking its threads than computing, and
on a busy 2-core machine it is tens of times slower than one thread. threadpoolctl sets
the limit for the call only, so nothing else in the process is affected.
"""
from __future__ import annotations

import functools

from threadpoolctl import threadpool_limits


def one_blas_thread(fn):
    """Run `fn` with BLAS limited to one thread."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)
    return wrapper
