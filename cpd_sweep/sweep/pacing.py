"""The pacing of progress lines on stderr, shared by a sweep's points
(``sweep.schedule.Progress``) and one run's simulated time (``cli.runs.RunProgress``): at most
one line every 2 s (0.2 s on a terminal, where each line is rewritten in place), the last one
always; rate and ETA from the work done since the clock started.
"""
from __future__ import annotations

import sys
import time

INTERVAL_S, TTY_INTERVAL_S = 2.0, 0.2  # s between lines: to a file or pipe, to a terminal


class Pacer:
    """Throttled progress lines on ``stream`` (default stderr); ``start``: the rate clock's
    start, ``last``: when the last line was written (``time.perf_counter`` s)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = self.last = time.perf_counter()

    def due(self, now: float, final: bool) -> bool:
        """True (and the line clock reset) if a line is due at ``now``; always when ``final``."""
        if now - self.last < (TTY_INTERVAL_S if self.tty else INTERVAL_S) and not final:
            return False
        self.last = now
        return True

    def rate_eta(self, now: float, done: float, left: float) -> tuple[float, float]:
        """``(rate, eta)``: work per wall second since ``start`` and seconds for ``left``
        more at that rate (inf while the rate is 0)."""
        rate = done / max(now - self.start, 1e-9)
        return rate, left / rate if rate > 0 else float("inf")

    def show(self, line: str) -> None:
        """Write ``line``: over the previous one on a terminal, as a new line elsewhere."""
        self.stream.write("\r" + line if self.tty else line + "\n")
        self.stream.flush()
