"""Timing helper shared by the benchmark scripts (run by hand; imported as ``timing`` from the
script's own folder)."""
from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np


def best_of(fn: Callable[[], Any], repeats: int = 5, number: int = 20) -> float:
    """Best mean time per call [s] over ``repeats`` batches of ``number`` calls."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return float(best)
