"""Case files, content-hash cache, mesh import (msh, inp, STL) and bad-input errors."""
import math
import os

import numpy as np
import pytest

from gearbox_base.units import ConfigError
from reduced_case import CaseSuperelement
from reduced_case import case_file
from reduced_case.geometry import CaseGeometry
from reduced_case.gmsh_case import build_mesh
from reduced_case.mesh_io import check_stl, import_stl, read_mesh, write_inp
from reduced_case.seats import Layout

CUT = 600.0


@pytest.fixture(scope="module")
def tiny_msh(tmp_path_factory):
    return build_mesh(CaseGeometry.from_gears(), 0.12, tmp_path_factory.mktemp("m") / "tiny.msh")


def test_committed_default_mesh_is_small_tet10_with_groups():
    assert case_file.DEFAULT_MESH.exists()
    assert case_file.DEFAULT_MESH.stat().st_size < 3e6
    m = read_mesh(case_file.DEFAULT_MESH)
    assert m.order == 2 and set(m.volumes) == {"inner", "outer"}
    for k in ("bore_in", "bore_out", "bore_m1", "bore_m2", "bore_m3", "bore_m4", "bore_m5",
              "bolt_holes", "seat_inner", "seat_outer"):
        assert len(m.surfaces[k])


def test_meshing_is_reproducible(tiny_msh, tmp_path):
    """The same geometry and mesh size give the same mesh (one gmsh thread), so the same content
    hash: a rebuilt mesh hits the cache instead of being reduced again."""
    again = build_mesh(CaseGeometry.from_gears(), 0.12, tmp_path / "again.msh")
    a, b = read_mesh(tiny_msh), read_mesh(again)
    assert a.n_nodes == b.n_nodes and a.content_hash() == b.content_hash()


@pytest.mark.slow
def test_shell_cache_by_content_hash(tiny_msh, tmp_path):
    mesh = read_mesh(tiny_msh)
    layout = Layout.from_geometry(CaseGeometry.from_gears())
    case_file._memo.clear()
    c1 = case_file.shells_for_mesh(mesh, layout, cutoff_Hz=CUT, cache=tmp_path)
    files = list(tmp_path.glob("shells-*.npz"))
    assert len(files) == 1 and c1.content_hash.startswith(files[0].name[7:23])
    case_file._memo.clear()
    calls = []
    c2 = case_file.shells_for_mesh(mesh, layout, cutoff_Hz=CUT, cache=tmp_path, progress=lambda *a: calls.append(a))
    assert not calls  # loaded, not recomputed
    se1, se2 = c1.with_isolators(9), c2.with_isolators(9)
    assert np.allclose(se1.K, se2.K) and se1.content_hash == se2.content_hash
    # another parameter -> another key
    assert case_file.shells_key(mesh, layout, CUT, 1.5) != case_file.shells_key(mesh, layout, CUT * 1.1, 1.5)
    # superelement file round trip (atomic .npz)
    p = se1.save(tmp_path / "case.npz")
    back = CaseSuperelement.load(p)
    assert back.dof_names == se1.dof_names and np.allclose(back.C, se1.C)
    assert back.provenance["n_isolators"] == 9
    assert not list(tmp_path.glob("*.tmp*"))


def test_inp_round_trip_keeps_groups(tiny_msh, tmp_path):
    mesh = read_mesh(tiny_msh)
    p = write_inp(mesh, tmp_path / "case.inp")
    back = read_mesh(p)
    assert set(back.volumes) == {"inner", "outer"}
    assert back.order == 2
    for k in ("bore_in", "bolt_holes", "seat_outer"):
        assert np.array_equal(np.unique(back.group_nodes(k)), np.unique(mesh.group_nodes(k)))
    # same element volumes (Tet10 node order handled by meshio)
    from reduced_case import fe
    v0 = sum(fe.element_volumes(mesh.nodes, e).sum() for e in mesh.volumes.values())
    v1 = sum(fe.element_volumes(back.nodes, e).sum() for e in back.volumes.values())
    assert v1 == pytest.approx(v0, rel=1e-10)
    # inferred layout from an imported mesh (documented rule)
    lay = Layout.infer(back)
    assert lay.master_names == ("in", "out", "m1", "m2", "m3", "m4", "m5")


def test_missing_group_is_named(tiny_msh):
    mesh = read_mesh(tiny_msh)
    del mesh.surfaces["bore_m3"]
    with pytest.raises(ConfigError, match="bore_m3"):
        Layout.infer(mesh)
    mesh2 = read_mesh(tiny_msh)
    del mesh2.surfaces["bolt_holes"]
    from reduced_case.substructure import TwinLayerCase
    with pytest.raises(ConfigError, match="bolt_holes"):
        TwinLayerCase.from_mesh(mesh2, Layout.from_geometry(CaseGeometry.from_gears()), cutoff_Hz=CUT)


def test_stl_watertight_check_and_broken_refused(tmp_path):
    import trimesh

    box = trimesh.creation.box((0.3, 0.2, 0.1))
    box.export(tmp_path / "ok.stl")
    assert check_stl(tmp_path / "ok.stl").volume == pytest.approx(0.006)
    broken = trimesh.Trimesh(box.vertices, box.faces[:-2], process=False)
    broken.export(tmp_path / "broken.stl")
    with pytest.raises(ConfigError, match="not watertight"):
        check_stl(tmp_path / "broken.stl")
    with pytest.raises(ConfigError, match="does not exist"):
        check_stl(tmp_path / "missing.stl")
    with pytest.raises(ConfigError, match="mesh_size"):
        import_stl(tmp_path / "ok.stl", tmp_path / "ok.stl", {}, mesh_size=0.0)


def test_reduce_case_bad_input_leaves_no_file(tmp_path):
    from reduced_case.pipeline import reduce_case

    out = tmp_path / "out"
    with pytest.raises(ConfigError, match="mesh_size"):
        reduce_case(None, out, mesh_size_m=-1.0)
    with pytest.raises(ConfigError, match="does not exist"):
        reduce_case(tmp_path / "nope.msh", out)
    (tmp_path / "g.toml").write_text("[geometry]\nwall = '-3 mm'\n")
    with pytest.raises(ConfigError, match="geometry.wall"):
        reduce_case(tmp_path / "g.toml", out)
    assert not out.exists() or not list(out.iterdir())


def test_default_case_api_signature():
    import inspect

    from reduced_case import default_case

    sig = inspect.signature(default_case)
    assert list(sig.parameters)[:5] == ["n_isolators", "k_radial_N_m", "c_radial_Ns_m", "k_tangential_N_m", "k_axial_N_m"]
    assert sig.parameters["n_isolators"].default == 18
    assert sig.parameters["k_radial_N_m"].default == 7.3e6
    assert sig.parameters["c_radial_Ns_m"].default == 6.6e5


@pytest.mark.slow
def test_interrupted_reduction_resumes_after_the_finished_shell(tiny_msh, tmp_path):
    """Killed while the outer shell is being reduced: the inner shell's checkpoint is on disk, the
    next call reads it instead of reducing it again (no 'assemble' of the inner shell), and the
    result equals an uninterrupted reduction; the checkpoints go once the case is cached."""
    from reduced_case.case_file import shells_for_mesh
    from reduced_case.geometry import CaseGeometry
    from reduced_case.mesh_io import read_mesh
    from reduced_case.seats import Layout

    mesh, layout = read_mesh(tiny_msh), Layout.from_geometry(CaseGeometry.from_gears())

    def stop_at_outer(ph, info):
        if ph == "assemble" and info["body"] == "outer":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        shells_for_mesh(mesh, layout, cutoff_Hz=400.0, cache=tmp_path / "c", progress=stop_at_outer)
    partial = sorted(p.name for p in (tmp_path / "c").iterdir())
    assert len(partial) == 1 and partial[0].endswith(".partial.inner.npz")
    phases = []
    from reduced_case import case_file
    case_file._memo.clear()
    resumed = shells_for_mesh(mesh, layout, cutoff_Hz=400.0, cache=tmp_path / "c",
                              progress=lambda ph, info: phases.append((ph, info["body"])))
    assert ("resumed", "inner") in phases and ("assemble", "inner") not in phases and ("assemble", "outer") in phases
    assert resumed.provenance["resumed_shells"] == ["inner"]
    assert [p.name for p in (tmp_path / "c").iterdir()] == [f"shells-{resumed.content_hash[:16]}.npz"]
    case_file._memo.clear()
    fresh = shells_for_mesh(mesh, layout, cutoff_Hz=400.0, cache=tmp_path / "d")
    for a, b in ((resumed.inner, fresh.inner), (resumed.outer, fresh.outer)):   # equal to round-off
        for A, B in ((a.K, b.K), (a.M, b.M)):            # (threaded sums differ in the last bits)
            np.testing.assert_allclose(A, B, rtol=0, atol=1e-9 * np.abs(B).max())
