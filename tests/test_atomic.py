"""Atomic outputs: the usual permissions, owner-tagged temporaries, and what a killed run leaves is
removed by the next one."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from gearbox_base.atomic import atomic_output, atomic_write_text, owner_tag, remove_stale, staging_dir
from mbs.cli import app

ROOT = Path(__file__).resolve().parents[1]
RIGID = '[case]\nmodel = "rigid"\n[bearings]\ntheory = "short"\n[solver]\nn_mesh_periods = 400\n'


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _tag(pid: int) -> str:
    return f"{pid}@{owner_tag().split('@')[1]}"


def test_outputs_get_the_umask_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.json", "{}")
        with atomic_output(tmp_path / "b.npz", ".tmp.npz") as tmp:
            Path(tmp).write_bytes(b"x")
        os.umask(0o002)
        atomic_write_text(tmp_path / "c.json", "{}")
    finally:
        os.umask(old)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.npz").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "c.json").stat().st_mode & 0o777 == 0o664
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.npz", "c.json"]


def test_stale_temporaries_are_removed_live_ones_kept(tmp_path):
    dead = _tag(_dead_pid())
    stale_dir = tmp_path / f".gearbox-{dead}-abc"
    stale_file = tmp_path / f".results.nc.{dead}-xyz.nc.tmp"
    stale_dir.mkdir()
    stale_file.write_bytes(b"half")
    live = staging_dir(tmp_path)                                  # this process: alive
    old_untagged = tmp_path / ".gearbox-q1w2e3"                   # an older version's staging folder
    old_untagged.mkdir()
    os.utime(old_untagged, (time.time() - 3600, time.time() - 3600))
    new_untagged = tmp_path / ".gearbox-r4t5y6"
    new_untagged.mkdir()
    users = tmp_path / ".notes.tmp"                               # not ours: no owner tag
    users.write_text("keep")
    removed = remove_stale(tmp_path)
    assert sorted(p.name for p in removed) == sorted([stale_dir.name, stale_file.name, old_untagged.name])
    assert live.is_dir() and new_untagged.is_dir() and users.is_file()
    assert remove_stale(tmp_path, legacy=True) == []        # legacy (a store): untagged .tmp files once old
    os.utime(users, (time.time() - 3600, time.time() - 3600))
    assert remove_stale(tmp_path, legacy=True) == [users]


def test_kill_9_while_writing_leaves_only_what_the_next_run_removes(tmp_path):
    """SIGKILL `gearbox run` while its staging folder exists; the next command on that --out removes it."""
    (tmp_path / "c.toml").write_text(RIGID)
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    proc = subprocess.Popen([sys.executable, "-c", "from mbs.cli import app; app()", "run", "c.toml", "--out", "out"],
                            cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    staged = []
    while not staged and proc.poll() is None and time.time() - t0 < 120:
        staged = [d for d in tmp_path.glob(".gearbox-*") if (d / "summary.json").exists()]   # while writing
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert staged, "the run ended before its staging folder was seen"
    assert staged[0].exists() and not (tmp_path / "out" / "summary.json").exists()
    r = CliRunner().invoke(app, ["check", str(tmp_path / "c.toml"), "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert not list(tmp_path.glob(".gearbox-*")) and not list((tmp_path / "out").glob(".*"))
