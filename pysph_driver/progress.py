"""A live progress line on a terminal: simulated time, steps/s, particle-steps/s, time left."""
from __future__ import annotations

import sys
import time


class ProgressLine:
    def __init__(self, t_end: float, every: float = 0.5, stream=None):
        self.t_end = t_end
        self.every = every
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last = 0.0
        self.last_steps = 0

    def __call__(self, run) -> None:
        now = time.perf_counter()
        if now - self.last < self.every:
            return
        if getattr(run, "settle_elapsed", None) is not None:     # before t = 0
            self.stream.write(f"\r settling {run.settle_elapsed:7.3f} / {run.case.time.settle:g} s ")
            self.stream.flush()
            self.last = now
            self.t0 = now      # the rate and the time left count from t = 0
            return
        elapsed = now - self.t0
        steps = run.step_number
        rate = steps / elapsed if elapsed > 0 else 0.0
        frac = run.time / self.t_end if self.t_end else 1.0
        left = elapsed * (1 - frac) / frac if frac > 0 else float("nan")
        pps = rate * run.particles.n
        self.stream.write(f"\r t = {run.time:8.4f} / {self.t_end:g} s  {rate:7.1f} steps/s  "
                          f"{pps / 1e6:6.2f} M particle-steps/s  left {left / 60:6.1f} min ")
        self.stream.flush()
        self.last = now

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
