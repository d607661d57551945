"""Progress of long steps: rich bars and spinners on a terminal, plain lines in logs.

Without a terminal (a batch job, CI, ``| tee log``) a long step prints one plain line on stderr at
most every :data:`INTERVAL_S` seconds (``GEARBOX_PROGRESS_INTERVAL``), e.g.::

    transient: settling 41 % (t = 12.3 ms), 20 s elapsed, ETA 29 s
    building the coupled system: 10 s elapsed

and one line when it ends, so that a log shows what a run is doing and how long it will take.
"""
from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager

__all__ = ["interval_s", "on_terminal", "duration", "status", "Progress", "track", "PlainTasks"]


def interval_s() -> float:
    """Seconds between plain progress lines: ``GEARBOX_PROGRESS_INTERVAL`` (>= 0; a bad value is a one-line
    ConfigError naming it, not a silent 5 s), default 5."""
    from .env import env_number
    return env_number("GEARBOX_PROGRESS_INTERVAL", 5.0, 0.0, None, unit="s")


def on_terminal() -> bool:
    return sys.stderr.isatty()


def _say(text: str):
    print(text, file=sys.stderr, flush=True)


def duration(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.1f} min"
    return f"{s / 3600:.1f} h"


@contextmanager
def status(message: str):
    """Spinner with elapsed time on a terminal; without one, a heartbeat line every few seconds and a
    closing line with the time taken."""
    t0 = time.perf_counter()
    if on_terminal():
        from rich.console import Console
        with Console(stderr=True).status(message):
            yield
    else:
        stop = threading.Event()
        every = interval_s()

        def beat():
            while not stop.wait(every or 1.0):
                _say(f"{message}: {duration(time.perf_counter() - t0)} elapsed")

        th = threading.Thread(target=beat, daemon=True)
        th.start()
        try:
            yield
        finally:
            stop.set()
            th.join()
    print(f"{message}: {time.perf_counter() - t0:.2f} s", file=sys.stderr)


class Progress:
    """A job with a known total: rich bar on a terminal, otherwise plain lines (phase, fraction, ETA).

    ``update(completed, total, phase, info)``; the fraction is ``completed / total``."""

    def __init__(self, description: str, total: float = 1.0, unit: str = ""):
        self.description, self.total, self.unit = description, float(total), unit
        self.completed, self.phase, self.info = 0.0, "", ""
        self.t0 = None              # set by the first update: a job may be entered well before it starts
        self._last = -1e9
        self._bar = None
        if on_terminal():
            from rich.progress import BarColumn, Progress as RichProgress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
            self._bar = RichProgress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[info]}"),
                                     TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), transient=True)
            self._task = self._bar.add_task(description, total=self.total, info="")

    def __enter__(self):
        if self._bar is not None:
            self._bar.start()
        return self

    def _elapsed(self) -> float:
        return time.perf_counter() - self.t0 if self.t0 is not None else 0.0

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.stop()
        elif exc[0] is None and self.fraction() >= 1.0:
            _say(f"{self.description}: done in {duration(self._elapsed())}")
        else:
            _say(f"{self.description}: stopped at {100 * self.fraction():.0f} % after {duration(self._elapsed())}")

    def fraction(self) -> float:
        return min(1.0, self.completed / self.total) if self.total > 0 else 0.0

    def line(self) -> str:
        el = self._elapsed()
        f = self.fraction()
        eta = f"ETA {duration(el * (1 - f) / f)}" if f > 0 else "ETA -"
        what = " ".join(x for x in (self.phase, f"{100 * f:.0f} %") if x)
        return f"{self.description}: {what}{f' ({self.info})' if self.info else ''}, {duration(el)} elapsed, {eta}"

    def update(self, completed: float | None = None, total: float | None = None, phase: str | None = None,
               info: str | None = None, advance: float = 0.0):
        if self.t0 is None:
            self.t0 = time.perf_counter()
        if total is not None:
            self.total = float(total)
        if completed is not None:
            self.completed = float(completed)
        self.completed += advance
        if phase is not None:
            self.phase = phase
        if info is not None:
            self.info = info
        if self._bar is not None:
            desc = f"{self.description}: {self.phase}" if self.phase else self.description
            self._bar.update(self._task, completed=self.completed, total=self.total, description=desc, info=self.info)
            return
        now = time.perf_counter()
        if now - self._last >= interval_s():
            self._last = now
            _say(self.line())


def track(iterable, description: str, total: int | None = None):
    """Iterate with progress (a bar on a terminal, plain lines in a log)."""
    items = list(iterable) if total is None else iterable
    n = len(items) if total is None else total
    with Progress(description, n) as p:
        for k, x in enumerate(items):
            p.update(k, info=f"{k}/{n}")
            yield x
        p.update(n, info=f"{n}/{n}")


class _Task:
    def __init__(self, description, total, info):
        self.description, self.total, self.completed, self.info = description, float(total or 0), 0.0, info


class PlainTasks:
    """The part of ``rich.progress.Progress`` that multi-phase jobs use (``add_task``, ``update``,
    ``advance``, ``tasks``), printing one plain line at most every :data:`INTERVAL_S` seconds: the phase
    that moved last, its info, the overall fraction, elapsed time and ETA."""

    def __init__(self, description: str):
        self.description = description
        self.tasks: list[_Task] = []
        self.t0 = time.perf_counter()
        self._last = -1e9

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:
            _say(f"{self.description}: done in {duration(time.perf_counter() - self.t0)}")

    def add_task(self, description, total=1, info="", **_):
        self.tasks.append(_Task(description, total, info))
        return len(self.tasks) - 1

    def update(self, task, completed=None, total=None, info=None, advance=None, **_):
        t = self.tasks[task]
        if total is not None:
            t.total = float(total)
        if completed is not None:
            t.completed = float(completed)
        if advance:
            t.completed += advance
        if info is not None:
            t.info = info
        self._report(t)

    def advance(self, task, n=1):
        self.update(task, advance=n)

    def _report(self, t: _Task):
        now = time.perf_counter()
        if now - self._last < interval_s():
            return
        self._last = now
        tot = sum(x.total for x in self.tasks)
        f = min(1.0, sum(min(x.completed, x.total) for x in self.tasks) / tot) if tot > 0 else 0.0
        el = now - self.t0
        eta = f"ETA {duration(el * (1 - f) / f)}" if f > 0 else "ETA -"
        _say(f"{self.description}: {t.description}{' ' + t.info if t.info else ''}; {100 * f:.0f} % of the phases, "
             f"{duration(el)} elapsed, {eta}")
