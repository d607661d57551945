"""`gearbox reduce` end to end (the typer command and reduced_case.pipeline.reduce_case under it):
tiny gmsh mesh with mode shapes, STL import."""
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from gearbox_base.units import ConfigError
from mbs.cli import app
from reduced_case import CaseSuperelement
from reduced_case.geometry import CaseGeometry
from reduced_case.gmsh_case import build_mesh
from reduced_case.pipeline import reduce_case
from reduced_case.seats import MASTER_ORDER

CUT = 500.0   # Hz: small superelement, fast level 1
MASTER_DOFS = [f"{m}.{d}" for m in MASTER_ORDER for d in ("X", "Y", "Z", "RX", "RY", "RZ")]


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    """Shell cache in the test's folder: never read or write the user's cache."""
    monkeypatch.setenv("MARINE_GEARBOX_CACHE", str(tmp_path / "cache"))


def _check_case_file(path, n_isolators=18, cutoff=CUT):
    se = CaseSuperelement.load(path)
    assert list(se.dof_names[:42]) == MASTER_DOFS and se.master_names == MASTER_ORDER
    assert se.n_dof > 42 and se.dof_names[42] == "mode_1"
    for A in (se.foundation_K, se.foundation_C, se.foundation_M):
        assert A.shape == (3, se.n_dof)
    # static balance through the file: 1 kN down at the output journal reaches the foundation
    f = np.zeros(se.n_dof)
    f[se.index("out.Y")] = -1e3
    np.testing.assert_allclose(se.foundation_K @ np.linalg.solve(se.K, f), [0, -1e3, 0], atol=1e-6 * 1e3)
    assert se.provenance["n_isolators"] == n_isolators and se.provenance["cutoff_Hz"] == cutoff
    assert np.all(np.diff(se.frequencies_Hz) >= 0) and se.frequencies_Hz[0] > 0
    return se


def gearbox(*argv):
    """``gearbox ARGV...`` in this process: (exit code, stderr)."""
    r = CliRunner().invoke(app, [str(a) for a in argv])
    return r.exit_code, r.stderr


@pytest.mark.slow
def test_reduce_on_a_mesh_writes_the_case_and_mode_shapes(tmp_path):
    import meshio

    msh = build_mesh(CaseGeometry.from_gears(), 0.12, tmp_path / "tiny.msh")
    out = tmp_path / "out"
    code, err = gearbox("reduce", msh, "--out", out, "--vtk", "--cutoff", f"{CUT} Hz")
    assert code == 0, err
    (path,) = out.glob("case-*.npz")
    assert path.parent == out and path.name.startswith("case-") and path.suffix == ".npz"
    _check_case_file(path)
    vtu = meshio.read(out / "modes.vtu")
    modes = sorted(k for k in vtu.point_data if k.startswith("mode_"))
    assert len(modes) == 12
    freqs = [float(k.split("_")[2][:-2]) for k in modes]
    assert freqs == sorted(freqs) and freqs[0] > 0
    for k in modes:
        u = vtu.point_data[k]
        assert u.shape == (len(vtu.points), 3) and np.isfinite(u).all()
        assert np.abs(u).max() == pytest.approx(1.0)
    assert {c.type for c in vtu.cells} == {"tetra10"}
    assert not list(out.glob("*.tmp*"))
    # the command line (plain numbers in the option's unit) reuses the in-process shells: same file
    assert gearbox("reduce", msh, "--out", tmp_path / "out2", "--cutoff", CUT)[0] == 0
    assert (tmp_path / "out2" / path.name).exists()
    assert gearbox("reduce", msh, "--out", tmp_path / "out3", "--cutoff", "-5")[0] == 2
    # isolator count and stiffness of the written superelement, with units; bad ones refused at once
    assert gearbox("reduce", msh, "--out", tmp_path / "out4", "--cutoff", CUT, "--n-isolators", "6",
                   "--k-radial", "350 N/um", "--c-radial", "1e5 N*s/m")[0] == 0
    (p6,) = (tmp_path / "out4").glob("case-*.npz")
    se6 = _check_case_file(p6, n_isolators=6)
    assert se6.provenance["isolator"]["k_radial"] == pytest.approx(3.5e8)
    assert se6.provenance["isolator"]["c_radial"] == pytest.approx(1e5)
    for bad in (["--k-radial", "-3 N/m"], ["--c-radial", "fast"], ["--n-isolators", "19"]):
        assert gearbox("reduce", msh, "--out", tmp_path / "out5", "--cutoff", CUT, *bad)[0] == 2
    assert not (tmp_path / "out5").exists()
    # fewer candidate seats (6 and 18 isolators: the 18 seats of the finer pattern): other shells, other file
    assert gearbox("reduce", msh, "--out", tmp_path / "out6", "--cutoff", CUT, "--isolator-counts", "6,18",
                   "--n-isolators", "6")[0] == 0
    (p18,) = (tmp_path / "out6").glob("case-*.npz")
    assert p18.name != p6.name
    _check_case_file(p18, n_isolators=6)


def _gmsh_stl(path, build, h):
    """Surface-mesh an OCC solid with gmsh and write it as STL (the test's CAD stand-in)."""
    import gmsh

    from reduced_case.gmsh_case import gmsh_model

    with gmsh_model("stl_source"):
        build(gmsh.model.occ)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 8)
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))


@pytest.mark.slow
def test_stl_import_end_to_end(tmp_path):
    """Two watertight STL bodies (written in mm with trimesh) -> TOML [stl] -> Tet10 mesh with the
    named groups by the cylinder selection rule -> two-level reduction -> case file."""
    import trimesh

    L, Ri, wall, gap, t, h, cut = 0.4, 0.30, 0.03, 0.05, 0.02, 0.06, 1600.0
    pins = [(0.2069 * math.sin(2 * math.pi * j / 5), 0.2069 * math.cos(2 * math.pi * j / 5)) for j in range(5)]

    def inner(occ):  # a tube with two end plates carrying the journal bores and the five pin bores
        tube = occ.cut([(3, occ.addCylinder(-L / 2, 0, 0, L, 0, 0, Ri))], [(3, occ.addCylinder(-L, 0, 0, 2 * L, 0, 0, Ri - wall))])[0]
        plates = [(3, occ.addCylinder(x, 0, 0, wall, 0, 0, Ri - wall / 2)) for x in (-L / 2, L / 2 - wall)]
        holes = [occ.addCylinder(-L, 0, 0, 2 * L, 0, 0, 0.1)] + [occ.addCylinder(-L, y, z, 2 * L, 0, 0, 0.039) for y, z in pins]
        occ.cut(occ.fuse(tube, plates)[0], [(3, k) for k in holes])

    def outer(occ):  # a tube around it, bolted at one end
        occ.cut([(3, occ.addCylinder(-L / 2, 0, 0, L, 0, 0, Ri + gap + t))], [(3, occ.addCylinder(-L, 0, 0, 2 * L, 0, 0, Ri + gap))])

    for name, build in (("inner", inner), ("outer", outer)):
        _gmsh_stl(tmp_path / f"{name}_m.stl", build, h)
        tm = trimesh.load_mesh(tmp_path / f"{name}_m.stl")
        assert tm.is_watertight
        tm.apply_scale(1000.0)                   # the STL files are in mm
        tm.export(tmp_path / f"{name}.stl")
    cyl = lambda c, r, hl: {"centre": list(c), "axis": [1, 0, 0], "radius": r, "half_length": hl}
    groups = {"bore_in": cyl((-L / 2, 0, 0), 0.1, 0.1), "bore_out": cyl((L / 2, 0, 0), 0.1, 0.1),
              **{f"bore_m{j + 1}": cyl((0, y, z), 0.039, L / 2) for j, (y, z) in enumerate(pins)},
              "seat_inner": cyl((0, 0, 0), Ri, L / 2), "seat_outer": cyl((0, 0, 0), Ri + gap, L / 2),
              # two rows of bolts on the outer face at one end (a list of selectors: their union)
              "bolt_holes": [cyl((-L / 2 + 0.05, 0, 0), Ri + gap + t, 0.05), cyl((-L / 2 + 0.15, 0, 0), Ri + gap + t, 0.05)]}
    lines = [f'cutoff = "{cut:g} Hz"', "[stl]", 'inner = "inner.stl"', 'outer = "outer.stl"', "scale = 1e-3",
             f'mesh_size = "{h * 1000:.0f} mm"']
    for g, sel in groups.items():
        for s in (sel if isinstance(sel, list) else [sel]):
            lines += [f"[[stl.groups.{g}]]" if isinstance(sel, list) else f"[stl.groups.{g}]",
                      f"centre = {s['centre']}", "axis = [1, 0, 0]", f"radius = {s['radius']}", f"half_length = {s['half_length']}"]
    toml = tmp_path / "case.toml"
    toml.write_text("\n".join(lines) + "\n")
    code, err = gearbox("reduce", toml, "--out", tmp_path / "out", "--n-isolators", "6")
    assert code == 0, err
    (written,) = (tmp_path / "out").glob("case-*.npz")
    se = _check_case_file(written, n_isolators=6, cutoff=cut)
    # the masters the selection rule found: journal bores on the axis in the end plates, pins at 206.9 mm
    np.testing.assert_allclose(se.master_xyz[0], [-L / 2 + wall / 2, 0, 0], atol=3e-3)
    np.testing.assert_allclose(se.master_xyz[1], [L / 2 - wall / 2, 0, 0], atol=3e-3)
    np.testing.assert_allclose(np.hypot(se.master_xyz[2:, 1], se.master_xyz[2:, 2]), 0.2069, atol=2e-3)
    np.testing.assert_allclose(se.master_xyz[2:, 0], 0.0, atol=3e-3)
    # a selector that finds nothing is named
    toml.write_text(toml.read_text().replace(f"radius = {Ri + gap}\n", "radius = 0.9\n"))
    with pytest.raises(ConfigError, match="seat_outer"):
        reduce_case(toml, tmp_path / "bad")


@pytest.mark.parametrize("counts, n, msg", [("2,3", 18, r"isolator_counts: must be a non-empty list of integers in 3..18, got \[2, 3\]"),
                                             ("3.5", 18, r"isolator_counts: must be a non-empty list of integers in 3..18, got \[3.5\]"),
                                             ("3,x", 18, "isolator_counts: integers in 3..18 expected"),
                                             ("3,6,9", 18, r"n_isolators: 18 is not in isolator_counts \[3, 6, 9\]")])
def test_reduce_bad_isolator_counts(tmp_path, counts, n, msg):
    with pytest.raises(ConfigError, match=msg):
        reduce_case(None, tmp_path / "out", isolator_counts=counts, n_isolators=n)
    assert not (tmp_path / "out").exists()
    code, err = gearbox("reduce", "--out", tmp_path / "o2", "--isolator-counts", counts)
    err = err.strip()
    assert code == 2 and (err.startswith("error: --isolator-counts") or err.startswith("error: --n-isolators")), err
    assert len(err.splitlines()) == 1 and not (tmp_path / "o2").exists()
