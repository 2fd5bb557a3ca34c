"""The timing helper the micro-benchmarks share."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np


def median_call_s(f: Callable[[], Any], n: int = 300, warmup: int = 20) -> float:
    """Median wall time of ``f()`` over ``n`` calls after ``warmup`` untimed ones, seconds."""
    for _ in range(warmup):
        f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))
