"""Bad input, every command: one-line error naming the field or file, exit code 2, no traceback, and
nothing created in or beside --out.

Each kind is (id, argv, token): ``argv`` uses ``{in}`` for the folder of malformed inputs and ``{out}``
for the --out of the test (inside an empty folder, which must stay empty); the one error line must
contain ``token``.  A kind whose argv starts with a config text (``"cfg:..."``) runs ``gearbox run``
on that config laid over the rigid case (fast).
"""
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from mbs.cli import app

RIGID = '[case]\nmodel = "rigid"\n'
MAGIC_RIGID = "cfg:"

CONFIG_KINDS = [
    ("negative stiffness", '[case]\nisolator_stiffness = "-5 N/m"', "case.isolator_stiffness"),
    ("zero mass override", '[overrides]\n"mass.s1" = 0', "overrides.mass.s1"),
    ("assembly condition", "[differential]\nn_planets = 4", "differential.n_planets"),
    ("coaxiality", "[differential]\nz_ring = 230", "differential.z_ring"),
    ("unknown key", "[mesh]\ndampingratio = 0.1", "mesh.dampingratio"),
    ("unknown section", "[gearz]\na = 1", "gearz"),
    ("wrong unit", '[operating]\ninput_speed = "3000 N"', "operating.input_speed"),
    ("NaN", "[operating]\ninput_torque = nan", "operating.input_torque"),
    ("isolators above range", "[case]\nn_isolators = 20", "case.n_isolators"),
    ("isolators below range", "[case]\nn_isolators = 2", "case.n_isolators"),
    ("zero module", '[encased]\nmodule = "0 mm"', "encased.module"),
    ("unparseable quantity", '[differential]\nface_width = "wide"', "differential.face_width"),
    ("wrong type", '[differential]\nn_planets = "three"', "differential.n_planets"),
    ("non-integer teeth", "[differential]\nz_sun = 41.5", "differential.z_sun"),
    ("pressure angle range", '[encased]\npressure_angle = "60 deg"', "encased.pressure_angle"),
    ("invalid choice", '[case]\nmodel = "flexible"', "case.model"),
    ("planets overlap", "[encased]\nn_planets = 10", "encased.n_planets"),
    ("invalid TOML", "[case\nmodel = 1", "config"),
    ("unknown override", '[overrides]\n"mass.zz" = "3 kg"', "overrides.mass.zz"),
    ("bearing coefficients incomplete", "[bearing_coefficients.input]\nkxx = 1e8", "bearing_coefficients.input"),
    ("damping ratio above 1", "[mesh]\ndamping_ratio = 1.5", "mesh.damping_ratio"),
    ("temperature range", '[bearings]\noil_temperature = "-50 degC"', "bearings.oil_temperature"),
    ("negative torque", '[operating]\ninput_torque = "-3183 N*m"', "operating.input_torque"),
    ("scalar for a table", "case = 5", "case: expected a table"),
    ("scalar for overrides", "overrides = 3", "overrides: expected a table"),
    ("string for bearing coefficients", 'bearing_coefficients = "stiff"', "bearing_coefficients: expected a table"),
    ("scalar for a nested table", "[floating]\ng1 = 5", "floating.g1"),
    ("title not a string", "title = 5", "title"),
    ("samples below range", "[solver]\nsamples_per_period = 4", "solver.samples_per_period"),
    ("bool as a string", '[coupling]\ncarrier_tilt = "yes"', "coupling.carrier_tilt"),
    ("negative direct bearing coefficient", "".join(f'[bearing_coefficients.input]\n' if k == 'kxx' else ''
                                                     for k in ['kxx']) + "\n".join(
        f'{k} = {"-1e8" if k == "kxx" else "1e8"}' for k in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")),
     "bearing_coefficients.input.kxx"),
    ("lumped stage with compound table", "[lumped_stage]\nn_planets = 3\n[differential]\nz_sun = 41", "lumped_stage"),
    ("moved solver key", '[solver]\ncarrier_bearing_coupling = "paper"', "solver.carrier_bearing_coupling"),
    ("one module for two toothings", "[floating.g1]\nmodules = [2e-3]", "floating.g1.modules"),
    ("isolators with a case file", '[case]\nfile = "{in}/case.npz"\nn_isolators = 6', "case.n_isolators"),
    ("integer given as text", '[case]\nn_isolators = "18"', "case.n_isolators"),
    ("window beyond memory", "[solver]\nn_mesh_periods = 1000000", "[solver] n_mesh_periods"),
    ("case file missing", '[case]\nmodel = "reduced"\nfile = "{in}/none.npz"', "case.file"),
    ("case file is a directory", '[case]\nmodel = "reduced"\nfile = "{in}/adir"', "case.file"),
    ("case file empty", '[case]\nmodel = "reduced"\nfile = "{in}/empty.npz"', "empty.npz is empty"),
    ("case file truncated", '[case]\nmodel = "reduced"\nfile = "{in}/truncated_case.npz"', "truncated_case.npz"),
    ("case file wrong arrays", '[case]\nmodel = "reduced"\nfile = "{in}/wrong.npz"', "wrong.npz has no array"),
    ("case file with NaN", '[case]\nmodel = "reduced"\nfile = "{in}/nan_case.npz"', "NaN"),
    ("case file without masters", '[case]\nmodel = "reduced"\nfile = "{in}/no_masters.npz"', "0 pin bores"),
    ("case file is a mesh", '[case]\nmodel = "reduced"\nfile = "{in}/mesh.npz"', "mesh.npz has no array 'dof_names'"),
    ("case file is one .npy", '[case]\nmodel = "reduced"\nfile = "{in}/single.npz"', "single .npy"),
    ("case file is text", '[case]\nmodel = "reduced"\nfile = "{in}/text.npz"', "not an .npz archive"),
    ("case file with pickled objects", '[case]\nmodel = "reduced"\nfile = "{in}/pickled.npz"', "Python objects"),
]

CLI_KINDS = [
    # configs given as files
    ("config not UTF-8", ["run", "{in}/latin1.toml", "--out", "{out}"], "not UTF-8"),
    ("config is a directory", ["run", "{in}/adir", "--out", "{out}"], "is a directory"),
    ("config missing", ["run", "{in}/none.toml", "--out", "{out}"], "does not exist"),
    ("config of modes invalid", ["modes", "{in}/bad.toml", "--out", "{out}"], "config"),
    ("config of info invalid", ["info", "{in}/scalar.toml"], "case: expected a table"),
    ("config of check not UTF-8", ["check", "{in}/latin1.toml", "--out", "{out}"], "not UTF-8"),
    # --out and global options
    ("out is a file", ["run", "{in}/rigid.toml", "--out", "{in}/rigid.toml"], "--out"),
    ("out under a file", ["modes", "{in}/rigid.toml", "--out", "{in}/rigid.toml/sub"], "--out"),
    ("out not writable", ["check", "{in}/rigid.toml", "--out", "/proc/gearbox/out"], "--out"),
    ("out of transient is a file", ["transient", "{in}/rigid.toml", "--out", "{in}/rigid.toml"], "--out"),
    ("out of reduce is a file", ["reduce", "--out", "{in}/rigid.toml"], "--out"),
    ("unknown option", ["run", "--bogus", "--out", "{out}"], "--bogus"),
    ("threads zero", ["--threads", "0", "run", "--out", "{out}"], "--threads"),
    ("unknown solver", ["run", "{in}/rigid.toml", "--solver", "magic", "--out", "{out}"], "--solver"),
    # modes
    ("modes count zero", ["modes", "{in}/rigid.toml", "--count", "0", "--out", "{out}"], "--count"),
    ("modes count not a number", ["modes", "--count", "x", "--out", "{out}"], "--count"),
    # campbell
    ("speeds not numbers", ["campbell", "--speeds", "a:b:c", "--out", "{out}"], "--speeds"),
    ("speeds two parts", ["campbell", "--speeds", "100:200", "--out", "{out}"], "--speeds"),
    ("speeds count zero", ["campbell", "--speeds", "100:200:0", "--out", "{out}"], "--speeds"),
    ("speeds zero", ["campbell", "--speeds", "0:3000:3", "--out", "{out}"], "--speeds"),
    ("speeds descending", ["campbell", "--speeds", "3000:300:5", "--out", "{out}"], "--speeds"),
    ("speeds repeated", ["campbell", "--speeds", "1000,1000", "--out", "{out}"], "--speeds"),
    ("speeds wrong unit", ["campbell", "--speeds", "3000 N", "--out", "{out}"], "--speeds"),
    ("campbell theory", ["campbell", "--theory", "long", "--out", "{out}"], "--theory"),
    ("campbell modes zero", ["campbell", "--modes", "0", "--out", "{out}"], "--modes"),
    # isolator-map
    ("stiffness not numbers", ["isolator-map", "--stiffness", "a:b:c", "--out", "{out}"], "--stiffness"),
    ("stiffness negative", ["isolator-map", "--stiffness", "-5,10", "--out", "{out}"], "--stiffness"),
    ("stiffness too many", ["isolator-map", "--stiffness", "10:800:5000", "--out", "{out}"], "--stiffness"),
    ("counts below range", ["isolator-map", "--counts", "2:18:5", "--out", "{out}"], "--counts"),
    ("counts not integer", ["isolator-map", "--counts", "3.5", "--out", "{out}"], "--counts"),
    ("isolator map on the rigid case", ["isolator-map", "{in}/rigid.toml", "--out", "{out}"], "case.model"),
    # transient / compare
    ("initial state", ["transient", "{in}/rigid.toml", "--initial", "cold", "--out", "{out}"], "--initial"),
    ("settle not a time", ["transient", "{in}/rigid.toml", "--settle", "soon", "--out", "{out}"], "--settle"),
    ("settle negative", ["transient", "{in}/rigid.toml", "--settle", "-1", "--out", "{out}"], "--settle"),
    ("settle wrong unit", ["transient", "{in}/rigid.toml", "--settle", "5 m", "--out", "{out}"], "--settle"),
    ("periods one", ["transient", "{in}/rigid.toml", "--periods", "1", "--out", "{out}"], "--periods"),
    ("runup negative", ["transient", "{in}/rigid.toml", "--runup", "-1", "--out", "{out}"], "--runup"),
    ("transient window beyond memory", ["transient", "{in}/rigid.toml", "--periods", "900000", "--out", "{out}"],
     "--periods"),
    ("compare reference", ["compare", "{in}/rigid.toml", "--against", "all", "--out", "{out}"], "--against"),
    ("compare periods zero", ["compare", "{in}/rigid.toml", "--periods", "0", "--out", "{out}"], "--periods"),
    # reduce: meshes
    ("mesh npz empty", ["reduce", "{in}/empty.npz", "--out", "{out}"], "empty.npz"),
    ("mesh npz truncated", ["reduce", "{in}/truncated_mesh.npz", "--out", "{out}"], "truncated_mesh.npz"),
    ("mesh npz wrong arrays", ["reduce", "{in}/wrong.npz", "--out", "{out}"], "wrong.npz"),
    ("mesh npz is a case file", ["reduce", "{in}/case.npz", "--out", "{out}"], "reduced-case file"),
    ("mesh npz elements out of range", ["reduce", "{in}/bad_elements.npz", "--out", "{out}"], "bad_elements.npz"),
    ("inp empty", ["reduce", "{in}/empty.inp", "--out", "{out}"], "empty.inp"),
    ("inp truncated", ["reduce", "{in}/truncated.inp", "--out", "{out}"], "truncated.inp"),
    ("inp unknown element type", ["reduce", "{in}/unknown_type.inp", "--out", "{out}"], "element type 'C3D99'"),
    ("inp without nodes", ["reduce", "{in}/blank.inp", "--out", "{out}"], "blank.inp"),
    ("msh empty", ["reduce", "{in}/empty.msh", "--out", "{out}"], "empty.msh"),
    ("msh truncated", ["reduce", "{in}/truncated.msh", "--out", "{out}"], "truncated.msh"),
    ("msh binary garbage", ["reduce", "{in}/garbage.msh", "--out", "{out}"], "garbage.msh"),
    ("mesh is a directory", ["reduce", "{in}/adir", "--out", "{out}"], "is a directory"),
    ("mesh missing", ["reduce", "{in}/none.msh", "--out", "{out}"], "does not exist"),
    ("mesh of unknown type", ["reduce", "{in}/rigid.txt", "--out", "{out}"], "unknown type"),
    # reduce: options and geometry TOMLs
    ("mesh size negative", ["reduce", "--mesh-size", "-1", "--out", "{out}"], "--mesh-size"),
    ("mesh size not a length", ["reduce", "--mesh-size", "2 kg", "--out", "{out}"], "--mesh-size"),
    ("mesh size coarser than the walls", ["reduce", "--mesh-size", "0.5", "--out", "{out}"], "mesh_size"),
    ("cutoff zero", ["reduce", "--cutoff", "0", "--out", "{out}"], "--cutoff"),
    ("cutoff not a frequency", ["reduce", "--cutoff", "fast", "--out", "{out}"], "--cutoff"),
    ("isolator counts below range", ["reduce", "--isolator-counts", "2,3", "--out", "{out}"], "--isolator-counts"),
    ("isolator counts not integers", ["reduce", "--isolator-counts", "3,x", "--out", "{out}"], "--isolator-counts"),
    ("n isolators above range", ["reduce", "--n-isolators", "19", "--out", "{out}"], "--n-isolators"),
    ("n isolators not a seat count", ["reduce", "--isolator-counts", "3,9", "--n-isolators", "6", "--out", "{out}"],
     "--n-isolators"),
    ("k radial negative", ["reduce", "--k-radial", "-3 N/m", "--out", "{out}"], "--k-radial"),
    ("c radial unreadable", ["reduce", "--c-radial", "fast", "--out", "{out}"], "--c-radial"),
    ("geometry TOML not UTF-8", ["reduce", "{in}/latin1.toml", "--out", "{out}"], "not UTF-8"),
    ("geometry TOML invalid", ["reduce", "{in}/bad.toml", "--out", "{out}"], "not valid TOML"),
    ("geometry scalar for a table", ["reduce", "{in}/geometry_scalar.toml", "--out", "{out}"], "geometry"),
    ("geometry negative wall", ["reduce", "{in}/geometry_wall.toml", "--out", "{out}"], "geometry.wall"),
    ("geometry pins as text", ["reduce", "{in}/geometry_pins.toml", "--out", "{out}"], "geometry.n_pins"),
    # sweeps
    ("sweep not UTF-8", ["sweep", "{in}/latin1.toml", "--out", "{out}", "--serial"], "not UTF-8"),
    ("sweep is a directory", ["sweep", "{in}/adir", "--out", "{out}", "--serial"], "is a directory"),
    ("sweep missing", ["sweep", "{in}/none.toml", "--out", "{out}", "--serial"], "does not exist"),
    ("sweep unknown solver", ["sweep", "{in}/sweep_solver.toml", "--out", "{out}", "--serial"], "sweep.solver"),
    ("sweep unknown table", ["sweep", "{in}/sweep_table.toml", "--out", "{out}", "--serial"], "unknown table"),
    ("sweep unknown field", ["sweep", "{in}/sweep_field.toml", "--out", "{out}", "--serial"], "case.n_isolator"),
    ("sweep parameters scalar", ["sweep", "{in}/sweep_params.toml", "--out", "{out}", "--serial"], "parameters"),
    ("sweep range without stop", ["sweep", "{in}/sweep_nostop.toml", "--out", "{out}", "--serial"], "stop"),
    ("sweep log range from zero", ["sweep", "{in}/sweep_log.toml", "--out", "{out}", "--serial"], "log range"),
    ("sweep base missing", ["sweep", "{in}/sweep_base.toml", "--out", "{out}", "--serial"], "sweep.base"),
    ("sweep config scalar table", ["sweep", "{in}/sweep_config.toml", "--out", "{out}", "--serial"], "case"),
    ("sweep zip unequal", ["sweep", "{in}/sweep_zip.toml", "--out", "{out}", "--serial"], "zip"),
    ("sweep empty list", ["sweep", "{in}/sweep_empty.toml", "--out", "{out}", "--serial"], "empty list"),
    ("sweep out holds other files", ["sweep", "{in}/sweep_ok.toml", "--out", "{in}/notastore", "--serial"], "--out"),
    ("sweep serial and scheduler", ["sweep", "{in}/sweep_ok.toml", "--out", "{out}", "--serial", "--scheduler",
                                    "tcp://h:1"], "--serial"),
    ("sweep workers zero", ["sweep", "{in}/sweep_ok.toml", "--out", "{out}", "--workers", "0"], "--workers"),
    ("sweep scheduler address", ["sweep", "{in}/sweep_ok.toml", "--out", "{out}", "--scheduler", "h:8786"],
     "--scheduler"),
    ("sweep window beyond memory", ["sweep", "{in}/sweep_memory.toml", "--out", "{out}", "--serial"], "n_mesh_periods"),
    # design studies and the reproduction
    ("optimize study missing", ["optimize", "{in}/none.toml", "--out", "{out}", "--serial"], "does not exist"),
    ("montecarlo study missing", ["montecarlo", "{in}/none.toml", "--out", "{out}", "--serial"], "does not exist"),
    ("montecarlo zero samples", ["montecarlo", "{in}/none.toml", "--out", "{out}", "--samples", "0"], "--samples"),
    ("reproduce unknown solver", ["reproduce", "--out", "{out}", "--solver", "magic"], "--solver"),
    ("reproduce out is a file", ["reproduce", "--out", "{in}/rigid.toml"], "--out"),
    # cache
    ("cache clear negative age", ["cache", "clear", "--older-than", "-1"], "--older-than"),
]

SWEEP_OK = '[config]\ncase.model = "rigid"\nsolver.n_mesh_periods = 10\n[parameters]\n"case.n_isolators" = [3, 6]\n'


def _case_arrays(n=44, masters=("in", "out", "m1", "m2", "m3", "m4", "m5")):
    names = [f"{m}.{d}" for m in masters for d in ("Y", "Z")]
    names += [f"mode_{k}" for k in range(1, n - len(names) + 1)]
    n = len(names)
    return dict(dof_names=np.array(names), M=np.eye(n), K=np.eye(n) * 1e9, C=np.eye(n) * 1e3,
                master_names=np.array(masters), master_xyz=np.zeros((len(masters), 3)))


def _write_inputs(d: Path):
    (d / "adir").mkdir()
    (d / "rigid.toml").write_text(RIGID)
    (d / "rigid.txt").write_text(RIGID)
    (d / "latin1.toml").write_bytes('[case]\nmodel = "rigid"\ntitle = "Zahnradgetriebe für Schiffe"\n'.encode("latin-1"))
    (d / "bad.toml").write_text("[case\nmodel = 1\n")
    (d / "scalar.toml").write_text("case = 5\n")
    for f in ("empty.npz", "empty.inp", "empty.msh"):
        (d / f).write_bytes(b"")
    np.savez(d / "case.npz", **_case_arrays())
    np.savez(d / "no_masters.npz", **_case_arrays(masters=("in", "out")))
    arrays = _case_arrays()
    arrays["K"] = arrays["K"].copy()
    arrays["K"][3, 3] = np.nan
    np.savez(d / "nan_case.npz", **arrays)
    data = (d / "case.npz").read_bytes()
    (d / "truncated_case.npz").write_bytes(data[: len(data) // 2])
    np.savez(d / "wrong.npz", a=np.zeros(3))
    np.savez(d / "pickled.npz", dof_names=np.array([{"a": 1}], dtype=object), M=np.eye(1), K=np.eye(1), C=np.eye(1))
    np.save(d / "single.npy", np.zeros(3))
    (d / "single.npy").rename(d / "single.npz")
    (d / "text.npz").write_text("not an archive\n")
    nodes = np.random.default_rng(0).random((20, 3))
    np.savez(d / "mesh.npz", nodes=nodes, **{"vol:inner": np.arange(8).reshape(2, 4)})
    (d / "truncated_mesh.npz").write_bytes((d / "mesh.npz").read_bytes()[:300])
    np.savez(d / "bad_elements.npz", nodes=nodes, **{"vol:inner": np.array([[0, 1, 2, 99]])})
    head = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n"
    (d / "truncated.inp").write_text(head + "*ELEMENT, TYPE=C3D4, ELSET=inner\n1, 1, 2, 3, 9\n")
    (d / "unknown_type.inp").write_text(head + "*ELEMENT, TYPE=C3D99, ELSET=inner\n1, 1, 2, 3, 4\n")
    (d / "blank.inp").write_text("\n\n")
    (d / "truncated.msh").write_text("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n")
    (d / "garbage.msh").write_bytes(bytes(range(256)) * 2)
    (d / "geometry_scalar.toml").write_text("geometry = 5\n")
    (d / "geometry_wall.toml").write_text('[geometry]\nwall = "-3 mm"\n')
    (d / "geometry_pins.toml").write_text('[geometry]\nn_pins = "five"\n')
    sweeps = {"sweep_ok": SWEEP_OK,
              "sweep_solver": '[sweep]\nsolver = "magic"\n' + SWEEP_OK,
              "sweep_table": "[sweeps]\na = 1\n" + SWEEP_OK,
              "sweep_field": SWEEP_OK.replace('"case.n_isolators"', '"case.n_isolator"'),
              "sweep_params": "parameters = 5\n",
              "sweep_nostop": '[parameters]\n"operating.input_torque" = { start = "1 kN*m", num = 3 }\n',
              "sweep_log": '[parameters]\n"case.isolator_stiffness" = { start = 0, stop = 1e8, num = 3, scale = "log" }\n',
              "sweep_base": '[sweep]\nbase = "missing.toml"\n' + SWEEP_OK,
              "sweep_config": "[config]\ncase = 5\n[parameters]\n\"operating.input_torque\" = [1000, 2000]\n",
              "sweep_zip": '[sweep]\nmode = "zip"\n' + SWEEP_OK + '"operating.input_torque" = [1000, 2000, 3000]\n',
              "sweep_empty": '[parameters]\n"case.n_isolators" = []\n',
              "sweep_memory": SWEEP_OK.replace("n_mesh_periods = 10", "n_mesh_periods = 1000000")}
    for name, text in sweeps.items():
        (d / f"{name}.toml").write_text(text)
    (d / "notastore").mkdir()
    (d / "notastore" / "thesis.tex").write_text("mine\n")


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_inputs")
    _write_inputs(d)
    return d


def _on_rigid(text: str) -> str:
    """The config laid over the rigid case (top-level keys first; a text that sets the case keeps its own)."""
    if text.startswith(("[case]", "case =")):
        return text
    return RIGID + text if text.startswith("[") else text + "\n" + RIGID


def _tree(d: Path) -> dict:
    return {str(p.relative_to(d)): (p.stat().st_size, p.stat().st_mtime_ns) for p in d.rglob("*")}


KINDS = [(k, [MAGIC_RIGID + text], token) for k, text, token in CONFIG_KINDS] + CLI_KINDS


def test_at_least_sixty_kinds():
    assert len({k for k, _, _ in KINDS}) == len(KINDS) >= 60


@pytest.mark.parametrize("kind, argv, token", KINDS, ids=[k for k, _, _ in KINDS])
def test_bad_input_gives_one_line_error_and_writes_nothing(tmp_path, inputs, monkeypatch, kind, argv, token):
    # the memory refusals must not depend on the machine running the tests
    monkeypatch.setenv("GEARBOX_MEMORY_LIMIT_GB", "4")
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))
    work = tmp_path / "work"
    work.mkdir()
    out = work / "out"
    if argv[0].startswith(MAGIC_RIGID):
        text = argv[0][len(MAGIC_RIGID):].replace("{in}", str(inputs))
        cfg = work / "bad.toml"
        cfg.write_text(_on_rigid(text))
        argv = ["run", str(cfg), "--out", str(out)]
    argv = [a.replace("{in}", str(inputs)).replace("{out}", str(out)) for a in argv]
    before_in, before_work = _tree(inputs), _tree(work)
    r = CliRunner().invoke(app, argv)
    assert r.exit_code == 2, (r.exit_code, r.output)
    assert "Traceback" not in r.output and r.stdout == "", r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ") and token in lines[0], lines[0]
    assert _tree(work) == before_work, "something was written in or beside --out"
    assert _tree(inputs) == before_in, "an input folder was changed"


def test_implausible_value_is_accepted_with_a_warning(tmp_path):
    """An isolator stiffness beyond 1e10 N/m is allowed (up to 1e12) but named with its plausible range."""
    cfg = tmp_path / "stiff.toml"
    cfg.write_text('[case]\nisolator_stiffness = "5e10 N/m"\n')
    r = CliRunner().invoke(app, ["info", str(cfg), "--no-derived"])
    assert r.exit_code == 0, r.output
    warns = [ln for ln in r.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warns) == 1 and "case.isolator_stiffness = 5e+10 N/m" in warns[0] and "[100000, 1e+10]" in warns[0]


def test_pickled_test_file_really_holds_objects(inputs):
    """The 'pickled objects' kind tests what it says: the archive needs pickle to load."""
    with zipfile.ZipFile(inputs / "pickled.npz") as z:
        assert "dof_names.npy" in z.namelist()
    with pytest.raises(ValueError, match="allow_pickle"):
        np.load(inputs / "pickled.npz")["dof_names"]
    assert json.loads(json.dumps({"ok": True}))["ok"]


def test_mesh_size_giving_inverted_elements_is_named(tmp_path, monkeypatch):
    """gmsh (one thread: reproducible) turns 90 mm into a mesh with an inverted Tet10 element that straight
    edges do not mend on this geometry (the default case with 78 mm pin and 200 mm journal bores); found
    after meshing (a progress line may precede it), before any FE work."""
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))
    geo = tmp_path / "geometry.toml"
    geo.write_text('[geometry.gears]\npin_bore_diameter = "78 mm"\njournal_bore_diameter = "200 mm"\n')
    r = CliRunner().invoke(app, ["reduce", str(geo), "--mesh-size", "90 mm", "--out", str(tmp_path / "out")])
    assert r.exit_code == 2 and "Traceback" not in r.output
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "mesh_size (--mesh-size): 0.09 m gives 1 inverted Tet10 elements" in errors[0]
    assert "try a size a few per cent away, e.g. 0.0855 or 0.0945 m" in errors[0]
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".gearbox-*"))

