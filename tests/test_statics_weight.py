"""Statics of the whole gearbox: every mass carries its weight to where it is supported.

The floating members (torsion only) hang on the ends of their chains, the case's shells carry their
own weight through the isolators and feet, and the foundation's static force is the total weight.
"""
import numpy as np
import pytest

from mbs import api
from mbs.analyses.checks import run_checks, total_weight, weight_table
from mbs.model.config import loads
from mbs.model.train import FLOATING_CHAINS
from mbs.post.results import foundation_force
from mbs.solvers.static import static_response
from reduced_case.case_file import DEFAULT_MESH
from reduced_case import fe
from reduced_case.mesh_io import load_npz
from reduced_case.superelement import CaseSuperelement

from conftest import rigid_system

LUMPED = '[lumped_stage]\nn_planets = 3\nk_torsion_carrier = "1e8 N/m"\n'


@pytest.fixture(scope="module")
def default_system():
    return api.build_system(api.load_config())


def _check(system, name):
    return next(c for c in run_checks(system) if c.name == name)


@pytest.mark.parametrize("which", ["default", "rigid", "lumped", "carried as mass"])
def test_foundation_carries_the_total_weight(which, default_system):
    system = {"default": lambda: default_system, "rigid": lambda: rigid_system()[1],
              "lumped": lambda: api.build_system(loads(LUMPED)),
              "carried as mass": lambda: rigid_system('[floating]\ncarried = "mass"\n')[1]}[which]()
    c = _check(system, "statics.foundation_weight")
    assert c.passed, c.detail
    W, _ = total_weight(system)
    F = foundation_force(static_response(system))[0].mean(axis=1)
    assert F[1] == pytest.approx(-W, rel=1e-8) and abs(F[0]) < 1e-8 * W


def test_the_case_and_the_floating_members_are_in_the_weight(default_system):
    """The default: train 690.8 kg (floating members 85.0 kg, output shaft 107.1 kg of it) + shells 918.1 + 1469.1 kg
    = 30.19 kN;
    before, the foundation carried the translating train bodies only (498.8 kg, 4.89 kN)."""
    tr = default_system.train
    own = {r[0][5:]: r[1] for r in tr.derivations if r[0].startswith("mass.")}
    floating = sum(own[m] for members, _ in FLOATING_CHAINS for m in members)
    translating_own = sum(own[b.name] for b in tr.bodies if b.translation) + own["output_shaft"]
    W, parts = total_weight(default_system)
    m_train = sum(b.weight_mass for b in tr.bodies if b.translation)
    assert m_train == pytest.approx(translating_own + floating, rel=1e-12)    # each floating kg counted once
    assert sum(b.mass for b in tr.bodies if b.translation) == pytest.approx(translating_own, rel=1e-12)  # "weight"
    assert floating == pytest.approx(85.0, abs=0.1) and translating_own == pytest.approx(498.8 + 107.1, abs=0.1)
    assert tr.case.mass_kg == pytest.approx(918.07 + 1469.07, abs=0.02)
    assert W == pytest.approx((m_train + tr.case.mass_kg) * tr.gravity, rel=1e-12)
    assert W == pytest.approx(30195, abs=1) and "case" in parts
    rows = {r[0]: r for r in weight_table(default_system)}
    assert rows["total"][2] == pytest.approx(W) and {"case.inner", "case.outer", "g1", "r1"} <= set(rows)


def test_carried_as_mass_moves_the_inertia_not_the_weight():
    """floating.carried = "mass" adds the floating members' mass to the ends' M (their weight is the same):
    22.1 kg on r1 and s2, 20.4 kg on r2 and c."""
    w = rigid_system()[1]
    m = rigid_system('[floating]\ncarried = "mass"\n')[1]
    for end, share in (("r1", 22.08), ("s2", 22.08), ("r2", 20.41), ("c", 20.41)):
        i = w.index(f"{end}.H")
        assert m.M[i, i] - w.M[i, i] == pytest.approx(share, abs=0.01)
    assert total_weight(m)[0] == pytest.approx(total_weight(w)[0], rel=1e-12)


def test_shell_mass_is_the_mesh_mass_and_its_rigid_body_mass():
    """The packaged shells' masses equal the FE mass of the coarse mesh (Σ M_YY), and the inner shell's
    (free, all boundaries masters) equals rᵀMr of its reduced matrices for a unit vertical translation."""
    case = api.load_case(api.load_config())
    mesh = load_npz(DEFAULT_MESH)
    fe_mass = {}
    for b in ("inner", "outer"):
        sub, _ = mesh.body(b)
        _, M = fe.assemble(sub.nodes, sub.volumes[b], fe.STEEL)
        fe_mass[b] = float(M[1::3][:, 1::3].sum())
    shells = case.provenance["shell_masses_kg"]
    assert shells["inner"] == pytest.approx(fe_mass["inner"], rel=1e-12)
    assert shells["outer"] == pytest.approx(fe_mass["outer"], rel=1e-12)
    from reduced_case.case_file import default_shells
    rb = default_shells().inner
    r = np.zeros(rb.M.shape[0])
    r[1:rb.n_master_dof:6] = 1.0
    assert r @ rb.M @ r == pytest.approx(fe_mass["inner"], rel=1e-9)


def test_case_weight_reaches_the_foundation_only_with_gravity(default_system):
    case = default_system.train.case
    assert np.all(case.foundation_weight_offset(0.0) == 0) and np.all(case.gravity_load(0.0) == 0)
    g = default_system.train.gravity
    q = np.linalg.solve(case.K, case.gravity_load(g))              # the case alone under its own weight
    F = case.foundation_K @ q + case.foundation_weight_offset(g)
    assert F == pytest.approx([0.0, -g * case.mass_kg, 0.0], abs=1e-6 * g * case.mass_kg)
    assert case.gravity_load(g).sum() < 0                          # the weight pulls down


def test_superelement_file_keeps_the_weight(tmp_path, default_system):
    case = default_system.train.case
    back = CaseSuperelement.load(case.save(tmp_path / "c.npz"))
    assert back.mass_kg == case.mass_kg and np.array_equal(back.inertia, case.inertia)
    with pytest.raises(ValueError, match="go together"):
        CaseSuperelement(case.dof_names, case.M, case.K, case.C, inertia=case.inertia)
