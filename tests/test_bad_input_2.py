"""Bad input, second round (issue 24): silently wrong values, runaways and late errors, each a one-line
error naming the field, file or variable, exit code 2, no traceback, nothing written -- also not in the
current directory (the commands run from an empty folder) -- and, for the runaways, refused by their
budget before any work (the test would time out otherwise).

Each kind is (id, argv, token, env): ``argv`` as in ``tests/test_bad_input.py`` (``{in}`` the folder of
inputs, ``{out}`` the --out; a first item ``"cfg:..."`` runs ``gearbox run`` on that config laid over the
rigid case), ``env`` the environment variables of the kind.
"""
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs.cli import app
from test_bad_input import RIGID, _case_arrays, _on_rigid

ROOT = Path(__file__).resolve().parents[1]
CFG = "cfg:"

CONFIG_KINDS = [
    ("decimal comma", '[differential]\nface_width = "120,5 mm"', "differential.face_width: '120,5 mm': write 120.5 mm"),
    ("decimal comma, small", '[encased]\nmodule = "2,5 mm"', "encased.module: '2,5 mm': write 2.5 mm"),
    ("decimal comma shows the other reading", '[differential]\nface_width = "120,5 mm"', "it would be 1205 mm"),
    ("one comma of three digits is ambiguous", '[operating]\ninput_torque = "3,183 N*m"',
     "operating.input_torque: '3,183 N*m' is ambiguous: write 3.183 N*m (decimal comma) or 3183 N*m"),
    ("comma in a bare number string", '[mesh]\ndamping_ratio = "0,07"', "mesh.damping_ratio: '0,07': write 0.07"),
    ("commas neither decimal nor grouping", '[operating]\ninput_torque = "3,18,3 N*m"', "operating.input_torque"),
    ("infinity as a string", '[operating]\ninput_torque = "inf N*m"', "operating.input_torque"),
    ("case file not positive semi-definite", '[case]\nmodel = "reduced"\nfile = "{in}/npd_case.npz"',
     "npd_case.npz matrix 'K' is not positive semi-definite"),
    ("case file mass not positive definite", '[case]\nmodel = "reduced"\nfile = "{in}/m_zero_case.npz"',
     "m_zero_case.npz matrix 'M' is not positive definite"),
    ("case file not symmetric", '[case]\nmodel = "reduced"\nfile = "{in}/asym_case.npz"', "'C' is not symmetric"),
    ("case file arrays larger than their names", '[case]\nmodel = "reduced"\nfile = "{in}/big_case.npz"',
     "big_case.npz array 'M' has shape (10000, 10000) (read from its header), expected (44, 44)"),
    ("case file beyond memory", '[case]\nmodel = "reduced"\nfile = "{in}/huge_case.npz"',
     "huge_case.npz holds 12000 DOFs whose arrays take 3.5 GB once loaded"),
    ("case file a dangling symlink", '[case]\nmodel = "reduced"\nfile = "{in}/dangling.npz"',
     "case.file: '{in}/dangling.npz' is a symlink to"),
]

CLI_KINDS = [
    # files that are not regular files
    ("config is a FIFO", ["run", "{in}/fifo.toml", "--out", "{out}"], "config: '{in}/fifo.toml' is a FIFO", {}),
    ("config is a symlink loop", ["run", "{in}/loop.toml", "--out", "{out}"], "is a symlink loop", {}),
    ("config is a dangling symlink", ["check", "{in}/dangling.toml", "--out", "{out}"],
     "config: '{in}/dangling.toml' is a symlink to", {}),
    ("sweep is a FIFO", ["sweep", "{in}/fifo.toml", "--out", "{out}", "--serial"], "sweep: '{in}/fifo.toml' is a FIFO", {}),
    ("mesh is a symlink loop", ["reduce", "{in}/loop.msh", "--out", "{out}"], "source: '{in}/loop.msh' is a symlink loop",
     {}),
    # --out
    ("out empty", ["run", "{in}/rigid.toml", "--out", ""], "--out: empty", {}),
    ("out= empty", ["check", "{in}/rigid.toml", "--out="], "--out: empty", {}),
    ("out -o empty", ["modes", "{in}/rigid.toml", "-o", ""], "-o: empty", {}),
    ("out a dangling symlink", ["run", "{in}/rigid.toml", "--out", "{in}/dangling_out"],
     "--out: '{in}/dangling_out' is a symlink to", {}),
    ("out a symlink loop", ["check", "{in}/rigid.toml", "--out", "{in}/loop_out"], "is a symlink loop", {}),
    ("out under a symlink loop", ["modes", "{in}/rigid.toml", "--out", "{in}/loop_out/sub"], "is a symlink loop", {}),
    ("montecarlo out a dangling symlink", ["montecarlo", "{in}/mc.toml", "--out", "{in}/dangling_out", "--serial"],
     "--out: '{in}/dangling_out' is a symlink to", {}),
    ("optimize out a symlink loop", ["optimize", "{in}/opt.toml", "--out", "{in}/loop_out", "--serial"],
     "is a symlink loop", {}),
    ("sweep out empty", ["sweep", "{in}/sweep_ok.toml", "--out", "", "--serial"], "--out: empty", {}),
    # environment variables
    ("memory limit NaN", ["run", "{in}/rigid.toml", "--out", "{out}"],
     "GEARBOX_MEMORY_LIMIT_GB: must be a finite number > 0 GB, got 'nan'", {"GEARBOX_MEMORY_LIMIT_GB": "nan"}),
    ("memory limit infinite", ["run", "{in}/rigid.toml", "--out", "{out}"], "GEARBOX_MEMORY_LIMIT_GB",
     {"GEARBOX_MEMORY_LIMIT_GB": "inf"}),
    ("memory limit decimal comma", ["run", "{in}/rigid.toml", "--out", "{out}"],
     "GEARBOX_MEMORY_LIMIT_GB: '1,5': write 1.5", {"GEARBOX_MEMORY_LIMIT_GB": "1,5"}),
    ("memory limit negative", ["info", "{in}/rigid.toml"], "GEARBOX_MEMORY_LIMIT_GB: '-3' is out of range",
     {"GEARBOX_MEMORY_LIMIT_GB": "-3"}),
    ("progress interval not a number", ["run", "{in}/rigid.toml", "--out", "{out}"],
     "GEARBOX_PROGRESS_INTERVAL: cannot read 'abc' as a number", {"GEARBOX_PROGRESS_INTERVAL": "abc"}),
    ("progress interval negative", ["check", "{in}/rigid.toml", "--out", "{out}"], "GEARBOX_PROGRESS_INTERVAL",
     {"GEARBOX_PROGRESS_INTERVAL": "-5"}),
    ("threads not a number", ["run", "{in}/rigid.toml", "--out", "{out}"], "GEARBOX_THREADS", {"GEARBOX_THREADS": "two"}),
    ("factor precision before meshing", ["reduce", "--mesh-size", "60 mm", "--out", "{out}"],
     "REDUCED_CASE_FACTOR_PRECISION: 'half' is not allowed; choose auto, single or double",
     {"REDUCED_CASE_FACTOR_PRECISION": "half"}),
    ("out-of-core mode", ["reduce", "--out", "{out}"], "REDUCED_CASE_OUT_OF_CORE: 'sometimes' is not allowed",
     {"REDUCED_CASE_OUT_OF_CORE": "sometimes"}),
    ("factor memory NaN", ["reduce", "--out", "{out}"], "REDUCED_CASE_FACTOR_MEMORY_GB",
     {"REDUCED_CASE_FACTOR_MEMORY_GB": "nan"}),
    ("sparse solver", ["run", "--out", "{out}"], "REDUCED_CASE_SOLVER: 'umfpack' is not allowed",
     {"REDUCED_CASE_SOLVER": "umfpack"}),
    ("cache is a file", ["run", "{in}/rigid.toml", "--out", "{out}"],
     "MARINE_GEARBOX_CACHE: '{in}/rigid.txt' is a file, not a folder", {"MARINE_GEARBOX_CACHE": "{in}/rigid.txt"}),
    ("cache is a dangling symlink", ["cache", "list"], "MARINE_GEARBOX_CACHE: '{in}/dangling_out' is a symlink to",
     {"MARINE_GEARBOX_CACHE": "{in}/dangling_out"}),
    # quantities on the command line: the same strict reader
    ("mesh size decimal comma", ["reduce", "--mesh-size", "2,5 mm", "--out", "{out}"], "--mesh-size: '2,5 mm': write 2.5 mm",
     {}),
    ("k radial NaN", ["reduce", "--k-radial", "nan", "--out", "{out}"], "--k-radial: must be a finite number in N/µm", {}),
    ("k radial bare N/m is now N/µm", ["reduce", "--k-radial", "7.3e6", "--out", "{out}"],
     "--k-radial: 7.3e+06 N/µm is out of range, allowed (0, 1e+06] N/µm", {}),
    ("c radial decimal comma", ["reduce", "--c-radial", "6,6e5", "--out", "{out}"], "--c-radial", {}),
    ("settle decimal comma", ["transient", "{in}/rigid.toml", "--settle", "0,5", "--out", "{out}"],
     "--settle: '0,5': write 0.5", {}),
    ("runup NaN", ["transient", "{in}/rigid.toml", "--runup", "nan", "--out", "{out}"], "--runup", {}),
    ("speeds infinite", ["campbell", "{in}/rigid.toml", "--speeds", "100,inf", "--out", "{out}"], "--speeds", {}),
    ("stiffness NaN in a range", ["isolator-map", "--stiffness", "nan:800:3", "--out", "{out}"], "--stiffness", {}),
    ("cache age infinite", ["cache", "clear", "--older-than", "inf"], "--older-than", {}),
    # runaways, refused by their budgets
    ("mesh size of a micrometre", ["reduce", "--mesh-size", "1 um", "--out", "{out}"],
     "mesh_size (--mesh-size): 1e-06 m gives at least", {}),
    ("mesh size beyond the memory", ["reduce", "--mesh-size", "12 mm", "--out", "{out}"],
     "(estimated from the solid volume, before meshing)", {"GEARBOX_MEMORY_LIMIT_GB": "2"}),
    ("montecarlo 1e12 samples", ["montecarlo", "{in}/mc.toml", "--samples", "1000000000000", "--out", "{out}", "--serial"],
     "--samples / montecarlo.samples: 1000000000000 samples", {}),
    ("montecarlo samples beyond the disk", ["montecarlo", "{in}/mc.toml", "--samples", "100000000000", "--out", "{out}",
                                            "--serial"], "--out: samples.nc and the chunks kept for a resume",
     {"GEARBOX_MEMORY_LIMIT_GB": "1e6"}),
    ("sweep of a 1000 x 1000 grid", ["sweep", "{in}/sweep_grid.toml", "--out", "{out}", "--serial"],
     "sweep: 1000000 cases (1000 × 1000) exceed the limit of 100000", {}),
    ("sweep status of a 1000 x 1000 grid", ["sweep", "{in}/sweep_grid.toml", "--status", "--out", "{out}"],
     "exceed the limit of 100000", {}),
    ("sweep sample above the expansion", ["sweep", "{in}/sweep_sample.toml", "--out", "{out}", "--serial"],
     "sweep.sample: 50 cases asked for, the expansion has only 2", {}),
    ("montecarlo seed of 2**64", ["montecarlo", "{in}/mc.toml", "--seed", str(2 ** 64), "--out", "{out}", "--serial"],
     "--seed: expected an integer in [0, 2**64 - 1", {}),
    ("montecarlo study seed of 2**64", ["montecarlo", "{in}/mc_seed.toml", "--out", "{out}", "--serial"],
     "montecarlo.seed: expected an integer in [0, 2**64 - 1", {}),
    ("sweep seed of 2**64", ["sweep", "{in}/sweep_seed.toml", "--out", "{out}", "--serial"], "sweep.seed", {}),
    ("optimize seed of 2**32", ["optimize", "{in}/opt_seed.toml", "--out", "{out}", "--serial"],
     "optimize.seed: expected an integer in [0, 2**32 - 1", {}),
    # meshes with a degenerate element
    ("mesh npz with a degenerate element", ["reduce", "{in}/degenerate.npz", "--out", "{out}"],
     "mesh: degenerate.npz volume 'inner' has 1 inverted or degenerate elements of 2", {}),
    ("inp with a flat Tet4", ["reduce", "{in}/flat.inp", "--out", "{out}"], "mesh: flat.inp has 1 inverted or degenerate", {}),
]

MC = """[montecarlo]
samples = 100
chunk = 50
[config]
solver.n_mesh_periods = 20
bearings.theory = "short"
[errors.eccentricity]
gears = ["s1"]
amplitude = { distribution = "uniform", low = "0 um", high = "1 tol" }
"""
OPT = """[optimize]
population = 4
generations = 1
[variables]
"case.n_isolators" = { low = 3, high = 18 }
[objectives]
foundation = true
"""
SWEEP_OK = '[config]\ncase.model = "rigid"\nsolver.n_mesh_periods = 10\n[parameters]\n"case.n_isolators" = [3, 6]\n'


def _tree(d: Path) -> dict:
    """Every entry under ``d`` with its size and time, the links themselves (some lead nowhere)."""
    return {str(p.relative_to(d)): (p.lstat().st_size, p.lstat().st_mtime_ns) for p in d.rglob("*")}


def _links(d: Path):
    os.mkfifo(d / "fifo.toml")
    for a, b in (("loop.toml", "loop2.toml"), ("loop.msh", "loop2.msh"), ("loop_out", "loop_out2")):
        os.symlink(d / b, d / a)
        os.symlink(d / a, d / b)
    for name in ("dangling.toml", "dangling.npz", "dangling_out"):
        os.symlink(d / "nowhere", d / name)


def _case_files(d: Path):
    for name, change in (("npd_case", lambda a: a["K"].__setitem__((5, 5), -1e9)),
                         ("m_zero_case", lambda a: a["M"].__setitem__((3, 3), 0.0)),
                         ("asym_case", lambda a: a["C"].__setitem__((0, 1), 5e2))):
        arrays = {k: v.copy() for k, v in _case_arrays().items()}
        change(arrays)
        np.savez(d / f"{name}.npz", **arrays)
    big = {k: v for k, v in _case_arrays().items() if k != "M"}
    _npz(d / "big_case.npz", big, {"M": ((10000, 10000), 10000)})   # 0.78 MB on disk, 800 MB loaded
    n = 12000                        # 3 × 1.15 GB once loaded: only the headers are written, no data
    names = np.array([f"{m}.{x}" for m in ("in", "out", "m1") for x in "YZ"] + [f"mode_{k}" for k in range(n - 6)])
    _npz(d / "huge_case.npz", {"dof_names": names}, {k: ((n, n), 0) for k in "MKC"})


def _npz(path: Path, arrays: dict, zeros: dict):
    """An .npz of ``arrays`` and, streamed without holding them, float64 arrays of zeros: name -> (shape, rows of
    data actually written)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for k, a in arrays.items():
            with z.open(f"{k}.npy", "w") as f:
                np.lib.format.write_array(f, a)
        for k, (shape, rows) in zeros.items():
            with z.open(f"{k}.npy", "w", force_zip64=True) as f:
                np.lib.format.write_array_header_1_0(f, {"descr": "<f8", "fortran_order": False, "shape": shape})
                row = bytes(8 * shape[1])
                for _ in range(rows):
                    f.write(row)


def _write_inputs(d: Path):
    (d / "rigid.toml").write_text(RIGID)
    (d / "rigid.txt").write_text(RIGID)
    _links(d)
    _case_files(d)
    (d / "mc.toml").write_text(MC)
    (d / "mc_seed.toml").write_text(MC.replace("chunk = 50", f"chunk = 50\nseed = {2 ** 64}"))
    (d / "opt.toml").write_text(OPT)
    (d / "opt_seed.toml").write_text(OPT.replace("generations = 1", f"generations = 1\nseed = {2 ** 32}"))
    (d / "sweep_ok.toml").write_text(SWEEP_OK)
    (d / "sweep_seed.toml").write_text(f"[sweep]\nseed = {2 ** 64}\n" + SWEEP_OK)
    (d / "sweep_sample.toml").write_text("[sweep]\nsample = 50\n" + SWEEP_OK)
    (d / "sweep_grid.toml").write_text('[config]\ncase.model = "rigid"\n[parameters]\n'
                                       '"case.isolator_stiffness" = { start = "10 N/um", stop = "800 N/um", num = 1000 }\n'
                                       '"case.isolator_damping" = { start = "1e4 N*s/m", stop = "1e6 N*s/m", num = 1000 }\n')
    nodes = np.random.default_rng(0).random((8, 3))
    nodes[3] = nodes[0]                                       # element 0 has two corners at one place
    nodes[4:] = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]  # element 1 a good one
    np.savez(d / "degenerate.npz", nodes=nodes, **{"vol:inner": np.array([[0, 1, 2, 3], [4, 5, 6, 7]])})
    (d / "flat.inp").write_text("*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 1, 1, 0\n"
                                "*ELEMENT, TYPE=C3D4, ELSET=inner\n1, 1, 2, 3, 4\n")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_inputs_2")
    _write_inputs(d)
    return d


KINDS = [(k, [CFG + text], token, {}) for k, text, token in CONFIG_KINDS] + CLI_KINDS


def test_every_kind_is_named_once():
    assert len({k for k, *_ in KINDS}) == len(KINDS) >= 60


@pytest.mark.timeout(120)
@pytest.mark.parametrize("kind, argv, token, env", KINDS, ids=[k for k, *_ in KINDS])
def test_bad_input_gives_one_line_error_and_writes_nothing(tmp_path, inputs, monkeypatch, kind, argv, token, env):
    monkeypatch.setenv("GEARBOX_MEMORY_LIMIT_GB", "4")       # the memory refusals must not depend on the machine
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))
    for k, v in env.items():
        monkeypatch.setenv(k, v.replace("{in}", str(inputs)))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)                  # a command that writes into the current directory is caught too
    out = work / "out"
    if argv[0].startswith(CFG):
        cfg = work / "bad.toml"
        cfg.write_text(_on_rigid(argv[0][len(CFG):].replace("{in}", str(inputs))))
        argv = ["run", str(cfg), "--out", str(out)]
    argv = [a.replace("{in}", str(inputs)).replace("{out}", str(out)) for a in argv]
    token = token.replace("{in}", str(inputs))
    before_in, before_work = _tree(inputs), _tree(work)
    r = CliRunner().invoke(app, argv)
    assert r.exit_code == 2, (r.exit_code, r.output)
    assert "Traceback" not in r.output and r.stdout == "", r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ") and token in lines[0], lines[0]
    assert _tree(work) == before_work, "something was written in or beside --out, or in the current directory"
    assert _tree(inputs) == before_in, "an input folder was changed"


def test_thousands_grouping_is_accepted_and_said(tmp_path):
    """'1,000,000 N/m' (two commas in groups of three: no decimal reading) is 1e6 N/m, with one warning line."""
    cfg = tmp_path / "grouped.toml"
    cfg.write_text('[case]\nisolator_stiffness = "1,000,000 N/m"\n')
    r = CliRunner().invoke(app, ["info", str(cfg), "--no-derived"])
    assert r.exit_code == 0, r.output
    warns = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert warns == ["warning: case.isolator_stiffness: '1,000,000 N/m' read as 1000000 N/m (the commas taken as "
                     "thousands separators)"]
    from mbs.model.config import load
    assert load(cfg).case.isolator_stiffness == 1e6


def test_a_bare_isolator_stiffness_is_the_same_unit_in_every_option():
    """N/µm in reduce --k-radial as in isolator-map --stiffness, and both help texts say so."""
    from mbs.cli.parse import ISOLATOR_STIFFNESS, parse_quantity, parse_values
    from mbs.cli.reduce import K_RADIAL
    assert parse_quantity("350", K_RADIAL) == parse_values("350", ISOLATOR_STIFFNESS)[0] == 350e6
    assert parse_quantity("350 N/um", K_RADIAL) == 350e6 and parse_quantity("3.5e8 N/m", K_RADIAL) == 350e6
    for cmd, opt in (("reduce", "--k-radial"), ("isolator-map", "--stiffness")):
        text = " ".join(CliRunner().invoke(app, [cmd, "--help"], terminal_width=300).output.split())
        assert opt in text and ("N/µm" in text.split(opt, 1)[1][:220] or "N/um" in text.split(opt, 1)[1][:220]), text


def test_case_file_is_resolved_against_the_config_that_names_it(tmp_path, monkeypatch):
    """case.file = "case.npz" in cfg/gearbox.toml is cfg/case.npz, whatever the current directory."""
    (tmp_path / "cfg").mkdir()
    np.savez(tmp_path / "cfg" / "case.npz", **_case_arrays())
    (tmp_path / "cfg" / "gearbox.toml").write_text('[case]\nmodel = "reduced"\nfile = "case.npz"\n')
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    from mbs import api
    from mbs.model.config import load
    cfg = load(Path("..") / "cfg" / "gearbox.toml")
    assert Path(cfg.case.file) == (tmp_path / "cfg" / "case.npz").absolute()
    assert api.load_case(cfg).n_dof == 44
    (tmp_path / "sw").mkdir()                 # and in a sweep file, against the sweep file
    np.savez(tmp_path / "sw" / "case.npz", **_case_arrays())
    (tmp_path / "sw" / "s.toml").write_text('[config.case]\nmodel = "reduced"\nfile = "case.npz"\n'
                                            '[parameters]\n"solver.n_mesh_periods" = [10, 20]\n')
    from mbs.studies.sweep import generate_cases, load_spec
    cases = generate_cases(load_spec(tmp_path / "sw" / "s.toml"))
    assert {c.config["case"]["file"] for c in cases} == {str((tmp_path / "sw" / "case.npz").absolute())}


LOAD_PEAK = """
import resource, sys
from reduced_case.superelement import CaseSuperelement
from gearbox_base.units import ConfigError
try:
    CaseSuperelement.load(sys.argv[1])
except ConfigError as e:
    print(str(e))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024)
"""


def test_case_file_shapes_are_refused_before_loading(inputs):
    """The 0.78 MB case file whose M decompresses to 800 MB is refused from its header: the loader's peak stays
    near an empty interpreter's (was 885 MB)."""
    assert (inputs / "big_case.npz").stat().st_size < 1e6
    p = subprocess.run([sys.executable, "-c", LOAD_PEAK, str(inputs / "big_case.npz")], capture_output=True,
                       text=True, cwd=ROOT, timeout=120)
    assert p.returncode == 0, p.stderr
    message, peak_mb = p.stdout.strip().splitlines()
    assert "(read from its header)" in message
    assert int(peak_mb) < 300, f"the loader took {peak_mb} MB"


def _small_disk(monkeypatch, free_mb: float):
    import shutil
    real = shutil.disk_usage

    def small(path):
        u = real(path)
        return type(u)(u.total, u.total - int(free_mb * 1e6), int(free_mb * 1e6))

    monkeypatch.setattr(shutil, "disk_usage", small)


@pytest.mark.parametrize("argv, free_mb, token", [
    (["sweep", "{in}/sweep_ok.toml", "--serial"], 1, "the store of 2 cases, sweep.nc, summary.json and the figures"),
    (["montecarlo", "{in}/mc.toml", "--serial"], 1, "samples.nc and the chunks kept for a resume (100 samples)"),
    (["optimize", "{in}/opt.toml", "--serial"], 20, "the store of up to 4 designs, 3 design report(s)"),
], ids=["sweep", "montecarlo", "optimize"])
def test_small_disk_is_refused_for_the_studies(tmp_path, inputs, monkeypatch, argv, free_mb, token):
    _small_disk(monkeypatch, free_mb)
    monkeypatch.setenv("GEARBOX_MEMORY_LIMIT_GB", "4")
    out = tmp_path / "out"
    r = CliRunner().invoke(app, [a.replace("{in}", str(inputs)) for a in argv] + ["--out", str(out)])
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: --out: ") and token in lines[0], r.output
    assert f"{free_mb:.1f} MB free" in lines[0] and not out.exists()


@pytest.mark.parametrize("free_mb, shown", [(20, "20.0 MB free"), (2, "2.0 MB free")])
def test_small_disk_is_refused_before_any_work(tmp_path, monkeypatch, free_mb, shown):
    """gearbox run's outputs (results.nc 20.5 MB, 5 figures, the summary: 21.3 MB written, estimated 22.1 MB) do not
    fit on a 20 MB disk: one line before the build, in MB (a 2 MB disk read '0.0 GB')."""
    _small_disk(monkeypatch, free_mb)
    monkeypatch.setenv("GEARBOX_MEMORY_LIMIT_GB", "4")
    cfg = tmp_path / "rigid.toml"
    cfg.write_text(RIGID)
    r = CliRunner().invoke(app, ["run", str(cfg), "--out", str(tmp_path / "out")])
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --out: results.nc, 5 figures and summary.json would take "
                                                   "~22.1 MB") and shown in lines[0], lines
    assert "0.0 GB" not in lines[0] and not (tmp_path / "out").exists()
    r = CliRunner().invoke(app, ["run", str(cfg), "--out", str(tmp_path / "out"), "--no-figures"])
    assert r.exit_code == 2 and "results.nc and summary.json would take ~21.1 MB" in r.stderr


def test_disk_estimate_covers_what_a_run_writes(tmp_path):
    """The estimate of gearbox run is at least what it writes (short window, rigid case: measured, not assumed)."""
    from mbs.cli.budget import FIGURE_B, RUN_FIGURES, SUMMARY_B, results_bytes, samples
    from mbs.model.config import loads
    text = RIGID + "[solver]\nn_mesh_periods = 40\n"
    cfg = tmp_path / "short.toml"
    cfg.write_text(text)
    r = CliRunner().invoke(app, ["run", str(cfg), "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    written = sum(p.stat().st_size for p in (tmp_path / "out").iterdir())
    n_png = len(list((tmp_path / "out").glob("*.png")))
    assert n_png == RUN_FIGURES
    estimate = results_bytes(samples(loads(text))) + RUN_FIGURES * FIGURE_B + SUMMARY_B
    assert written <= estimate < 2 * written + 1e6
