"""Progress of a counted task: a rich bar on a terminal, plain lines otherwise (logs, CI, pipes).

>>> with Ticker(41, "unit responses") as tick:
...     for job in jobs:
...         tick.advance()              # or tick.advance(note="best 12.3 N")

Plain lines go to stderr at most every ``every_s`` seconds and once at the end, e.g.
``unit responses: 12/41 (29 %), 8.1 s, ETA 19.6 s``.
"""
from __future__ import annotations

import sys
import time


class Ticker:
    def __init__(self, total: int, label: str, enabled: bool = True, every_s: float = 5.0, stream=None):
        self.total, self.label, self.enabled, self.every_s = int(total), label, enabled, every_s
        self.stream = stream or sys.stderr
        self.done, self.note = 0, ""
        self.t0 = self.last = time.perf_counter()
        self.bar = None
        if enabled and self.stream.isatty() and self.total:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
            self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                                TextColumn("ETA"), TimeRemainingColumn(), TextColumn("{task.fields[note]}"), transient=True)
            self.task = self.bar.add_task(label, total=self.total, note="")
            self.bar.start()

    def advance(self, n: int = 1, note: str = ""):
        self.done += n
        self.note = note or self.note
        if self.bar is not None:
            self.bar.update(self.task, advance=n, note=self.note)
            return
        now = time.perf_counter()
        if self.enabled and (now - self.last >= self.every_s or self.done >= self.total):
            self.last = now
            self._line(now)

    def _line(self, now: float):
        el = now - self.t0
        frac = self.done / self.total if self.total else 1.0
        eta = el * (1 - frac) / frac if frac > 0 else float("nan")
        print(f"{self.label}: {self.done}/{self.total} ({100 * frac:.0f} %), {el:.1f} s"
              + (f", ETA {eta:.1f} s" if self.done < self.total else "") + (f"; {self.note}" if self.note else ""),
              file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.stop()
            self.bar = None
            if self.enabled:
                self._line(time.perf_counter())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
