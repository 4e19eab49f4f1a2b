"""A timing harness for benchmark calls: median, IQR and thread CPU time in rounds.

A *case* is one zero-argument callable on one device. It is warmed up, then
measured in rounds; the rounds of many cases can be interleaved
(:func:`swarmscale.bench.cost.run_cost_bench` does), so that a burst of load
from other jobs spreads over every case instead of biasing one. Per round and
clock, a fast call gets :class:`torch.utils.benchmark.Timer`
``blocked_autorange(min_run_time)``; a call slower than ``min_run_time`` gets
single calls instead (``min_repeats`` over all rounds, within
``max_run_time``). On cpu the calling thread's CPU time is measured beside the
wall time: on a machine shared with other jobs it excludes the time the
benchmark is descheduled.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from torch.utils.benchmark import Timer

__all__ = ["Case", "Timing", "common_threads", "machine_description", "measure", "versions"]


@dataclass(frozen=True)
class Timing:
    """Median and interquartile range of the per-call times of one measurement."""

    median_s: float
    """Median per-call wall time (s)."""
    iqr_s: float
    """Interquartile range of the per-call wall times (s)."""
    n_repeats: int
    """Measured blocks (pooled over rounds)."""
    min_s: float = float("nan")
    """Fastest block's per-call wall time (s)."""
    cpu_median_s: float = float("nan")
    """Median per-call CPU time of the calling thread (s; NaN on cuda)."""
    cpu_iqr_s: float = float("nan")
    """Interquartile range of the per-call CPU times (s)."""

    @classmethod
    def from_times(cls, wall: Sequence[float], cpu: Sequence[float] = ()) -> Timing:
        """Summarise pooled per-call times (``cpu`` may be empty)."""
        w = np.asarray(wall, dtype=np.float64)
        q1, med, q3 = np.percentile(w, [25, 50, 75])
        c1 = cm = c3 = float("nan")
        if len(cpu):
            c1, cm, c3 = np.percentile(np.asarray(cpu, dtype=np.float64), [25, 50, 75])
        return cls(float(med), float(q3 - q1), int(w.size), float(w.min()), float(cm),
                   float(c3 - c1))


def _sync(device: str) -> None:
    if device == "cuda":
        torch.cuda.synchronize()


class Case:
    """One callable on one device to time, measured in rounds.

    Args:
        fn: The timed call (no arguments).
        device: ``cpu`` or ``cuda`` (cuda calls are synchronised; no CPU time).
        label: A name for logs.
    """

    def __init__(self, fn: Callable[[], Any], device: str, label: str):
        self.fn = fn
        self.device = device
        self.label = label
        self.wall: list[float] = []
        self.cpu: list[float] = []
        self.call_s = 0.0

    def warm(self, warmup: int, slow_s: float = float("inf")) -> None:
        """Run up to ``max(warmup, 1)`` untimed calls; the last one estimates the call time.

        A call slower than ``slow_s`` is its own warm-up (no further calls).
        """
        for _ in range(max(warmup, 1)):
            t0 = time.perf_counter()
            self.fn()
            _sync(self.device)
            self.call_s = time.perf_counter() - t0
            if self.call_s > slow_s:
                break

    def measure_round(self, *, min_run_time: float, max_run_time: float, calls: int,
                      per_round: int, threads: int) -> None:
        """Add one round of wall (and, on cpu, thread CPU) times.

        Fast calls: ``Timer.blocked_autorange(min_run_time)`` once per clock. Calls
        slower than ``min_run_time``: single calls timed on both clocks at once,
        ``per_round`` of them (at most what fits ``max_run_time``, at least one)
        until the case has ``calls`` in all, then none.
        """
        if self.call_s <= min_run_time:
            glb = {"fn": self.fn}
            wall = Timer(stmt="fn()", globals=glb, num_threads=threads)
            self.wall += wall.blocked_autorange(min_run_time=min_run_time).times
            if self.device == "cpu":
                cpu = Timer(stmt="fn()", globals=glb, num_threads=threads,
                            timer=time.thread_time)
                self.cpu += cpu.blocked_autorange(min_run_time=min_run_time).times
            return
        left = calls - len(self.wall)
        if left <= 0:
            return
        n = min(left, max(1, min(per_round, int(max_run_time // max(self.call_s, 1e-9)))))
        with common_threads(threads):
            for _ in range(n):
                w0, c0 = time.perf_counter(), time.thread_time()
                self.fn()
                _sync(self.device)
                self.wall.append(time.perf_counter() - w0)
                if self.device == "cpu":
                    self.cpu.append(time.thread_time() - c0)

    def timing(self) -> Timing:
        """Pooled summary of every round."""
        return Timing.from_times(self.wall, self.cpu)


@contextmanager
def common_threads(threads: int):
    """Run with ``threads`` torch intra-op threads (restored afterwards)."""
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def measure(fn: Callable[[], Any], *, min_run_time: float, min_repeats: int = 3,
            warmup: int = 1, threads: int = 1, rounds: int = 1,
            max_run_time: float = 10.0, device: str = "cpu") -> Timing:
    """Time ``fn()`` alone: ``warmup`` calls, then ``rounds`` measurement rounds.

    See :meth:`Case.measure_round`. :func:`swarmscale.bench.cost.run_cost_bench`
    interleaves the rounds of all its cases instead, so that a burst of load on
    the machine spreads over the grid rather than hitting one configuration.
    """
    case = Case(fn, device, "measure")
    with torch.inference_mode():
        case.warm(warmup, min_run_time)
        for _ in range(rounds):
            case.measure_round(min_run_time=min_run_time, max_run_time=max_run_time / rounds,
                               calls=min_repeats, per_round=-(-min_repeats // rounds),
                               threads=threads)
    return case.timing()



def machine_description(device: str) -> str:
    """Platform, processor and CPU count (and the GPU's name on cuda)."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    text = f"{platform.platform()}; {cpu}; cpus={os.cpu_count()}"
    if device == "cuda":
        text += f"; gpu={torch.cuda.get_device_name()}"
    return text



def versions() -> tuple[str, str]:
    """``torch.__version__`` and ``torch_geometric.__version__``."""
    import torch_geometric

    return torch.__version__, torch_geometric.__version__
