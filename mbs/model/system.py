"""ONE assembled linear system of the coupled gear train and case.

Equation of motion (named DOFs ``q``, frames as in :mod:`mbs.model.elements`)::

    M q̈ + (C_b(t) + C_m + Ω G) q̇ + (K_b(t) + K_m(t) − Ω² K_ω) q = F(t) − Σ_j w_j [k_j(t) ε_j(t) + c_j ε̇_j(t)]

with, for every mesh j, the coupling vector ``w_j`` (δ_j = w_j·q + ε_j) and
``K_m(t) = Σ_j k_j(t) w_j w_jᵀ``; every bearing and support is a :class:`mbs.model.coupling.Coupling`
whose generalised matrices form ``K_b, C_b`` — constant, except for fixed-frame elements on
carrier-frame bodies under the exact law, whose harmonics in the carrier angle (fH, 2fH) the
system keeps in ``frame_harmonics``.  ``K_b``, ``C_b`` here are the time averages.  This module is
the only place where those sums are formed; the Fourier, exact-periodic, modal and transient
solvers all read the resulting :class:`LinearSystem`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .coupling import Coupling, rigid_transport_rows
from gearbox_base.frames import J2, rot
from .lines import Lines
from .elements import GearTrain


@dataclass
class MeshCoupling:
    name: str
    stage: str
    kind: str
    planet: int
    w: np.ndarray            # (n,)
    k_mean: float            # N/m
    kappa: np.ndarray        # (H,) complex harmonics of k(t) at h·f_mesh
    f_mesh: float            # Hz
    c: float                 # N·s/m
    eps: Lines               # scalar lines of the mesh error ε(t) [m]

    def stiffness_lines(self) -> Lines:
        h = np.arange(1, len(self.kappa) + 1)
        return Lines.from_pairs(np.concatenate([[0.0], h * self.f_mesh]),
                                np.concatenate([[self.k_mean], self.kappa]))

    def stiffness(self, t: np.ndarray) -> np.ndarray:
        return self.stiffness_lines().evaluate(t)


@dataclass
class FrameHarmonic:
    """One periodic part of the bearing/support law: ``Re(K e^{i2πft})``, ``Re(C e^{i2πft})`` on the DOFs."""

    frequency: float         # Hz (h·|Ω|/2π)
    order: int               # h
    K: np.ndarray            # (n, n) complex
    C: np.ndarray


@dataclass
class LinearSystem:
    """Matrices on named DOFs and the coupling data every solver needs (SI units)."""

    dof_names: tuple[str, ...]
    M: np.ndarray
    G: np.ndarray            # gyroscopic (skew), multiplied by Ω
    Komega: np.ndarray       # centripetal, multiplied by Ω²
    Kb: np.ndarray           # bearings, couplings, supports, case (time average)
    Cb: np.ndarray
    Km: np.ndarray           # mean mesh stiffness Σ k̄ w wᵀ
    Cm: np.ndarray
    Omega: float             # carrier speed [rad/s]
    meshes: list[MeshCoupling]
    couplings: list[Coupling]
    forces: Lines            # external forcing lines (vector), incl. DC and rotating gravity
    frequencies_Hz: dict
    train: GearTrain | None = None
    frame_harmonics: list[FrameHarmonic] = field(default_factory=list)
    case_masters: dict = field(default_factory=dict)   # master name -> (xyz (3,), [6 DOF indices, −1: absent])

    @property
    def n(self) -> int:
        return len(self.dof_names)

    @property
    def bearings(self) -> list[Coupling]:
        return [c for c in self.couplings if c.kind == "bearing"]

    @property
    def supports(self) -> list[Coupling]:
        return [c for c in self.couplings if c.kind == "support"]

    @property
    def K(self) -> np.ndarray:
        """Mean (time-invariant) stiffness K_b + K̄_m − Ω² K_ω."""
        return self.Kb + self.Km - self.Omega ** 2 * self.Komega

    @property
    def D(self) -> np.ndarray:
        """Velocity matrix C_b + C_m + Ω G (time average)."""
        return self.Cb + self.Cm + self.Omega * self.G

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except AttributeError:
            self._index = {n: i for i, n in enumerate(self.dof_names)}
            return self._index[name]
        except KeyError:
            raise KeyError(f"no DOF named {name!r}") from None

    def coupling(self, name: str) -> Coupling:
        for c in self.couplings:
            if c.name == name:
                return c
        raise KeyError(f"no bearing or support named {name!r}")

    def mesh_rhs_lines(self, q_static: np.ndarray | None) -> Lines:
        """Σ_j −w_j [Δk_j(t)·(w_j·q̄) + k_j(t) ε_j(t) + c_j ε̇_j(t)] as vector lines (paper Eq. 27 RHS)."""
        if not self.meshes:
            return Lines.zero((self.n,))
        fs, amps, cols = [], [], []
        for j, m in enumerate(self.meshes):
            k = m.stiffness_lines()
            _, dk = k.split_dc()
            scalar = k.times(m.eps) + m.eps.derivative().times(Lines.from_pairs([0.0], [m.c]))
            if q_static is not None:
                scalar = scalar + dk.times(Lines.from_pairs([0.0], [float(m.w @ q_static)]))
            fs.append(scalar.freqs)
            amps.append(scalar.amps)
            cols.append(np.full(len(scalar.freqs), j))
        # merged as one (lines × meshes) table, then onto the DOFs in one product
        f, j = np.concatenate(fs), np.concatenate(cols)
        table = np.zeros((len(f), len(self.meshes)), complex)
        table[np.arange(len(f)), j] = np.concatenate(amps)
        per_mesh = Lines.from_pairs(f, table, (len(self.meshes),))
        return Lines(per_mesh.freqs, per_mesh.amps @ -np.array([m.w for m in self.meshes]))


class Assembler:
    """Builds a :class:`LinearSystem` from a :class:`GearTrain` (one place for every equation)."""

    def __init__(self, train: GearTrain):
        self.train = train
        names = []
        for b in train.bodies:
            names += [f"{b.name}.{d}" for d in b.dofs]
        self.case = train.case
        if self.case is not None:
            names += [f"case.{d}" for d in self.case.dof_names]
        self.dof_names = tuple(names)
        self.idx = {n: i for i, n in enumerate(names)}
        self.n = len(names)
        self.masters = self._case_masters()

    def _case_masters(self) -> dict:
        if self.case is None:
            return {}
        out = {}
        xyzs = np.asarray(self.case.master_xyz, float).reshape(-1, 3)
        for k, name in enumerate(self.case.master_names):
            xyz = xyzs[k] if k < len(xyzs) else np.zeros(3)
            # a superelement may carry only some of a master's six DOFs (e.g. translations): -1 = absent
            cols = [self.idx.get(f"case.{name}.{d}", -1) for d in ("X", "Y", "Z", "RX", "RY", "RZ")]
            if any(c >= 0 for c in cols):
                out[name] = (xyz, cols)
        return out

    # -- kinematic rows ------------------------------------------------------------------
    def point_rows(self, body_name: str, point: np.ndarray, station: float | None = None) -> np.ndarray:
        """(2, n) rows: displacement (in the body's frame) of material point ``point`` (stage frame) at
        axial ``station`` (None: the body's own) of a body."""
        b = self.train.body(body_name)
        R = np.zeros((2, self.n))
        if b.translation:
            Ra = rot(b.axis_angle)
            R[:, self.idx[f"{b.name}.H"]] = Ra[:, 0]
            R[:, self.idx[f"{b.name}.V"]] = Ra[:, 1]
        if b.tilt and station is not None:
            T = (station - b.station) * rot(b.axis_angle) @ J2
            R[:, self.idx[f"{b.name}.rH"]] = T[:, 0]
            R[:, self.idx[f"{b.name}.rV"]] = T[:, 1]
        if b.torsion:
            arm = np.asarray(point, float) - b.center
            R[:, self.idx[f"{b.name}.x"]] = J2 @ arm / b.r_ref
        return R

    def rotation_row(self, body_name: str) -> np.ndarray:
        b = self.train.body(body_name)
        r = np.zeros(self.n)
        r[self.idx[f"{b.name}.x"]] = 1.0 / b.r_ref
        return r

    def case_rows(self, masters, point_xyz: np.ndarray, transport: bool = True) -> np.ndarray:
        """(2, n) rows of the case's (H, V) = (Z, Y) motion at ``point_xyz``: the mean of the rigid
        transports of ``masters`` to it (``transport=False``: the mean of their translations).
        Zero for a rigid case (fixed in a solve)."""
        R = np.zeros((2, self.n))
        if self.case is None:
            return R
        for m in masters:
            if m not in self.masters:
                raise KeyError(f"the case has no master {m!r}; it has {', '.join(self.masters)}")
            xyz, cols = self.masters[m]
            rows = rigid_transport_rows(xyz, point_xyz if transport else xyz)
            for j, c in enumerate(cols):      # a master without rotation DOFs moves by its translation only
                if c >= 0:
                    R[:, c] += rows[:, j] / len(masters)
        return R

    def master_xyz(self, masters) -> np.ndarray:
        """Mean position of case masters [m]: the superelement's, or for a rigid case the geometry's
        (``GearTrain.case_points``)."""
        pts = {k: v[0] for k, v in self.masters.items()} if self.case is not None else self.train.case_points
        missing = [m for m in masters if m not in pts]
        if missing:
            raise KeyError(f"the case has no master {missing[0]!r}; it has {', '.join(pts) or 'none'}")
        return np.mean([np.asarray(pts[m], float) for m in masters], axis=0)

    # -- assembly ------------------------------------------------------------------------
    def inertia(self):
        """M, G, K_ω and the gravity/centrifugal/load forcing pairs (frequency, vector)."""
        tr, n, W = self.train, self.n, self.train.carrier_speed
        M, G, Kw = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        forcing = []
        for b in tr.bodies:
            rotating = b.frame == "carrier"
            if b.torsion:
                i = self.idx[f"{b.name}.x"]
                M[i, i] = b.m_eq
            if b.tilt:
                a, c = self.idx[f"{b.name}.rH"], self.idx[f"{b.name}.rV"]
                M[a, a] = M[c, c] = b.inertia_transverse
                if rotating:   # tilts in the rotating frame: (2I_d − I_p)ΩJ β̇ and (I_p − I_d)Ω² β
                    g = 2 * b.inertia_transverse - b.inertia
                    G[a, c], G[c, a] = -g, g
                    Kw[a, a] = Kw[c, c] = b.inertia_transverse - b.inertia
            if not b.translation:
                continue
            h, v = self.idx[f"{b.name}.H"], self.idx[f"{b.name}.V"]
            M[h, h] = M[v, v] = b.mass
            if rotating:
                G[h, v], G[v, h] = -2 * b.mass, 2 * b.mass
                Kw[h, h] = Kw[v, v] = b.mass
            # gravity along −V (fixed); in the carrier frame it turns at −Ω: lines at Ω/2π
            fg = np.zeros(n, complex)
            fg[h] = 1j * b.weight_mass * tr.gravity * np.exp(1j * b.axis_angle)
            fg[v] = -b.weight_mass * tr.gravity * np.exp(1j * b.axis_angle)
            forcing.append((W / (2 * math.pi) if rotating else 0.0, fg))
            if rotating and tr.centrifugal and np.any(b.center):
                fc = rot(b.axis_angle).T @ (b.mass * W ** 2 * b.center)
                vec = np.zeros(n)
                vec[h], vec[v] = fc
                forcing.append((0.0, vec))
        for ld in tr.loads:
            vec = np.zeros(n)
            vec[self.idx[f"{ld.body}.x"]] = ld.torque / tr.body(ld.body).r_ref
            forcing.append((0.0, vec))
        if self.case is not None and self.case.has_weight and tr.gravity:
            vec = np.zeros(n)
            vec[self.idx[f"case.{self.case.dof_names[0]}"]:] = self.case.gravity_load(tr.gravity)
            forcing.append((0.0, vec))
        return M, G, Kw, forcing

    def mesh_couplings(self) -> list[MeshCoupling]:
        tr, out = self.train, []
        for m in tr.meshes:
            st = tr.body(m.a).station
            w = m.direction @ (self.point_rows(m.a, m.point, st) - self.point_rows(m.b, m.point, st))
            if m.lever_arms is not None:  # lumped literature form: prescribed lever arms, sense from geometry
                for body, arm in zip((m.a, m.b), m.lever_arms):
                    j = self.idx[f"{body}.x"]
                    w[j] = math.copysign(arm / tr.body(body).r_ref, w[j])
            kappa = m.stiffness.complex_harmonics(m.phase)
            eps = Lines.from_pairs([f for f, _ in m.error_lines], [a for _, a in m.error_lines]) \
                if m.error_lines else Lines.zero()
            out.append(MeshCoupling(m.name, m.stage, m.kind, m.planet, w, m.stiffness.k_mean, kappa,
                                    m.frequency, m.damping, eps))
        return out

    def bearing_coupling(self, br) -> Coupling:
        tr = self.train
        jb = tr.body(br.journal)
        station = jb.station if br.station is None else br.station
        Uj = self.point_rows(br.journal, br.point, station)
        point_xyz = np.array([station, br.point[1], br.point[0]])
        if br.housing is None:
            Uh, ref, hxyz = np.zeros((2, self.n)), "ground", point_xyz
        elif br.housing.startswith("case:"):
            master = br.housing.split(":", 1)[1]
            Uh = self.case_rows([master], point_xyz, br.transport)
            hxyz = point_xyz if br.transport else self.master_xyz([master])
            ref = "case"
        else:
            Uh, ref, hxyz = self.point_rows(br.housing, br.point, station), "body", point_xyz
        return Coupling(br.name, "bearing", Uj, Uh, br.K, br.C, br.frame, jb.frame, np.asarray(br.offset, float),
                        tr.frame_coupling, br.report, dict(br.info), br.housing, ref, hxyz, br.journal)

    def support_coupling(self, s) -> Coupling:
        tr = self.train
        b = tr.body(s.body)
        Uj = self.point_rows(s.body, b.center, b.station)   # arm = 0: translation only
        point_xyz = np.array([b.station, b.center[1], b.center[0]])
        frame = s.frame or b.frame
        if s.reference == "ground":
            Uh = np.zeros((2, self.n))
        elif s.reference == "case":
            Uh = self.case_rows(s.masters, point_xyz) if s.masters else np.zeros((2, self.n))
            if frame == "carrier" and np.any(Uh):
                raise ValueError(f"support {s.name}: a carrier-frame spring cannot reference the (fixed) case")
        else:
            raise ValueError(f"support {s.name}: reference {s.reference!r}; choose case or ground")
        return Coupling(s.name, "support", Uj, Uh, s.k * np.eye(2), s.c * np.eye(2), frame, b.frame,
                        law=tr.frame_coupling, report=False, info={"reference": s.reference,
                                                                   "masters": list(s.masters)},
                        housing=None, reference=s.reference, housing_xyz=point_xyz, journal=s.body)

    def assemble(self) -> LinearSystem:
        tr, n = self.train, self.n
        W = tr.carrier_speed
        M, G, Kw, forcing = self.inertia()
        meshes = self.mesh_couplings()
        Km, Cm = np.zeros((n, n)), np.zeros((n, n))
        for m in meshes:
            Km += m.k_mean * np.outer(m.w, m.w)
            Cm += m.c * np.outer(m.w, m.w)
        Kb, Cb = np.zeros((n, n)), np.zeros((n, n))
        couplings = [self.bearing_coupling(br) for br in tr.bearings] + [self.support_coupling(s) for s in tr.supports]
        periodic: dict[int, list] = {}
        fH = abs(W) / (2 * math.pi)
        for c in couplings:
            for h, Kh, Ch in c.harmonics(W):
                if h == 0:
                    Kb += Kh
                    Cb += Ch
                else:
                    acc = periodic.setdefault(h, [np.zeros((n, n), complex), np.zeros((n, n), complex)])
                    acc[0] += Kh if W >= 0 else np.conj(Kh)
                    acc[1] += Ch if W >= 0 else np.conj(Ch)
            for h, vec in c.offset_force_lines():
                forcing.append((h * fH, vec if W >= 0 else np.conj(vec)))
        for s in tr.torsion_springs:
            w = self.rotation_row(s.a) - (self.rotation_row(s.b) if s.b else 0.0)
            Kb += s.k * np.outer(w, w)
            Cb += s.c * np.outer(w, w)
        if self.case is not None:
            sl = slice(self.idx[f"case.{self.case.dof_names[0]}"], n)
            M[sl, sl] += self.case.M
            Kb[sl, sl] += self.case.K
            Cb[sl, sl] += self.case.C
        # round-off harmonics (an isotropic film: R(φ)ᵀkR(φ) = k) are dropped, relative to the mean's scale
        scale_K, scale_C = np.abs(Kb).max(initial=0.0), np.abs(Cb).max(initial=0.0)
        harmonics = [FrameHarmonic(h * fH, h, K, C) for h, (K, C) in sorted(periodic.items())
                     if np.abs(K).max() > 1e-12 * scale_K or np.abs(C).max() > 1e-12 * scale_C]
        forces = Lines.from_pairs([f for f, _ in forcing], np.array([a for _, a in forcing], complex).reshape(len(forcing), n),
                                  (n,)) if forcing else Lines.zero((n,))
        return LinearSystem(self.dof_names, M, G, Kw, Kb, Cb, Km, Cm, W, meshes, couplings, forces,
                            dict(tr.frequencies_Hz), tr, harmonics, dict(self.masters))


def assemble(train: GearTrain) -> LinearSystem:
    """Assemble the linear system of a gear train (see module docstring)."""
    return Assembler(train).assemble()
