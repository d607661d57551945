"""FE assembly checks: quadrature, rigid-body modes, patch test, mass, analytic bar/beam convergence."""
import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from reduced_case import fe


@pytest.mark.parametrize("degree", [1, 2, 5])
def test_quadrature_exact_for_monomials(degree):
    xi, w = fe.quadrature(degree)
    # integral over the unit tet of x^a y^b z^c = a! b! c! / (a+b+c+3)!
    for a in range(degree + 1):
        for b in range(degree + 1 - a):
            for c in range(degree + 1 - a - b):
                exact = math.factorial(a) * math.factorial(b) * math.factorial(c) / math.factorial(a + b + c + 3)
                num = np.sum(w * xi[:, 0] ** a * xi[:, 1] ** b * xi[:, 2] ** c)
                assert num == pytest.approx(exact, rel=1e-12, abs=1e-15)


def _box(order, n=(4, 2, 2), L=(1.0, 0.5, 0.4), perturb=0.0):
    nodes, el = fe.box_tet4(L, n)
    if perturb:  # distort interior vertices to make the patch test meaningful
        rng = np.random.default_rng(0)
        h = min(l / k for l, k in zip(L, n))
        inner = np.all((nodes > 1e-9) & (nodes < np.array(L) - 1e-9), axis=1)
        nodes = nodes.copy()
        nodes[inner] += perturb * h * rng.uniform(-1, 1, (inner.sum(), 3))
    if order == 2:
        nodes, el = fe.tet4_to_tet10(nodes, el)
    return nodes, el


@pytest.mark.parametrize("order", [1, 2])
def test_rigid_body_modes_and_mass(order):
    nodes, el = _box(order, perturb=0.2)
    K, M = fe.assemble(nodes, el)
    R = fe.rigid_body_modes(nodes, ref=(0.3, 0.1, 0.2))
    assert np.abs(K @ R).max() < 1e-6 * abs(K).max()
    # exactly six zero eigenvalues of the free body
    import scipy.linalg as sla
    vals = sla.eigvalsh(K.toarray(), M.toarray())
    assert np.sum(np.abs(vals) < 1e-6 * vals.max()) == 6
    vol = fe.element_volumes(nodes, el).sum()
    assert vol == pytest.approx(1.0 * 0.5 * 0.4, rel=1e-12)
    for i in range(3):
        e = np.zeros(K.shape[0]); e[i::3] = 1
        assert e @ M @ e == pytest.approx(fe.STEEL.rho * vol, rel=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_patch_test_linear_field(order):
    nodes, el = _box(order, n=(3, 3, 3), L=(1, 1, 1), perturb=0.25)
    K, _ = fe.assemble(nodes, el)
    A = np.array([[1e-3, 2e-4, -3e-4], [5e-4, -2e-3, 1e-4], [0.0, 7e-4, 1.5e-3]])
    u = (nodes @ A.T + np.array([1e-3, 0, -2e-3])).ravel()
    f = (K @ u).reshape(-1, 3)
    interior = np.all((nodes > 1e-9) & (nodes < 1 - 1e-9), axis=1)
    assert interior.sum() > 0
    assert np.abs(f[interior]).max() < 1e-8 * np.abs(f).max()
    # quadratic field is also represented exactly by Tet10: its energy equals the analytic one
    if order == 2:
        lam, mu = fe.STEEL.lame
        eps = 0.5 * (A + A.T)
        w_exact = 0.5 * (lam * np.trace(eps) ** 2 + 2 * mu * np.sum(eps * eps)) * 1.0
        assert 0.5 * u @ (K @ u) == pytest.approx(w_exact, rel=1e-10)


def _cantilever_f1(order, n):
    L, h = 1.0, 0.05
    nodes, el = fe.box_tet4((L, h, h), n)
    if order == 2:
        nodes, el = fe.tet4_to_tet10(nodes, el)
    K, M = fe.assemble(nodes, el)
    fixed = np.where(nodes[:, 0] < 1e-9)[0]
    mask = np.ones(K.shape[0], bool)
    mask[(3 * fixed[:, None] + np.arange(3)).ravel()] = False
    Kf, Mf = K[mask][:, mask], M[mask][:, mask]
    w2 = spla.eigsh(Kf.tocsc(), 2, Mf.tocsc(), sigma=0, which="LM", return_eigenvectors=False)
    return np.sqrt(np.min(w2)) / (2 * np.pi)


def test_cantilever_bending_converges_to_analytic():
    E, rho, h, L = fe.STEEL.E, fe.STEEL.rho, 0.05, 1.0
    I, A = h ** 4 / 12, h * h
    f_eb = 1.875104068711961 ** 2 / (2 * np.pi * L ** 2) * math.sqrt(E * I / (rho * A))
    f_tet10 = [_cantilever_f1(2, n) for n in [(10, 1, 1), (20, 2, 2)]]
    f_tet4 = [_cantilever_f1(1, n) for n in [(20, 2, 2), (40, 4, 4)]]
    err10 = [abs(f / f_eb - 1) for f in f_tet10]
    err4 = [abs(f / f_eb - 1) for f in f_tet4]
    assert err10[1] < err10[0] and err4[1] < err4[0]
    assert err10[1] < 0.01         # Tet10 within 1 % of Euler-Bernoulli at L/h = 20
    assert err4[1] > 3 * err10[1]  # linear tetrahedra are much stiffer in bending


def test_free_free_bar_axial_mode():
    L, h = 1.0, 0.04
    nodes, el = fe.tet4_to_tet10(*fe.box_tet4((L, h, h), (16, 1, 1)))
    K, M = fe.assemble(nodes, el)
    f_axial = math.sqrt(fe.STEEL.E / fe.STEEL.rho) / (2 * L)
    w2 = spla.eigsh(K.tocsc(), 6, M.tocsc(), sigma=(2 * np.pi * f_axial) ** 2, which="LM", return_eigenvectors=False)
    f = np.sqrt(np.abs(w2)) / (2 * np.pi)
    assert np.min(np.abs(f / f_axial - 1)) < 2e-3


def test_inverted_elements_are_flipped():
    nodes, el = fe.tet4_to_tet10(*fe.box_tet4((1, 1, 1), (1, 1, 1)))
    bad = el.copy()
    bad[:, [1, 2]] = bad[:, [2, 1]]
    bad[:, [4, 6]] = bad[:, [6, 4]]
    bad[:, [8, 9]] = bad[:, [9, 8]]
    fixed = fe.check_orientation(nodes, bad)
    assert (fe.element_volumes(nodes, fixed) > 0).all()
    with pytest.raises(ValueError, match="Jacobian"):
        fe.assemble(nodes, bad)


@pytest.mark.parametrize("order", [1, 2])
def test_pattern_assembly_equals_triplet_sum(order):
    """The pattern-based scatter (node adjacency built once, values summed into its 3x3 blocks,
    small chunks so that elements of one node pair fall into different chunks) equals the plain
    triplet sum of the same element matrices on a randomly renumbered mesh."""
    nodes, el = _box(order, n=(3, 2, 2), perturb=0.2)
    perm = np.random.default_rng(3).permutation(len(nodes))      # scatter must not rely on node order
    inv = np.argsort(perm)
    nodes, el = nodes[perm], inv[el]
    K, M = fe.assemble(nodes, el, chunk=7)
    Ke, me = fe.element_matrices(nodes[el])
    nn = el.shape[1]
    dof = (3 * el[:, :, None] + np.arange(3)).reshape(len(el), 3 * nn)
    rows, cols = np.repeat(dof, 3 * nn, axis=1).ravel(), np.tile(dof, (1, 3 * nn)).ravel()
    K_ref = sp.coo_matrix((Ke.reshape(-1), (rows, cols)), shape=K.shape).tocsr()
    m_ref = sp.coo_matrix((me.ravel(), (np.repeat(el, nn, axis=1).ravel(), np.tile(el, (1, nn)).ravel())),
                          shape=(len(nodes),) * 2)
    M_ref = sp.kron(m_ref, sp.identity(3)).tocsr()
    assert abs(K - K_ref).max() <= 1e-12 * abs(K_ref).max()
    assert abs(M - M_ref).max() <= 1e-12 * abs(M_ref).max()
    assert abs(K - K.T).max() == 0.0                              # exactly symmetric, no K + K^T pass
