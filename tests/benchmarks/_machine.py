"""What the benchmarks print about the machine they ran on: the load average and the CPU steal."""
from __future__ import annotations

import os


def _cpu_ticks() -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs since boot (/proc/stat); (0, 0) where there is none."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
    except OSError:
        return 0, 0
    return (v[7] if len(v) > 7 else 0), sum(v[:8])


class Machine:
    """Load and steal over a span: ``m = Machine()`` at the start, ``m.report()`` at the end."""

    def __init__(self):
        self.load0 = os.getloadavg()
        self.ticks0 = _cpu_ticks()

    def report(self) -> str:
        steal, total = (b - a for a, b in zip(self.ticks0, _cpu_ticks()))
        load = os.getloadavg()
        return (f"machine: load {self.load0[0]:.2f} at start, {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at end "
                f"(1/5/15 min), CPU steal {100 * steal / max(total, 1):.1f} % over the run, {os.cpu_count()} cores")
