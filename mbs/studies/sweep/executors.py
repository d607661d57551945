"""Where cases run, behind one small interface.

An :class:`Executor` takes a picklable function and jobs (plain dicts) and yields
``(job, result, exception)`` as each job finishes, in completion order.

* :class:`SerialExecutor` — this process, one job after the other (debugging, tests).
* :class:`DaskExecutor` — dask.distributed: a ``LocalCluster`` sized to the machine (one
  single-threaded worker process per core, BLAS/OpenMP threads = 1) by default, or an existing
  scheduler (``tcp://HOST:PORT``, e.g. started by dask-jobqueue on SLURM).  Workers must be able
  to import ``mbs`` (same package installed there).
"""
from __future__ import annotations

import os
from abc import ABC, abstractmethod
from contextlib import contextmanager
from typing import Callable, Iterable, Iterator

from gearbox_base.units import ConfigError
from .threads import single_thread, worker_environ


def machine_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover
        return max(1, os.cpu_count() or 1)


class Executor(ABC):
    name = "executor"
    n_workers = 1

    @abstractmethod
    def map_unordered(self, fn: Callable, jobs: Iterable[dict]) -> Iterator[tuple[dict, object, BaseException | None]]:
        ...

    def run_everywhere(self, fn: Callable, *args):
        """Run ``fn(*args)`` once in every worker (warm-up); results per worker."""
        return {"local": fn(*args)}

    def scatter(self, data):
        """A handle of ``data`` to put into jobs: shipped once to every worker, not with each job."""
        return data

    def close(self):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def describe(self) -> str:
        return self.name


class SerialExecutor(Executor):
    """Run every job here, in order, with one BLAS thread (like a dask worker)."""
    name = "serial"

    def map_unordered(self, fn, jobs):
        for job in jobs:
            with single_thread():
                try:
                    res = fn(job)
                except Exception as e:  # noqa: BLE001  (the runner records it)
                    yield job, None, e
                    continue
            yield job, res, None


class DaskExecutor(Executor):
    """dask.distributed executor: a LocalCluster (default) or an existing scheduler address."""

    def __init__(self, scheduler: str | None = None, n_workers: int | None = None, timeout: str = "30s",
                 dashboard: bool = False):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover
            raise ConfigError("--scheduler: dask.distributed is not installed (pip install 'dask[distributed]')") from None
        self.cluster = None
        if scheduler:
            check_scheduler(scheduler)
            try:
                self.client = Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError) as e:
                raise ConfigError(f"--scheduler: cannot connect to {scheduler} ({type(e).__name__})") from None
            self.name = f"dask scheduler {scheduler}"
        else:
            n = n_workers or machine_cores()
            if n < 1:
                raise ConfigError(f"--workers: must be >= 1, got {n}")
            env = worker_environ()
            # threads must be limited before the worker process imports numpy.  Not dask's
            # MALLOC_TRIM_THRESHOLD_: setting it switches off glibc's dynamic mmap threshold, so
            # every array above 128 kB is mmap'ed and page-faulted afresh (measured: a case build
            # 1.0 -> 2.0 s in a worker)
            pre = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ", {}).items()
                   if k != "MALLOC_TRIM_THRESHOLD_"}
            dask.config.set({"distributed.nanny.pre-spawn-environ": {**pre, **env}})
            # the scheduler's HTTP server starts even without a dashboard, and on the fixed port 8787 unless
            # given an address: a free port on loopback (no warning when another cluster holds 8787)
            http = {"dashboard": dashboard, "dashboard_address": "127.0.0.1:0"}
            with _sigint_ignored():    # the workers inherit it: Ctrl-C reaches this process only, no worker tracebacks
                self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                            scheduler_kwargs=http, silence_logs=40, env=env)
            self.client = Client(self.cluster)
            self.name = f"dask LocalCluster ({n} workers x 1 thread)"
            if dashboard:
                self.name += f", dashboard {self.client.dashboard_link}"
        self.n_workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def map_unordered(self, fn, jobs):
        """Submit jobs as workers free up (two per worker in flight): ``jobs`` may be a generator that
        claims each case only when it is taken (several sweeps on one store share the cases)."""
        from distributed import as_completed
        it = iter(jobs)
        futs = {}

        def submit_next() -> bool:
            job = next(it, None)
            if job is None:
                return False
            f = self.client.submit(fn, job, key=f"gearbox-case-{job['key']}", pure=False)
            futs[f.key] = (f, job)
            ac.add(f)
            return True

        ac = as_completed([])
        try:
            for _ in range(2 * self.n_workers):
                if not submit_next():
                    break
            for fut in ac:
                job = futs.pop(fut.key)[1]
                try:
                    res = fut.result()
                except Exception as e:  # worker died, task lost, unpicklable result ...
                    yield job, None, e
                else:
                    yield job, res, None
                finally:
                    fut.release()
                submit_next()
        finally:
            self.client.cancel([f for f, _ in futs.values()], force=True)

    def scatter(self, data):
        return self.client.scatter(data, broadcast=True, hash=False)

    def run_everywhere(self, fn, *args):
        """One task pinned to each worker (not ``Client.run``: a long build must not block a worker's event loop)."""
        import uuid
        workers = list(self.client.scheduler_info().get("workers", {}))
        tag = uuid.uuid4().hex[:8]
        futs = [self.client.submit(fn, *args, workers=[w], allow_other_workers=False, pure=False,
                                   key=f"gearbox-warm-up-{tag}-{i}") for i, w in enumerate(workers)]
        return dict(zip(workers, self.client.gather(futs)))

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()

    def describe(self) -> str:
        return self.name


@contextmanager
def _sigint_ignored():
    """SIGINT ignored while worker processes are spawned (an ignored signal stays ignored across exec, and
    Python then installs no KeyboardInterrupt handler in the child)."""
    import signal
    try:
        prev = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:          # not the main thread: leave it
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, prev)


def check_scheduler(address: str):
    if not address.startswith(("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")):
        raise ConfigError(f"--scheduler: {address!r} is not a scheduler address; write tcp://HOST:PORT")


def check_options(serial: bool = False, scheduler: str | None = None, n_workers: int | None = None):
    """Validate the executor choice without starting anything."""
    if serial and scheduler:
        raise ConfigError("--serial: cannot be combined with --scheduler")
    if scheduler:
        check_scheduler(scheduler)
    if n_workers is not None and n_workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {n_workers}")


def make_executor(serial: bool = False, scheduler: str | None = None, n_workers: int | None = None,
                  dashboard: bool = False) -> Executor:
    """``dashboard``: serve dask's dashboard of a LocalCluster on a free loopback port (needs bokeh)."""
    check_options(serial, scheduler, n_workers)
    if serial:
        return SerialExecutor()
    return DaskExecutor(scheduler=scheduler, n_workers=n_workers, dashboard=dashboard)
