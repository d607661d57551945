"""What every ``gearbox`` command does with its ``--out`` and its errors.

* :func:`check_out` validates ``--out`` before any work (an existing file, a place that cannot be
  written, a non-empty folder where that matters) and removes what a killed run left there;
* :func:`staged_output` collects a command's files in a private folder and moves them into ``--out``
  only when the command succeeded, so an error or an interruption writes nothing;
* :func:`guard` turns every failure into one line on stderr (exit 2 for bad input, 1 for a failure
  of the computation, 130 for Ctrl-C), never a traceback.
"""
from __future__ import annotations

import errno
import os
import shutil
import sys
from contextlib import contextmanager
from pathlib import Path

import typer

from gearbox_base.atomic import remove_stale, staging_dir
from gearbox_base.units import ConfigError

#: exceptions whose message is a one-line statement about the input (exit 2)
_INPUT_ERRORS: tuple = (ConfigError,)


def _click():
    """The click that typer runs on (typer >= 0.2x vendors its own as ``typer._click``)."""
    try:
        from typer import _click as click
    except ImportError:     # older typer: the click package
        import click
    return click


def _exits() -> tuple[tuple, tuple]:
    """(exit and abort exceptions, abort exceptions) of typer and of the click it runs on."""
    import click as external
    ex = [typer.Exit, typer.Abort, external.exceptions.Exit, external.exceptions.Abort]
    ab = [typer.Abort, external.exceptions.Abort]
    inner = _click().exceptions
    for name, lst in (("Exit", ex), ("Abort", ex), ("Abort", ab)):
        if hasattr(inner, name):
            lst.append(getattr(inner, name))
    return tuple(set(ex)), tuple(set(ab))


_PASS_THROUGH, _ABORT = _exits()


def fail(msg: str, code: int = 2):
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def _first_line(e: BaseException) -> str:
    lines = str(e).strip().splitlines()
    return lines[0] if lines else type(e).__name__


def _os_message(e: OSError) -> str:
    where = f" {e.filename!r}" if e.filename else ""
    if e.errno == errno.ENOSPC:
        return (f"no space left on the device of{where}" if where else "no space left on the device of --out") + \
            "; free some space or give --out elsewhere"
    if isinstance(e, FileNotFoundError):
        return f"file not found:{where}"
    if isinstance(e, PermissionError):
        return f"permission denied:{where}"
    return f"cannot access{where}: {e.strerror or _first_line(e)}"


@contextmanager
def guard():
    """Turn input errors into one-line messages (no traceback)."""
    click = _click()

    from ..api import UnstableSystem
    from ..solvers.static import SingularSystemError
    from ..solvers.exact import NotConverged
    try:
        yield
    except _PASS_THROUGH + (click.exceptions.ClickException,):
        raise
    except (ConfigError, UnstableSystem, SingularSystemError) as e:
        fail(_first_line(e))
    except NotConverged as e:
        fail(_first_line(e), 1)
    except KeyboardInterrupt:
        fail("interrupted; nothing was written", 130)
    except MemoryError:
        fail("out of memory; shorten the window ([solver] n_mesh_periods, samples_per_period) or use a machine "
             "with more memory", 1)
    except OSError as e:
        fail(_os_message(e), 2 if isinstance(e, (FileNotFoundError, PermissionError, IsADirectoryError)) else 1)
    except Exception as e:  # noqa: BLE001  (a bug: one line, the traceback on request)
        if os.environ.get("GEARBOX_TRACEBACK"):
            raise
        fail(f"internal error ({type(e).__name__}: {_first_line(e)}); please report it "
             "(GEARBOX_TRACEBACK=1 shows the traceback)", 1)


def _nearest_existing(p: Path) -> Path:
    while not p.exists() and p != p.parent:
        _no_broken_link(p)
        p = p.parent
    return p


def _no_broken_link(p: Path, option: str = "--out") -> None:
    """A one-line error if ``p`` is a symlink that leads nowhere (dangling, or a loop)."""
    if not os.path.lexists(p) or p.exists():
        return
    try:
        os.stat(p)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise ConfigError(f"{option}: {str(p)!r} is a symlink loop; give a directory") from None
        if p.is_symlink():
            raise ConfigError(f"{option}: {str(p)!r} is a symlink to {os.readlink(p)!r}, which does not exist; give "
                              "a directory (or create the target)") from None


def _writable(d: Path) -> str | None:
    """None if a folder can be created in ``d`` (tried: permissions, read-only and pseudo file systems),
    else the reason."""
    if not os.access(d, os.W_OK | os.X_OK):
        return "is not writable"
    st = d.stat()
    try:
        staging_dir(d).rmdir()
    except OSError as e:
        return f"is not writable ({e.strerror or type(e).__name__})"
    try:                        # the probe leaves no trace, not even a new modification time
        os.utime(d, ns=(st.st_atime_ns, st.st_mtime_ns))
    except OSError:
        pass
    return None


def check_out(out, store: bool = False, marker: str | None = None) -> Path:
    """Validate ``--out`` before any work and remove stale temporaries of killed runs in and beside it.

    ``store``: the folder is a store that a run fills (a sweep): an existing non-empty folder must
    hold ``marker`` (it is then resumed), anything else is refused."""
    out = Path(out)
    if not str(out).strip():
        raise ConfigError("--out: empty; give a directory")
    _no_broken_link(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out: {str(out)!r} is a file, not a directory; give a directory (or remove the file)")
    if out.is_dir():
        why = _writable(out)
        if why:
            raise ConfigError(f"--out: {str(out)!r} {why}")
    else:
        anc = _nearest_existing(out.absolute().parent)
        if not anc.is_dir():
            raise ConfigError(f"--out: cannot create {str(out)!r}: {str(anc)!r} is a file")
        why = _writable(anc)
        if why:
            raise ConfigError(f"--out: cannot create {str(out)!r}: {str(anc)!r} {why}")
    remove_stale(out.absolute().parent, out)
    if store and marker and out.is_dir() and any(out.iterdir()) and not (out / marker).exists():
        raise ConfigError(f"--out: {str(out)!r} is not empty and holds no sweep (no {marker}); "
                          "give a new or empty directory, or the directory of the sweep to resume")
    return out


@contextmanager
def staged_output(out):
    """Yield a private folder; move its files into ``out`` only if the block succeeds.

    The folder lies inside ``out`` when that exists (same file system, nothing beside it), else beside
    it; it carries its owner's pid, so the next command removes it if this one is killed."""
    out = Path(out)
    parent = out if out.is_dir() else out.absolute().parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = staging_dir(parent)
    try:
        yield tmp
        out.mkdir(parents=True, exist_ok=True)
        for f in tmp.iterdir():
            target = out / f.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(f, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


_SHOWN: set = set()


def print_warnings() -> None:
    """Show every :class:`~gearbox_base.units.InputWarning` (an implausible value, a number read with grouping
    commas) as one ``warning:`` line on stderr, each message once per command."""
    import warnings

    from gearbox_base.units import InputWarning
    _SHOWN.clear()
    warnings.simplefilter("always", InputWarning)
    if getattr(warnings.showwarning, "gearbox", False):
        return
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, InputWarning):
            return previous(message, category, filename, lineno, file, line)
        if str(message) not in _SHOWN:
            _SHOWN.add(str(message))
            typer.echo(f"warning: {message}", err=True)

    show.gearbox = True
    warnings.showwarning = show


def _empty_out(args: list) -> str | None:
    """``--out`` (or ``-o``) if it is given an empty value: typer reads ``""`` as the current directory."""
    for a, b in zip(args, args[1:] + [None]):
        if a in ("--out", "-o") and b is not None and not b.strip():
            return a
        if a.startswith("--out=") and not a[6:].strip():
            return "--out"
    return None


def one_line_usage_errors(group_cls):
    """A typer group class whose usage errors (a wrong option, a value click cannot convert) are one line
    ``error: ...`` on stderr with exit code 2, like every other input error."""
    click = _click()

    class OneLineErrors(group_cls):
        def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
            if not standalone_mode:
                return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
            empty = _empty_out(sys.argv[1:] if args is None else list(args))
            if empty:
                typer.echo(f"error: {empty}: empty; give a directory", err=True)
                sys.exit(2)
            try:
                rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
            except click.exceptions.NoArgsIsHelpError as e:
                e.show()
                sys.exit(e.exit_code)
            except click.exceptions.UsageError as e:
                cmd = e.ctx.command_path if e.ctx is not None else "gearbox"
                typer.echo(f"error: {e.format_message().rstrip('.')} (see '{cmd} --help')", err=True)
                sys.exit(2)
            except click.exceptions.ClickException as e:
                e.show()
                sys.exit(e.exit_code)
            except _ABORT:
                typer.echo("error: interrupted; nothing was written", err=True)
                sys.exit(130)
            sys.exit(rv if isinstance(rv, int) else 0)

    return OneLineErrors
