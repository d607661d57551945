"""Vectorised isoparametric FE assembly of stiffness and consistent mass (Tet4, Tet10).

No Python loop over elements: shape-function gradients are evaluated for a chunk of
elements at all quadrature points at once (batched ``matmul``) and scattered into a CSR matrix.

Node order of the quadratic tetrahedron is the VTK / meshio order::

    0..3 vertices, 4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3)

(gmsh swaps the last two; :mod:`reduced_case.mesh_io` converts).  DOF ``3*node + i``
with ``i`` = x, y, z.  Mass is assembled as a scalar matrix ``m`` and expanded as
``kron(m, I3)`` (exactly the consistent mass of a vector field).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

TET10_EDGES = np.array([(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)])


@dataclass(frozen=True)
class Material:
    E: float = 2.05e11   # Pa (2.05e5 MPa, paper)
    nu: float = 0.3
    rho: float = 7900.0  # kg/m^3

    @property
    def lame(self) -> tuple[float, float]:
        lam = self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))
        mu = self.E / (2 * (1 + self.nu))
        return lam, mu


STEEL = Material()


# --------------------------------------------------------------------------- quadrature
def _perm_points(a: float, b: float, kind: str) -> np.ndarray:
    if kind == "4":  # (a, a, a, b) permutations, barycentric
        return np.array([[b, a, a, a], [a, b, a, a], [a, a, b, a], [a, a, a, b]])
    if kind == "6":  # (a, a, b, b)
        return np.array([[a, a, b, b], [a, b, a, b], [a, b, b, a], [b, a, a, b], [b, a, b, a], [b, b, a, a]])
    raise ValueError(kind)


def quadrature(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (natural coords xi, eta, zeta) and weights (sum 1/6) exact to ``degree``."""
    if degree <= 1:
        lam = np.array([[0.25, 0.25, 0.25, 0.25]])
        w = np.array([1 / 6])
    elif degree == 2:
        a, b = 0.1381966011250105, 0.5854101966249685
        lam = _perm_points(a, b, "4")
        w = np.full(4, 1 / 24)
    elif degree <= 5:  # 14-point rule, positive weights, degree 5
        a1, a2, b = 0.0927352503108912, 0.3108859192633006, 0.0455037041256496
        lam = np.vstack([_perm_points(a1, 1 - 3 * a1, "4"), _perm_points(a2, 1 - 3 * a2, "4"),
                         _perm_points(b, 0.5 - b, "6")])
        w = np.concatenate([np.full(4, 0.01224884051939366), np.full(4, 0.01878132095300264),
                            np.full(6, 0.007091003462846911)])
    else:
        raise ValueError(f"no tetrahedron rule of degree {degree}")
    return lam[:, 1:].copy(), w


# --------------------------------------------------------------------------- shape functions
def shape_functions(n_nodes: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """N (nq, nn) and dN/dxi (nq, nn, 3) at natural points ``xi`` (nq, 3)."""
    xi = np.atleast_2d(xi)
    nq = len(xi)
    L = np.column_stack([1 - xi.sum(1), xi])                      # (nq, 4)
    dL = np.array([[-1.0, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]])  # (4, 3)
    if n_nodes == 4:
        return L, np.broadcast_to(dL, (nq, 4, 3)).copy()
    if n_nodes != 10:
        raise ValueError(f"tetrahedra with {n_nodes} nodes are not supported (4 or 10)")
    N = np.empty((nq, 10))
    dN = np.empty((nq, 10, 3))
    N[:, :4] = L * (2 * L - 1)
    dN[:, :4, :] = (4 * L - 1)[:, :, None] * dL[None]
    a, b = TET10_EDGES[:, 0], TET10_EDGES[:, 1]
    N[:, 4:] = 4 * L[:, a] * L[:, b]
    dN[:, 4:, :] = 4 * (L[:, b, None] * dL[a][None] + L[:, a, None] * dL[b][None])
    return N, dN


def _jacobian(X: np.ndarray, dN: np.ndarray) -> np.ndarray:
    """X (ne, nn, 3), dN (nq, nn, 3) -> J (ne, nq, 3, 3), J[k, j] = d x_j / d xi_k."""
    return np.matmul(dN.transpose(0, 2, 1)[None], X[:, None])


def _det3(J: np.ndarray) -> np.ndarray:
    """Determinants of stacked 3x3 matrices (closed form; LAPACK per 3x3 is far slower)."""
    return (J[..., 0, 0] * (J[..., 1, 1] * J[..., 2, 2] - J[..., 1, 2] * J[..., 2, 1])
            - J[..., 0, 1] * (J[..., 1, 0] * J[..., 2, 2] - J[..., 1, 2] * J[..., 2, 0])
            + J[..., 0, 2] * (J[..., 1, 0] * J[..., 2, 1] - J[..., 1, 1] * J[..., 2, 0]))


def _inv3(J: np.ndarray, det: np.ndarray) -> np.ndarray:
    """Inverses of stacked 3x3 matrices from the adjugate."""
    A = np.empty_like(J)
    for i in range(3):
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            A[..., j, i] = J[..., i1, j1] * J[..., i2, j2] - J[..., i1, j2] * J[..., i2, j1]
    with np.errstate(divide="ignore", invalid="ignore"):
        return A / det[..., None, None]


def _geometry(X: np.ndarray, dN: np.ndarray):
    """X (ne, nn, 3), dN (nq, nn, 3) -> detJ (ne, nq), dN/dx (ne, nq, nn, 3)."""
    J = _jacobian(X, dN)
    detJ = _det3(J)
    G = np.matmul(dN[None], _inv3(J, detJ).transpose(0, 1, 3, 2))   # dN/dx = dN/dxi @ inv(J)^T
    return detJ, G


def element_volumes(nodes: np.ndarray, elems: np.ndarray) -> np.ndarray:
    nn = elems.shape[1]
    xi, w = quadrature(2)
    _, dN = shape_functions(nn, xi)
    return _det3(_jacobian(nodes[elems], dN)) @ w


def check_orientation(nodes: np.ndarray, elems: np.ndarray) -> np.ndarray:
    """Return elements with positive Jacobian, flipping inverted ones (swap vertices 1, 2)."""
    X = nodes[elems[:, :4]]
    vol = np.einsum("ij,ij->i", np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), X[:, 3] - X[:, 0])
    bad = vol < 0
    if bad.any():
        elems = elems.copy()
        if elems.shape[1] == 4:
            perm = [0, 2, 1, 3]
        else:  # swap vertices 1<->2: edges (0,1)<->(0,2), (1,3)<->(2,3), (1,2) stays
            perm = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]
        elems[bad] = elems[bad][:, perm]
    return elems


def straighten_invalid(nodes: np.ndarray, elems: np.ndarray) -> tuple[np.ndarray, int]:
    """Move the mid-edge nodes of Tet10 elements whose Jacobian is non-positive at any
    quadrature point back to the straight edge midpoints (coarse curved meshes).
    Returns the new node array and the number of elements straightened."""
    if elems.shape[1] != 10:
        return nodes, 0
    nodes = np.array(nodes, float)
    total = 0
    for _ in range(3):
        bad = np.zeros(len(elems), bool)
        for deg in (2, 5):
            xi, _ = quadrature(deg)
            _, dN = shape_functions(10, xi)
            for s in range(0, len(elems), 50000):
                detJ = _det3(_jacobian(nodes[elems[s:s + 50000]], dN))
                bad[s:s + 50000] |= (detJ <= 0).any(axis=1)
        if not bad.any():
            break
        total += int(bad.sum())
        eb = elems[bad]
        for k, (a, b) in enumerate(TET10_EDGES):
            nodes[eb[:, 4 + k]] = 0.5 * (nodes[eb[:, a]] + nodes[eb[:, b]])
    return nodes, total


# --------------------------------------------------------------------------- assembly
def node_pattern(elems: np.ndarray, n_nodes: int) -> tuple[sp.csr_matrix, np.ndarray]:
    """Node-to-node adjacency (CSR, sorted, both triangles) of the element connectivity -- the
    block pattern shared by K (3x3 blocks) and the scalar mass matrix -- and the position in it
    of every element node pair (a, b), (ne * nn * nn,) in element order.  One sort of the pair
    keys ``a * n + b`` gives both (faster than a sparse-matrix pattern and a binary search per pair)."""
    e64 = np.asarray(elems, np.int64)
    pair = (e64[:, :, None] * n_nodes + e64[:, None, :]).ravel()
    keys, pos = np.unique(pair, return_inverse=True)
    del pair
    rows, cols = np.divmod(keys, n_nodes)
    indptr = np.zeros(n_nodes + 1, np.int64)
    np.cumsum(np.bincount(rows, minlength=n_nodes), out=indptr[1:])
    pattern = sp.csr_matrix((np.ones(len(keys), np.int8), cols, indptr),
                            shape=(n_nodes, n_nodes))
    return pattern, pos.ravel()


def _scatter(data: np.ndarray, pos: np.ndarray, vals: np.ndarray) -> None:
    """data[pos] += vals with repeated positions; data (nnzb, k), vals (m, k).  One unbuffered
    ``add.at`` on the flat arrays (numpy's fast path for a 1-D index)."""
    k = data.shape[1]
    idx = (pos[:, None] * k + np.arange(k)).ravel() if k > 1 else pos
    np.add.at(data.reshape(-1), idx, vals.reshape(-1))


def element_matrices(X: np.ndarray, material: Material = STEEL) -> tuple[np.ndarray, np.ndarray]:
    """Element stiffness (ne, nn, 3, nn, 3) -- index (e, a, i, b, j): node a direction i by node
    b direction j, exactly symmetric -- and scalar consistent mass (ne, nn, nn) of elements
    with node coordinates X (ne, nn, 3); nn = 4 (Tet4) or 10 (Tet10)."""
    ne, nn = X.shape[:2]
    lam, mu = material.lame
    xk, wk = quadrature(2 if nn == 10 else 1)
    xm, wm = quadrature(5 if nn == 10 else 2)
    _, dNk = shape_functions(nn, xk)
    Nm, dNm = shape_functions(nn, xm)
    detJ, G = _geometry(X, dNk)
    if (detJ <= 0).any():
        raise ValueError(f"mesh: {int((detJ <= 0).sum())} element quadrature points with non-positive Jacobian (inverted or degenerate tetrahedra)")
    wG = G * (detJ * wk)[:, :, None, None]
    # T1[e, a, i, b, j] = sum_q wG[e, q, a, i] G[e, q, b, j]  (one batched matmul per chunk)
    T1 = np.matmul(wG.reshape(ne, len(wk), 3 * nn).transpose(0, 2, 1),
                   G.reshape(ne, len(wk), 3 * nn)).reshape(ne, nn, 3, nn, 3)
    S = np.einsum("eaibi->eab", T1)
    # Ke = lam T1 + mu T1(a j b i) + mu S (x) I, formed in place (no full-size temporaries)
    Ke = np.multiply(T1, lam)
    Ke += mu * T1.transpose(0, 1, 4, 3, 2)
    del T1
    for i in range(3):
        Ke[:, :, i, :, i] += mu * S
    Ke += Ke.transpose(0, 3, 4, 1, 2).copy()                 # exactly symmetric element matrices
    Ke *= 0.5
    detM = _det3(_jacobian(X, dNm))                          # (the mass needs no gradients)
    me = material.rho * np.matmul(Nm.T[None] * (detM * wm)[:, None, :], Nm[None])
    return Ke, me


def assemble(nodes: np.ndarray, elems: np.ndarray, material: Material = STEEL,
             chunk: int = 20000, progress=None) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Stiffness K and consistent mass M (CSR, 3 DOF per node) of a Tet4 / Tet10 mesh.

    The node adjacency is built once; element matrices are summed straight into the
    3x3-block values of that pattern (K) and into the scalar mass pattern (M = m (x) I3),
    chunk by chunk -- no triplet list of the whole mesh and no repeated sparse additions
    (paper-scale meshes: memory stays at about the size of the result).
    ``progress(done, total)`` is called after each chunk if given.
    """
    nodes = np.asarray(nodes, float)
    elems = np.asarray(elems)
    ne, nn = elems.shape
    n_nodes = len(nodes)
    pattern, positions = node_pattern(elems, n_nodes)
    nnzb = pattern.nnz
    kdata = np.zeros((nnzb, 9))
    mdata = np.zeros((nnzb, 1))
    for s in range(0, ne, chunk):
        e = slice(s, min(s + chunk, ne))
        Ke, me = element_matrices(nodes[elems[e]], material)
        pos = positions[e.start * nn * nn:e.stop * nn * nn]
        _scatter(kdata, pos, Ke.transpose(0, 1, 3, 2, 4).reshape(-1, 9))   # (e, a, b, i, j) blocks
        del Ke
        _scatter(mdata, pos, me.reshape(-1, 1))
        if progress is not None:
            progress(min(s + chunk, ne), ne)
    del positions
    K = sp.bsr_matrix((kdata.reshape(nnzb, 3, 3), pattern.indices, pattern.indptr),
                      shape=(3 * n_nodes, 3 * n_nodes)).tocsr()
    del kdata
    m = sp.csr_matrix((mdata[:, 0], pattern.indices, pattern.indptr), shape=(n_nodes, n_nodes))
    M = sp.kron(m, sp.identity(3, format="csr"), format="csr")
    K.sort_indices()
    M.sort_indices()
    return K, M


def rigid_body_modes(nodes: np.ndarray, ref=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(3n, 6) displacement fields of unit translations and small rotations about ``ref``."""
    r = np.asarray(nodes, float) - np.asarray(ref, float)
    n = len(r)
    R = np.zeros((n, 3, 6))
    R[:, 0, 0] = R[:, 1, 1] = R[:, 2, 2] = 1.0
    # u = theta x r
    R[:, 1, 3], R[:, 2, 3] = -r[:, 2], r[:, 1]
    R[:, 0, 4], R[:, 2, 4] = r[:, 2], -r[:, 0]
    R[:, 0, 5], R[:, 1, 5] = -r[:, 1], r[:, 0]
    return R.reshape(3 * n, 6)


# --------------------------------------------------------------------------- simple meshes for tests
def box_tet4(L=(1.0, 0.1, 0.1), n=(10, 1, 1), origin=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Structured Tet4 mesh of a box (each hexahedron into 6 tetrahedra, conforming)."""
    nx, ny, nz = n
    xs = [np.linspace(o, o + l, k + 1) for o, l, k in zip(origin, L, n)]
    X, Y, Z = np.meshgrid(*xs, indexing="ij")
    nodes = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    idx = np.arange(nodes.shape[0]).reshape(nx + 1, ny + 1, nz + 1)
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    c = [idx[i + a, j + b, k + d] for a, b, d in
         [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]]
    tets = []  # Kuhn subdivision along the 0-6 diagonal
    for a, b, d in [(1, 2, 6), (2, 3, 6), (3, 7, 6), (7, 4, 6), (4, 5, 6), (5, 1, 6)]:
        tets.append(np.column_stack([c[0], c[a], c[b], c[d]]))
    elems = np.vstack(tets)
    return nodes, check_orientation(nodes, elems)


def tet4_to_tet10(nodes: np.ndarray, elems: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Add straight mid-edge nodes (VTK order)."""
    edges = elems[:, TET10_EDGES].reshape(-1, 2)
    edges_sorted = np.sort(edges, axis=1)
    uniq, inv = np.unique(edges_sorted, axis=0, return_inverse=True)
    mids = 0.5 * (nodes[uniq[:, 0]] + nodes[uniq[:, 1]])
    new_nodes = np.vstack([nodes, mids])
    mid_idx = len(nodes) + inv.reshape(-1, 6)
    return new_nodes, np.hstack([elems, mid_idx])
