"""User text files read with one-line errors."""
from __future__ import annotations

import errno
import os
import stat
import tomllib
from pathlib import Path

from .units import ConfigError

__all__ = ["existing_file", "parse_toml", "read_text_file"]


def existing_file(path, field: str, what: str, empty_ok: bool = False) -> Path:
    """``path`` as a Path if it is a file (and not empty unless ``empty_ok``), else a one-line ConfigError
    naming ``field`` and saying what to give (``what``, e.g. "a TOML file")."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{field}: {str(p)!r} is a directory; give {what}")
    if not p.is_file():
        raise ConfigError(f"{field}: {_not_a_file(p)}; give {what}")
    if not empty_ok and p.stat().st_size == 0:
        raise ConfigError(f"{field}: {p.name} is empty; give {what}")
    return p


def _not_a_file(p: Path) -> str:
    """Why ``p``, which is no regular file, cannot be read: missing, a dangling symlink, a symlink loop, a FIFO, a
    device or a socket."""
    try:
        st = os.stat(p)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return f"{str(p)!r} is a symlink loop"
        if p.is_symlink():
            return f"{str(p)!r} is a symlink to {os.readlink(p)!r}, which does not exist"
        if e.errno in (errno.ENOENT, errno.ENOTDIR):
            return f"file {str(p)!r} does not exist"
        return f"cannot access {str(p)!r} ({e.strerror})"
    kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode)
            else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
    return f"{str(p)!r} is {kind}, not a regular file"


def read_text_file(path, field: str, what: str = "a TOML file") -> str:
    """The text of a user file; missing, a directory, unreadable or not UTF-8 is a one-line ConfigError."""
    p = existing_file(path, field, what, empty_ok=True)
    try:
        return p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{field}: {p.name} is not UTF-8 text (byte 0x{e.object[e.start]:02x} at position "
                          f"{e.start}); save it as UTF-8") from None
    except OSError as e:
        raise ConfigError(f"{field}: cannot read {str(p)!r} ({e.strerror or type(e).__name__})") from None


def parse_toml(text: str, field: str) -> dict:
    """``text`` parsed as TOML; bad TOML is a one-line ConfigError ``<field>: not valid TOML (...)``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{field}: not valid TOML ({e})") from None
