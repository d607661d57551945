"""One command at a time on a folder: an exclusive, non-blocking ``flock`` held for a whole run.

The lock is a hidden file ``.gearbox-lock`` in the folder, holding its owner (``pid@host``, the command,
since when) for the message another run gets.  The kernel releases a ``flock`` when its process ends,
also by ``kill -9``, so a killed run never leaves a stale lock: the next run takes it over.
"""
from __future__ import annotations

import fcntl
import json
import os
import time
from contextlib import contextmanager
from pathlib import Path

from .atomic import file_mode, owner_tag
from .units import ConfigError

__all__ = ["LOCK_NAME", "exclusive_run"]

LOCK_NAME = ".gearbox-lock"


def _owner(path: Path) -> str:
    try:
        info = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        return "another process"
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(info.get("since", 0)))
    return f"gearbox {info.get('command', '?')} (pid@host {info.get('owner', '?')}, since {since})"


@contextmanager
def exclusive_run(folder, command: str, option: str = "--out", wait: bool = False):
    """Hold the lock of ``folder`` (created) while the block runs; a one-line :class:`ConfigError` naming
    ``option`` and the running owner if another process holds it (``wait``: wait for it instead)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, file_mode())
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise ConfigError(f"{option}: {_owner(path)} is running on {str(folder)!r}; wait for it to finish "
                              f"(its results will be there) or give another {option}") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps({"owner": owner_tag(), "command": command, "since": time.time()}).encode(), 0)
        yield path
    finally:
        os.close(fd)            # releases the lock
