"""Craig-Bampton and two-level substructuring of the twin-layer case on a tiny mesh.

The mesh (12 cm elements, Tet10) and cutoff (800 Hz) are small so the whole module runs
in well under a minute; the same code runs the default and paper-scale meshes.
"""
import math
import os

import numpy as np
import pytest

from gearbox_base.units import ConfigError
from reduced_case import fe
from reduced_case.geometry import CaseGeometry
from reduced_case.gmsh_case import build_mesh
from reduced_case.mesh_io import read_mesh
from reduced_case.level1 import F_DIFF_MESH, F_ENCASED_MESH
from reduced_case.level2 import rayleigh
from reduced_case.linalg import SingularStiffness
from reduced_case.reduction import Master, craig_bampton
from reduced_case.seats import Isolators, Layout
from reduced_case.substructure import TwinLayerCase

from reduction_reference import direct_superelement, reference_with_isolators   # (tests/)

CUT = 800.0


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    g = CaseGeometry.from_gears()
    p = build_mesh(g, 0.12, tmp_path_factory.mktemp("m") / "tiny.msh")
    mesh = read_mesh(p)
    layout = Layout.from_geometry(g)
    case = TwinLayerCase.from_mesh(mesh, layout, cutoff_Hz=CUT, level1_factor=1.5)
    return g, mesh, layout, case


def _frf(se, omegas, dofs):
    idx = [se.index(d) for d in dofs]
    out = []
    for w in omegas:
        H = np.linalg.inv(se.K - w * w * se.M + 1j * w * se.C)
        out.append(H[np.ix_(idx, idx)])
    return np.array(out)


def _foundation_frf(se, omegas, dofs):
    """(n_omega, 3, n_dofs): foundation force (X, Y, Z) per unit harmonic force at each bore DOF."""
    idx = [se.index(d) for d in dofs]
    out = []
    for w in omegas:
        F = np.zeros((se.n_dof, len(idx)), complex)
        F[idx, range(len(idx))] = 1.0
        q = np.linalg.solve(se.K - w * w * se.M + 1j * w * se.C, F)
        out.append((se.foundation_K + 1j * w * se.foundation_C - w * w * se.foundation_M) @ q)
    return np.array(out)


def test_mesh_groups_and_masters(tiny):
    g, mesh, layout, _ = tiny
    assert mesh.order == 2
    for k in ["bore_in", "bore_out", "bore_m1", "bore_m5", "seat_inner", "seat_outer", "bolt_holes"]:
        assert len(mesh.surfaces[k]) > 0
    m = g.masters()
    # planet pins at 206.9 mm, psi_j from +Z toward +Y
    for j in range(5):
        psi = 2 * math.pi * j / 5
        assert m[f"m{j + 1}"][1:] == pytest.approx([0.2069 * math.sin(psi), 0.2069 * math.cos(psi)])
    # the inferred layout (rule for imported meshes) finds the same master positions
    inf = Layout.infer(mesh)
    assert np.abs(inf.master_xyz - layout.master_xyz).max() < 2e-3


@pytest.mark.slow
def test_two_level_equals_direct_and_cb_equals_full_fe(tiny):
    g, mesh, layout, case = tiny
    for n, k in [(18, 7.3e6), (3, 7.3e8)]:
        se2 = case.with_isolators(n, k, 6.6e5)
        iso = Isolators.make(n, k, 6.6e5)
        sed, full = direct_superelement(mesh, layout, iso, cutoff_Hz=CUT, full_modes=CUT if n == 18 else 0)
        f2, fd = se2.frequencies_Hz, sed.frequencies_Hz
        below = fd < CUT
        assert below.sum() >= 10
        err = np.abs(f2[:below.sum()] / fd[below] - 1)
        assert err.max() < 5e-3, (n, err.max())
        if full is not None:  # CB vs unreduced FE below the cutoff
            nf = int(np.sum(full < CUT))
            e_cb = np.abs(fd[:nf] / full[:nf] - 1)
            assert e_cb.max() < 5e-3, e_cb.max()
            e_2l = np.abs(f2[:nf] / full[:nf] - 1)
            assert e_2l.max() < 5e-3
        # bore FRFs (receptance at bearing DOFs), damped, at the mesh frequencies and in between
        dofs = ["in.Y", "in.Z", "out.Y", "m1.Z", "m3.Y"]
        om = 2 * np.pi * np.array([50.0, 200.0, F_ENCASED_MESH, 0.9 * CUT])
        H2, Hd = _frf(se2, om, dofs), _frf(sed, om, dofs)
        rel = np.abs(np.diagonal(H2, axis1=1, axis2=2) / np.diagonal(Hd, axis1=1, axis2=2) - 1)
        assert rel.max() < 5e-3, (n, rel.max())
        # bore force -> foundation force (force-summation rows carried through both levels vs the
        # same recovery on the direct reduction), up to 2/3 of the cutoff: at 0.9 of it both are
        # ~7 % off the unreduced model (test_reduced_case_matches_the_unreduced_fe_model...)
        T2, Td = _foundation_frf(se2, om[:3], dofs), _foundation_frf(sed, om[:3], dofs)
        err = np.abs(T2 - Td).max(axis=1) / np.abs(Td).max(axis=1)
        assert err.max() < 5e-3, (n, err.max())


def test_superelement_structure_and_damping(tiny):
    _, _, _, case = tiny
    se = case.with_isolators(18)
    assert se.dof_names[:6] == ("in.X", "in.Y", "in.Z", "in.RX", "in.RY", "in.RZ")
    assert se.master_names == ("in", "out", "m1", "m2", "m3", "m4", "m5")
    assert se.dof_names[42] == "mode_1"
    for A in (se.M, se.K, se.C):
        assert np.allclose(A, A.T, rtol=0, atol=1e-9 * np.abs(A).max())
    assert np.all(np.linalg.eigvalsh(se.M) > 0) and np.all(np.linalg.eigvalsh(se.K) > 0)
    # steel Rayleigh damping: 1 % at both mesh frequencies
    a, b = rayleigh(0.01)
    for f in (F_ENCASED_MESH, F_DIFF_MESH):
        w = 2 * np.pi * f
        assert (a / (2 * w) + b * w / 2) == pytest.approx(0.01)
    # isolator dampers: the case without them has much less damping
    se0 = case.with_isolators(18, 7.3e6, 0.0)
    assert np.trace(se.C) > np.trace(se0.C)
    # lowest modes: the inner shell rocking on its isolators (soft), far below shell modes
    f = se.frequencies_Hz
    k_tot = 18 * 7.3e6
    assert f[0] < 100 and f[0] > 1


def test_isolator_stiffness_monotonic(tiny):
    """The lowest frequency rises with the isolator stiffness (time per call: bench_reduce.py --level2)."""
    _, _, _, case = tiny
    f_prev = 0
    for k in (1e7, 3e7, 2e8, 8e8):
        se = case.with_isolators(12, k)
        assert se.frequencies_Hz[0] > f_prev
        f_prev = se.frequencies_Hz[0]
    # unit strings at the edge
    se = case.with_isolators(12, "73 N/um", "660 N*s/mm")
    assert se.provenance["isolator"]["k_radial"] == pytest.approx(7.3e7)


def test_guyan_option_misses_shell_modes(tiny):
    _, _, _, case = tiny
    g = case.with_isolators(18, reduction="guyan")
    cb = case.with_isolators(18)
    assert g.n_dof == 42 and cb.n_dof > 84
    # Guyan keeps the 6 soft suspension modes but is far off above them
    assert np.abs(g.frequencies_Hz[:6] / cb.frequencies_Hz[:6] - 1).max() < 0.05
    assert abs(g.frequencies_Hz[6] / cb.frequencies_Hz[6] - 1) > 0.05


@pytest.mark.parametrize("n", [2, 19, 0, 3.5, "x"])
def test_bad_isolator_count(tiny, n):
    with pytest.raises(ConfigError, match="n_isolators"):
        tiny[3].with_isolators(n)


@pytest.mark.parametrize("kw,field", [(dict(k_radial_N_m=-1), "k_radial"), (dict(c_radial_Ns_m="3 m"), "c_radial"),
                                      (dict(cutoff_Hz=1e6), "cutoff_Hz")])
def test_bad_isolator_values(tiny, kw, field):
    with pytest.raises(ConfigError, match=field):
        tiny[3].with_isolators(5, **kw)


def test_unconstrained_body_is_named_singular():
    nodes, el = fe.tet4_to_tet10(*fe.box_tet4((1, 0.2, 0.2), (6, 2, 2)))
    K, M = fe.assemble(nodes, el)
    with pytest.raises(SingularStiffness, match="singular"):
        craig_bampton(K, M, nodes, [], np.zeros(0, int), 100.0, name="free box")
    # one node fixed only: still a mechanism (rotations) -> singular
    with pytest.raises(SingularStiffness, match="singular"):
        craig_bampton(K, M, nodes, [], np.array([0]), 100.0, name="pinned box")
    # RBE2 master at one end, free elsewhere: constrained through the master (fixed interface)
    end = np.where(nodes[:, 0] < 1e-9)[0]
    rb = craig_bampton(K, M, nodes, [Master("a", np.array([0, 0.1, 0.1]), end)], np.zeros(0, int), 2000.0)
    # a body held by one master only moves rigidly with it: condensed master stiffness ~ 0
    w = np.linalg.eigvalsh(rb.K[:6, :6])
    assert np.abs(w).max() < 1e-9 * K.diagonal().max()
    assert np.allclose(rb.M[:3, :3], np.eye(3) * fe.STEEL.rho * 1 * 0.2 * 0.2, rtol=1e-9, atol=1e-9)


def test_mesh_size_validation(tmp_path):
    g = CaseGeometry.from_gears()
    for h in (0.0, -0.01, 1.0):
        with pytest.raises(ConfigError, match="mesh_size"):
            build_mesh(g, h, tmp_path / "x.msh")
    assert not list(tmp_path.iterdir())


def test_geometry_rules_and_overrides():
    g = CaseGeometry.from_gears()
    assert g.inner_radius == pytest.approx(0.75 / 2 + 0.075)
    assert g.inner_length == pytest.approx(2 * (0.12 + 0.16) + 0.06)
    assert g.journal_bore_diameter == 0.1989 and g.pin_bore_diameter == 0.0782      # the train's rules, to 0.1 mm
    g2 = CaseGeometry.from_toml_dict({"wall": "40 mm", "gears": {"f1_pitch_diameter": "800 mm"}})
    assert g2.wall == pytest.approx(0.04) and g2.inner_radius == pytest.approx(0.4 + 0.075)
    with pytest.raises(ConfigError, match="geometry.wall"):
        CaseGeometry.from_gears(wall=-0.01)
    with pytest.raises(ConfigError, match="unknown"):
        CaseGeometry.from_gears(colour=1)
    with pytest.raises(ConfigError, match="pin_radius"):
        CaseGeometry.from_gears(pin_radius=0.6)


@pytest.mark.parametrize("foundation", ["force-summation", "reaction"])
@pytest.mark.parametrize("n,k", [(18, 7.3e6), (5, 2e9)])
def test_foundation_force_balances_a_static_bore_load(tiny, n, k, foundation):
    """Static loads on the masters: the force on the foundation equals the applied force.  The
    force-summation rows get it from the case's equilibrium; the support-reaction rows only if the
    two-level basis spans the static response (attachment modes at level 1, constraint modes at
    level 2) and the rows are carried through both transforms correctly."""
    se = tiny[3].with_isolators(n, k, foundation=foundation)
    assert se.provenance["foundation_recovery"] == foundation
    assert se.foundation_K.shape == se.foundation_C.shape == se.foundation_M.shape == (3, se.n_dof)
    f = np.zeros(se.n_dof)
    f[se.index("in.Y")] = 1e3           # 1 kN up at the input journal
    f[se.index("m2.Z")] = -400.0
    f[se.index("out.X")] = 250.0
    f[se.index("m4.RX")] = 3e3          # a pure moment adds no net force
    F = se.foundation_K @ np.linalg.solve(se.K, f)
    np.testing.assert_allclose(F, [250.0, 1e3, -400.0], rtol=1e-6, atol=1e-6 * 1e3)
    # sign: a downward load on every bore pushes the feet down (force ON the foundation)
    g = np.zeros(se.n_dof)
    for m in se.master_names:
        g[se.index(f"{m}.Y")] = -1.0
    assert (se.foundation_K @ np.linalg.solve(se.K, g))[1] == pytest.approx(-len(se.master_names), rel=1e-6)
    if foundation == "reaction":  # Rayleigh steel damping on the feet rows (the dashpots do not touch them)
        a, b = se.provenance["rayleigh_alpha_beta"]
        np.testing.assert_allclose(se.foundation_C, a * se.foundation_M + b * se.foundation_K,
                                   atol=1e-9 * np.abs(se.foundation_C).max())


def test_inertia_rows_give_the_shell_mass(tiny):
    """The force-summation recovery rests on the inertia-resultant rows: a rigid translation of the
    inner shell (all its masters moved alike, interior following statically) has the momentum of
    its whole mass, rho x volume of its elements."""
    _, mesh, _, case = tiny
    vol = fe.element_volumes(mesh.nodes, mesh.volumes["inner"]).sum()
    for d in range(3):
        q = np.zeros(case.inner.M.shape[0])
        q[d:case.inner.n_master_dof:6] = 1.0
        assert case.inner.inertia[:, :] @ q == pytest.approx(np.eye(3)[d] * fe.STEEL.rho * vol, rel=1e-9, abs=1e-9 * vol * fe.STEEL.rho)


def test_fast_level2_equals_reference_route(tiny):
    """The fast level-2 route (Ritz-diagonalised shells, cached per isolator count) and the plain
    dense route (coupled matrices + final_reduction) give the same superelement to round-off."""
    _, _, _, case = tiny
    for n, k, red, dm, fnd in [(18, 7.3e6, "craig-bampton", True, "force-summation"),
                               (4, 3e8, "craig-bampton", True, "reaction"),
                               (7, 7.3e6, "craig-bampton", False, "force-summation"),
                               (11, 7.3e6, "guyan", True, "force-summation")]:
        kw = dict(reduction=red, damper_modes=dm, foundation=fnd)
        a = case.with_isolators(n, k, 1e5, **kw)
        b = reference_with_isolators(case, n, k, 1e5, **kw)
        assert a.dof_names == b.dof_names
        np.testing.assert_allclose(a.frequencies_Hz, b.frequencies_Hz, rtol=1e-8)
        np.testing.assert_allclose(a.provenance["fixed_interface_modes_Hz"], b.provenance["fixed_interface_modes_Hz"], rtol=1e-8)
        for A, B in ((a.K, b.K), (a.M, b.M), (a.C, b.C)):   # master (Guyan) blocks are basis-independent
            np.testing.assert_allclose(A[:42, :42], B[:42, :42], rtol=1e-7, atol=1e-9 * np.abs(B[:42, :42]).max())
        om = 2 * np.pi * np.array([30.0, 300.0, 0.9 * CUT])
        dofs = ["in.Y", "m1.Z", "out.X"]
        np.testing.assert_allclose(_frf(a, om, dofs), _frf(b, om, dofs), rtol=1e-6)
        Ta, Tb = _foundation_frf(a, om, dofs), _foundation_frf(b, om, dofs)
        assert np.abs(Ta - Tb).max() < 1e-6 * np.abs(Tb).max()
    # the dashpot modes: 3 per isolator with c > 0, none without dashpots
    n_plain = case.with_isolators(6, damper_modes=False).n_dof
    assert case.with_isolators(6).n_dof == n_plain + 3 * 6
    assert case.with_isolators(6, c_radial_Ns_m=0.0).n_dof == n_plain
    with pytest.raises(ConfigError, match="foundation"):
        case.with_isolators(5, foundation="feet")


def _unreduced_response(mesh, layout, iso, freqs_Hz, dofs, zeta=0.01):
    """Harmonic response of the unreduced FE model (both shells, isolator springs and dashpots,
    Rayleigh steel, feet fixed, RBE2 bores) to unit forces at the master DOFs ``dofs``:
    (bore receptances (n_f, n_dofs, n_dofs), foundation force (n_f, 3, n_dofs)).  Direct sparse
    solve (PARDISO) of the real form [[K - w^2 M, -w C], [w C, K - w^2 M]]."""
    import pypardiso
    import scipy.sparse as sp

    from reduced_case.interfaces import rbe2_map, seat_functionals

    subs = {b: mesh.body(b)[0] for b in ("inner", "outer")}
    KM = [fe.assemble(sub.nodes, sub.volumes[b]) for b, sub in subs.items()]
    nodes = np.vstack([subs["inner"].nodes, subs["outer"].nodes])
    ndof = 3 * len(nodes)
    seats = [layout.seats()[i] for i in layout.seat_index(iso.n)]
    W = [seat_functionals(subs[b].nodes, subs[b].surfaces[f"seat_{b}"], seats, r, layout.patch_radius, KM[i][0].shape[0])
         for i, (b, r) in enumerate((("inner", layout.seat_radius_inner), ("outer", layout.seat_radius_outer)))]
    B = sp.hstack([W[0], -W[1]]).tocsr()
    Kl, Cl = iso.local_blocks([s[1] for s in seats])
    Ks = sp.block_diag([k for k, _ in KM], format="csr")
    M = sp.block_diag([m for _, m in KM], format="csr")
    a, b = rayleigh(zeta)
    K = Ks + B.T @ sp.csr_matrix(Kl) @ B
    C = a * M + b * Ks + B.T @ sp.csr_matrix(Cl) @ B
    fixed = subs["outer"].group_nodes("bolt_holes") + subs["inner"].n_nodes
    fd = (3 * fixed[:, None] + np.arange(3)).ravel()
    dep = np.zeros(ndof, bool)
    dep[fd] = True
    rows, cols, vals = [], [], []
    for i, name in enumerate(layout.master_names):           # [masters | free interior] -> all DOFs
        sn = subs["inner"].group_nodes(f"bore_{name}")
        sd = (3 * sn[:, None] + np.arange(3)).ravel()
        dep[sd] = True
        R = rbe2_map(nodes[sn], layout.master_xyz[i])
        r, c = np.nonzero(R)
        rows += [sd[r]]; cols += [6 * i + c]; vals += [R[r, c]]
    free = np.where(~dep)[0]
    nb = 6 * len(layout.master_names)
    rows += [free]; cols += [nb + np.arange(len(free))]; vals += [np.ones(len(free))]
    P = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(ndof, nb + len(free)))
    Kr, Mr, Cr = ((P.T @ A @ P).tocsr() for A in (K, M, C))
    D = sp.csr_matrix((-np.ones(len(fd)), (fd % 3, np.arange(len(fd)))), shape=(3, len(fd)))
    RK, RC, RM = ((D @ A[fd]) @ P for A in (K, C, M))           # force ON the feet = minus the reaction
    names = [f"{m}.{d}" for m in layout.master_names for d in ("X", "Y", "Z", "RX", "RY", "RZ")]
    idx = [names.index(d) for d in dofs]
    n = Kr.shape[0]
    H, T = [], []
    solver = pypardiso.PyPardisoSolver()
    for f in freqs_Hz:
        w = 2 * np.pi * f
        Kd = (Kr - w * w * Mr).tocsr()
        A = sp.bmat([[Kd, -w * Cr], [w * Cr, Kd]], format="csr")
        rhs = np.zeros((2 * n, len(idx)))
        rhs[idx, range(len(idx))] = 1.0
        x = pypardiso.spsolve(A, rhs, solver=solver)
        q = x[:n] + 1j * x[n:]
        H.append(q[idx])
        T.append((RK + 1j * w * RC - w * w * RM) @ q)
    solver.free_memory(everything=True)
    return np.array(H), np.array(T)


@pytest.mark.slow
def test_reduced_case_matches_the_unreduced_fe_model_with_the_paper_dashpots(tiny):
    """Bore receptances and bore-to-foundation transfer of the two-level superelement against the
    unreduced FE model with the paper's isolators (18 x 7.3e6 N/m, 6.6e5 N s/m).  The dashpots are
    far stiffer than the springs at these frequencies (c w = 8e8 N/m at 200 Hz); the dashpot modes
    make the reduction follow the seats' local deformation under them (without: > 5 % errors)."""
    _, mesh, layout, case = tiny
    iso = Isolators.make(18, 7.3e6, 6.6e5)
    freqs = np.array([200.0, F_ENCASED_MESH])       # 1/4 and 2/3 of the 800 Hz test cutoff
    dofs = ["in.Y", "out.Z", "m1.Z", "m3.Y"]
    Ht, Tt = _unreduced_response(mesh, layout, iso, freqs, dofs)
    om = 2 * np.pi * freqs
    def errors(se):
        H, T = _frf(se, om, dofs), _foundation_frf(se, om, dofs)
        eH = np.abs(np.diagonal(H, axis1=1, axis2=2) / np.diagonal(Ht, axis1=1, axis2=2) - 1).max(axis=1)
        eT = (np.abs(T - Tt).max(axis=1) / np.abs(Tt).max(axis=1)).max(axis=1)
        return eH, eT
    eH, eT = errors(case.with_isolators(18, 7.3e6, 6.6e5))
    assert eH[0] < 1e-3 and eT[0] < 1e-3, (eH, eT)           # measured 7e-5, 4e-5
    # at 2/3 of the cutoff the modal truncation shows (the default case has f2 at 0.18 and f1 at 0.67 of it)
    assert eH[1] < 1e-2 and eT[1] < 3e-2, (eH, eT)           # measured 0.5 %, 1.4 %
    eH0, eT0 = errors(case.with_isolators(18, 7.3e6, 6.6e5, damper_modes=False))
    assert eH0[0] > 0.05, eH0                                # measured 28 % without the dashpot modes
    # the reaction rows of the feet converge more slowly than the force summation
    _, eTr = errors(case.with_isolators(18, 7.3e6, 6.6e5, foundation="reaction"))
    assert eTr[0] > eT[0]


@pytest.mark.parametrize("backend", ["splu", "pardiso"])
def test_lowest_modes_equal_a_dense_eigensolution(backend):
    """The block shift-invert Krylov with its K-free (Lanczos-identity) Rayleigh-Ritz against
    scipy's dense generalized eigensolver on a 3D lattice pencil with a consistent-like mass:
    every eigenvalue below the cutoff, to 1e-8 relative (the stopping rule is 1e-7 per step; the
    values converge superlinearly, so the last step leaves less than its change -- measured 2.6e-9
    with the default 16-column block on the lattice's degenerate clusters, 8e-11 with 32),
    M-orthonormal vectors with small residuals."""
    import scipy.linalg as sla
    import scipy.sparse as sp

    from reduced_case.linalg import LAST_EIGEN, SPDSolver, lowest_modes

    m = 11
    L = sp.diags([-np.ones(m - 1), 2.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    I = sp.identity(m)
    K = (sp.kron(sp.kron(L, I), I) + sp.kron(sp.kron(I, L), I) + sp.kron(sp.kron(I, I), L)).tocsr()
    K = K + sp.diags(np.linspace(0.01, 0.05, m ** 3))                # grounded: SPD
    Md = sp.diags([np.full(m - 1, 1 / 6), np.full(m, 2 / 3), np.full(m - 1, 1 / 6)], [-1, 0, 1])
    M = sp.kron(sp.kron(Md, Md), Md).tocsr()
    w_all = sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    f_all = np.sqrt(w_all) / (2 * np.pi)
    f_cut = float(0.5 * (f_all[80] + f_all[81]))
    f, Phi = lowest_modes(K, M, SPDSolver(K, backend=backend), f_cut)
    assert len(f) == 81
    assert not LAST_EIGEN["explicit_projection"], LAST_EIGEN   # the recurrence itself was right
    np.testing.assert_allclose(f, f_all[:81], rtol=1e-8)
    np.testing.assert_allclose(Phi.T @ (M @ Phi), np.eye(81), atol=1e-9)
    res = np.linalg.norm(K @ Phi - (M @ Phi) * (2 * np.pi * f) ** 2, axis=0) / np.linalg.norm(K @ Phi, axis=0)
    assert res.max() < 1e-3
    f0, Phi0 = lowest_modes(K, M, SPDSolver(K, backend=backend), 0.5 * f_all[0])   # none below the cutoff
    assert len(f0) == 0 and Phi0.shape == (m ** 3, 0)


@pytest.mark.slow
def test_isolator_count_subset_of_seats(tiny):
    """Shells reduced with seats for a subset of counts only: fewer attachment DOFs, the same
    superelement as the direct reduction for a count in the subset (0.5 %, as the full set),
    and a clear error for a count without seats."""
    from reduced_case.seats import candidate_fractions, check_counts

    g, mesh, layout, case = tiny
    sub_layout = layout.with_counts([6, 3, 12])
    assert len(candidate_fractions(sub_layout.counts)) == 12 and len(layout.seats()) == 102
    sub = TwinLayerCase.from_mesh(mesh, sub_layout, cutoff_Hz=CUT, level1_factor=1.5)
    assert sub.inner.n_attach == 3 * 12 < case.inner.n_attach == 3 * 102
    iso = Isolators.make(12, 7.3e6, 6.6e5)
    se = sub.with_isolators(12, 7.3e6, 6.6e5)
    sed, _ = direct_superelement(mesh, layout, iso, cutoff_Hz=CUT)
    below = sed.frequencies_Hz < CUT
    err = np.abs(se.frequencies_Hz[:below.sum()] / sed.frequencies_Hz[below] - 1)
    assert err.max() < 5e-3, err.max()
    om = 2 * np.pi * np.array([50.0, F_ENCASED_MESH])
    dofs = ["in.Y", "out.Z", "m2.Y"]
    H, Hd = _frf(se, om, dofs), _frf(sed, om, dofs)
    assert np.abs(np.diagonal(H, axis1=1, axis2=2) / np.diagonal(Hd, axis1=1, axis2=2) - 1).max() < 5e-3
    with pytest.raises(ConfigError, match=r"n_isolators: 9 has no seats .*isolator_counts \[3, 6, 12\]"):
        sub.with_isolators(9)
    for bad in ([], [2, 3], [3.5], "abc", [19]):
        with pytest.raises(ConfigError, match="isolator_counts: must be a non-empty list of integers in 3..18"):
            check_counts(bad)
    assert Layout.from_dict(sub_layout.to_dict()).counts == (3, 6, 12)
    assert "counts" not in layout.to_dict()          # default layouts keep their cache keys


def test_out_of_core_factor_equals_in_core(tmp_path, monkeypatch):
    """MKL PARDISO's out-of-core mode (forced here; "auto" chooses it above the memory budget):
    same solutions as the in-core factor, its files in a private folder that free() removes."""
    import glob

    import scipy.sparse as sp

    from reduced_case.linalg import SPDSolver, factor_memory_budget_bytes

    m = 16
    L = sp.diags([-np.ones(m - 1), 2.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    I = sp.identity(m)
    K = (sp.kron(sp.kron(L, I), I) + sp.kron(sp.kron(I, L), I) + sp.kron(sp.kron(I, I), L) + 0.01 * sp.identity(m ** 3)).tocsr()
    B = np.random.default_rng(3).standard_normal((m ** 3, 5))
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile
    monkeypatch.setattr(tempfile, "tempdir", None)
    ref = SPDSolver(K, backend="pardiso", out_of_core="never")
    ooc = SPDSolver(K, backend="pardiso", out_of_core="always")
    assert ooc.out_of_core and not ref.out_of_core and ref.factor_memory_estimate > 0
    files = glob.glob(str(tmp_path / "pardiso-ooc-*" / "*"))
    assert files and sum(os.path.getsize(f) for f in files) >= 8 * 0.9 * ooc.nnz_factor   # the factor is on disk
    np.testing.assert_allclose(ooc.solve(B), ref.solve(B), rtol=1e-10, atol=1e-12)
    ooc.free()
    assert not glob.glob(str(tmp_path / "pardiso-ooc-*"))
    monkeypatch.setenv("REDUCED_CASE_FACTOR_MEMORY_GB", "1e-6")     # auto: over budget -> out of core
    assert factor_memory_budget_bytes() == int(1e-6 * 1024 ** 3)
    auto = SPDSolver(K, backend="pardiso")
    assert auto.out_of_core
    auto.free()
    monkeypatch.setenv("REDUCED_CASE_FACTOR_MEMORY_GB", "lots")
    with pytest.raises(ConfigError, match="REDUCED_CASE_FACTOR_MEMORY_GB"):
        SPDSolver(K, backend="pardiso")
    with pytest.raises(ConfigError, match="out_of_core: 'sometimes'"):
        SPDSolver(K, backend="pardiso", out_of_core="sometimes")


@pytest.mark.slow
def test_single_precision_factor_reduces_like_double(tiny, monkeypatch):
    """Single-precision PARDISO factors (the default from 0.25 M DOF on, forced here): the solves
    carry ~1e-4 errors, but every basis enters explicit Rayleigh-Ritz projections with the
    double-precision matrices, so the superelement equals the double-precision one far inside
    the 0.5 % the reduction is held to (measured ~1e-8 here; held to 1e-5: quadratic in the
    basis error)."""
    from reduced_case import linalg

    g, mesh, layout, case = tiny
    monkeypatch.setenv("REDUCED_CASE_SOLVER", "pardiso")
    monkeypatch.setenv("REDUCED_CASE_FACTOR_PRECISION", "double")
    dbl = TwinLayerCase.from_mesh(mesh, layout, cutoff_Hz=CUT, level1_factor=1.5)
    monkeypatch.setenv("REDUCED_CASE_FACTOR_PRECISION", "single")
    made = []
    real = linalg.SPDSolver

    class Spy(real):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            made.append(self)

    monkeypatch.setattr("reduced_case.reduction.SPDSolver", Spy)
    sgl = TwinLayerCase.from_mesh(mesh, layout, cutoff_Hz=CUT, level1_factor=1.5)
    assert made and all(s.precision == "single" and not s.exact for s in made), [(s.n, s.precision, s.precision_note) for s in made]
    assert all(1e-9 < s.solve_error < linalg.SINGLE_PRECISION_MAX_ERROR for s in made)   # really inexact
    for a, b in ((sgl.inner, dbl.inner), (sgl.outer, dbl.outer)):
        # converged: eigenvalues changed by < linalg.INEXACT_TOL (1e-4) in the last step, so
        # frequencies to half that at most (the change contracts by <= 0.06 per step, so they are
        # far closer; measured up to 1.07e-6 with 1e-5 on the run-to-run different tiny meshes);
        # above: the level-1 margin band, as it stands
        conv = b.mode_freqs_Hz <= CUT
        np.testing.assert_allclose(a.mode_freqs_Hz[conv], b.mode_freqs_Hz[conv], rtol=linalg.INEXACT_TOL / 2)
        # the band's values are not converged (by design): they agree only as far as the two
        # Krylov spaces do -- measured 2e-4 to 1.1e-3 at the top of the outer shell's band with
        # 16-column blocks on the (gmsh-threaded, so run-to-run different) tiny meshes
        np.testing.assert_allclose(a.mode_freqs_Hz, b.mode_freqs_Hz, rtol=1e-2)
    se, sed = sgl.with_isolators(12, 7.3e6, 6.6e5), dbl.with_isolators(12, 7.3e6, 6.6e5)
    below = sed.frequencies_Hz < CUT         # above the cutoff the frequencies are the basis's, not the case's
    np.testing.assert_allclose(se.frequencies_Hz[below], sed.frequencies_Hz[below], rtol=1e-5)
    om = 2 * np.pi * np.array([0.0, 50.0, F_ENCASED_MESH])
    dofs = ["in.Y", "out.Z", "m2.Y"]
    np.testing.assert_allclose(_frf(se, om, dofs), _frf(sed, om, dofs), rtol=1e-5, atol=1e-5 * np.abs(_frf(sed, om, dofs)).max())


def test_single_precision_falls_back_to_double_when_ill_conditioned():
    """A matrix too ill-conditioned for a single-precision factor is refactored in double
    (and says so); a bad precision name is a one-line error."""
    import scipy.sparse as sp

    from reduced_case.linalg import SINGLE_PRECISION_MAX_ERROR, SPDSolver

    m = 14
    n = m ** 3

    def laplacian(d0):         # 3-D Kronecker sum of a 1-D chain; end diagonals d0 (1: free ends)
        d = 2.0 * np.ones(m)
        d[[0, -1]] = d0
        L = sp.diags([-np.ones(m - 1), d, -np.ones(m - 1)], [-1, 0, 1])
        I = sp.identity(m)
        return (sp.kron(sp.kron(L, I), I) + sp.kron(sp.kron(I, L), I) + sp.kron(sp.kron(I, I), L)).tocsr()

    good = SPDSolver(laplacian(2.0), backend="pardiso", precision="single")
    assert good.precision == "single" and not good.exact and 1e-9 < good.solve_error < SINGLE_PRECISION_MAX_ERROR
    # free ends: the constant vector is a null vector; a 1e-9 grounding leaves cond ~ 1e10 (its
    # random-solve error alone, 7e-4, would pass: the refinement ratio, 1.0, refuses it)
    A = (laplacian(1.0) + 1e-9 * sp.identity(n)).tocsr()
    bad = SPDSolver(A, backend="pardiso", precision="single")
    assert bad.precision == "double" and bad.exact and "single-precision factor refused" in bad.precision_note
    x = np.random.default_rng(0).standard_normal(n)
    assert np.linalg.norm(bad.solve(A @ x) - x) / np.linalg.norm(x) < 1e-4
    with pytest.raises(SingularStiffness, match="singular"):       # a free body: refused, then named
        SPDSolver(laplacian(1.0), backend="pardiso", precision="single")
    with pytest.raises(ConfigError, match="precision: 'half'; choose auto, single or double"):
        SPDSolver(A, backend="pardiso", precision="half")


@pytest.mark.parametrize("backend", ["splu", "pardiso"])
def test_sparse_operator_and_sparse_right_hand_sides(backend, monkeypatch):
    """The sparse-times-block operator (MKL's sparse BLAS; row blocks in threads without MKL, as
    with REDUCED_CASE_SPMM=threads) equals scipy's product (vectors, column slices, float32,
    empty blocks), and a sparse right-hand side solves like its dense copy."""
    import scipy.sparse as sp

    from reduced_case.linalg import MKLSparse, ParallelSparse, SPDSolver, parallel

    if backend == "splu":
        monkeypatch.setenv("REDUCED_CASE_SPMM", "threads")

    rng = np.random.default_rng(5)
    n = 4000
    A = sp.random(n, n, density=2e-3, random_state=6, format="csr")
    A = (A + A.T + 10 * sp.identity(n)).tocsr()
    op = parallel(A)
    X = rng.standard_normal((n, 40))
    np.testing.assert_allclose(op @ X, A @ X, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(op @ X[:, 3:17], A @ X[:, 3:17], rtol=1e-12, atol=1e-12)   # (MKL: row stride, no copy)
    for Xv in (np.asfortranarray(X), X[:, ::-3], X[:, 5:6]):    # (copied, copied, strided)
        np.testing.assert_allclose(op @ Xv, A @ Xv, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(op @ X[:, 0], A @ X[:, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(op @ X.astype(np.float32), A @ X.astype(np.float32), rtol=1e-6, atol=1e-6)
    assert (op @ X[:, :0]).shape == (n, 0)
    assert isinstance(op, MKLSparse if backend == "pardiso" else ParallelSparse)   # MKL comes with pypardiso
    B = sp.random(n, 7, density=0.01, random_state=7, format="csc")
    sol = SPDSolver(A, backend=backend, precision="double")
    np.testing.assert_allclose(sol.solve(B), sol.solve(B.toarray()), rtol=1e-12, atol=1e-14)
    # in place: a Fortran-ordered column block in the factor's dtype is written by the solver
    # itself (the seat modes), any other ``out`` gets a copy; a wrong shape is refused
    ref = sol.solve(B.toarray())
    for order, dt in (("F", np.float64), ("C", np.float64), ("F", np.float32)):
        G = np.zeros((n, 10), dt, order=order)
        got = sol.solve(B, out=G[:, 2:9])
        assert np.shares_memory(got, G)
        np.testing.assert_allclose(G[:, 2:9], ref, rtol=1e-6 if dt == np.float32 else 1e-12, atol=1e-12)
        assert not G[:, [0, 1, 9]].any()
    with pytest.raises(ValueError, match="out: shape"):
        sol.solve(B, out=np.zeros((n, 6), order="F"))


def test_krylov_basis_chunks_products_and_a_refused_reservation(monkeypatch):
    """The eigen solver's growing basis (Fortran chunks, in-place GEMMs) gives the products of the
    stacked basis, with one chunk, several, and where the system refuses a chunk's reservation
    (no memory overcommit: then a chunk holds just the block appended)."""
    import reduced_case.linalg.eigen as S

    rng = np.random.default_rng(3)
    n = 3000
    Q = rng.standard_normal((n, 100))
    Y, A = rng.standard_normal((n, 7)), rng.standard_normal((100, 7))
    real_empty = np.empty

    def refuse_40(shape, *a, **kw):
        if kw.get("order") == "F" and isinstance(shape, tuple) and len(shape) == 2 and shape[1] == 40:
            raise MemoryError
        return real_empty(shape, *a, **kw)

    for chunk, refuse in ((None, False), (16, False), (40, False), (40, True)):
        if refuse:
            monkeypatch.setattr(S.np, "empty", refuse_40)
        b = S._Basis(n, 16, chunk)
        for j in range(0, 100, 16):
            b.append(Q[:, j:j + 16])
        monkeypatch.setattr(S.np, "empty", real_empty)
        assert b.m == 100
        widths = [16] * 6 + [4] if refuse else {None: [256], 16: [16] * 7, 40: [40] * 3}[chunk]
        assert [c.shape[1] for c in b.chunks] == widths
        np.testing.assert_allclose(b.T_dot(Y), Q.T @ Y, atol=1e-10)
        np.testing.assert_allclose(b.T_dot(Y, 37), Q[:, 37:].T @ Y, atol=1e-10)
        np.testing.assert_allclose(b.dot(A), Q @ A, atol=1e-10)
        for X in (rng.standard_normal((n, 7)), np.asfortranarray(rng.standard_normal((n, 7)))):   # in place / copy
            ref = X - Q[:, 37:] @ A[37:]
            b.subtract_dot(X, A[37:], 37)
            np.testing.assert_allclose(X, ref, atol=1e-10)
        np.testing.assert_array_equal(np.hstack(list(b.blocks(16))), Q)
        assert b.dot(np.zeros((100, 0))).shape == (n, 0)          # no mode below the cutoff
