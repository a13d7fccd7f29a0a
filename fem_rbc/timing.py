"""Wall-clock totals per named sub-step (the split reported in summary.json)."""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Iterator
from contextlib import contextmanager


class Timer:
    """``with timer("solve"): ...`` adds the elapsed time to ``timer.totals["solve"]``."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.totals[name] += time.perf_counter() - t0

    def per_step(self, n_steps: int) -> dict[str, float]:
        return {k: v / max(n_steps, 1) for k, v in self.totals.items()}
