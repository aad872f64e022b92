"""Timing for the benchmarks: the best of several repeats, to keep a shared machine's noise out."""

import time
from collections.abc import Callable


def best_seconds(function: Callable[[], object], repeats: int) -> float:
    """The shortest of ``repeats`` wall-clock times of ``function()``, in seconds."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)
