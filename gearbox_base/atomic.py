"""Atomic file output: write to a temporary file beside the target, then rename.

A crash or an error never leaves a half-written result; the temporary file is removed.  A
``kill -9`` cannot run that clean-up, so every temporary name carries its owner (``<pid>@<host>``):
:func:`remove_stale` deletes those whose process is gone, and the commands call it on the folders
they write to.  Finished files get the permissions of an ordinary ``open`` (0666 less the umask),
not ``mkstemp``'s private 0600.
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

__all__ = ["UNTAGGED_STALE_S", "TAGGED_STALE_S", "STAGING_PREFIX", "owner_tag", "file_mode", "dir_mode", "temp_file",
           "staging_dir", "atomic_output", "atomic_write_text", "owner_alive", "is_stale", "remove_stale"]

# untagged temporaries (written by versions before the owner tag) are stale after this long
UNTAGGED_STALE_S = 600.0
# a tagged one whose pid is alive is still stale after this long (the pid was reused)
TAGGED_STALE_S = 24 * 3600.0
STAGING_PREFIX = ".gearbox-"
_TAG = re.compile(r"[.-](?P<pid>\d+)@(?P<host>[A-Za-z0-9_]+)-")


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname().split(".")[0]) or "host"


def owner_tag() -> str:
    """``<pid>@<host>``: who owns a temporary file or folder."""
    return f"{os.getpid()}@{_host()}"


def file_mode() -> int:
    """0666 less the process umask (what ``open(path, "w")`` would give)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def dir_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o777 & ~mask


def temp_file(directory, name: str, suffix: str = ".tmp") -> str:
    """An empty temporary file in ``directory`` named after ``name`` and its owner; usual permissions."""
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{name}.{owner_tag()}-", suffix=suffix)
    os.close(fd)
    os.chmod(tmp, file_mode())
    return tmp


def staging_dir(parent) -> Path:
    """A private folder in ``parent`` for a command's outputs (removed by :func:`remove_stale` once its
    owner is gone)."""
    return Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{owner_tag()}-", dir=parent))


@contextmanager
def atomic_output(path, suffix: str = ".tmp"):
    """Yield a temporary path; on success it replaces ``path``.  ``suffix`` must keep the extension
    a writer insists on (``np.savez`` appends ``.npz`` otherwise)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_file(path.parent, path.name, suffix)
    try:
        yield tmp
        if os.path.exists(tmp):
            os.chmod(tmp, file_mode())     # writers that recreate the file (h5py) bring their own mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def atomic_write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (fsync'ed before the rename)."""
    path = Path(path)
    with atomic_output(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return path


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:      # someone else's live process
        return True
    return True


def owner_alive(tag: str, age_s: float) -> bool:
    """Whether the owner ``<pid>@<host>`` of something ``age_s`` seconds old may still be running."""
    pid, _, host = tag.partition("@")
    if not pid.isdigit() or not host:
        return False
    if age_s > TAGGED_STALE_S:
        return False
    return host != _host() or _alive(int(pid))   # another machine: trusted until it is too old


def is_stale(p: Path, now: float | None = None) -> bool:
    """Whether temporary ``p`` (a staging folder or an atomic temporary) belongs to no running process."""
    try:
        age = (now or time.time()) - p.lstat().st_mtime
    except FileNotFoundError:
        return False
    m = _TAG.search(p.name)
    if m is None:
        return age > UNTAGGED_STALE_S
    if m["host"] != _host():       # another machine on a shared folder: by age only
        return age > TAGGED_STALE_S
    return not _alive(int(m["pid"])) or age > TAGGED_STALE_S


def _is_temporary(p: Path, legacy: bool) -> bool:
    if p.name.startswith(STAGING_PREFIX):
        return p.is_dir()
    if ".tmp" not in p.name or not p.is_file():
        return False
    # atomic temporaries ".<name>.<pid>@<host>-XXXX<suffix>"; untagged ones (older versions) only where
    # every file is ours (a sweep store), never in a user's folder
    return (p.name.startswith(".") and _TAG.search(p.name) is not None) or legacy


def remove_stale(*directories, legacy: bool = False) -> list[Path]:
    """Delete the staging folders and atomic temporaries in ``directories`` whose owner is gone
    (``legacy``: also untagged ``*.tmp`` files, for folders that hold nothing but this program's output)."""
    removed = []
    now = time.time()
    for d in directories:
        d = Path(d)
        if not d.is_dir():
            continue
        try:
            entries = list(d.iterdir())
        except OSError:
            continue
        for p in entries:
            if not _is_temporary(p, legacy) or not is_stale(p, now):
                continue
            try:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
            except OSError:
                continue            # not ours to remove (permissions) or removed meanwhile
            removed.append(p)
    return removed
