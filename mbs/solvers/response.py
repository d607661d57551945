"""The one response type every solver returns: q(t), q̇(t) on named DOFs.

Coordinates are those of :mod:`mbs.model.elements` (differential stage in the carrier
frame, the rest fixed), whatever the solver did internally — the Exudyn
transient, which integrates in the inertial frame, transforms back before it
builds a :class:`Response`.  All post-processing (bearing forces, mesh forces,
LSC, spectra) is written once, in :mod:`mbs.post.results`, on this type.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.lines import Phasors
from ..model.system import LinearSystem


@dataclass
class Response:
    """q(t), q̇(t) on the model's DOFs.

    Frequency-domain solvers give ``lines`` (the full line spectrum of q, DC included) and leave
    the arrays ``q``/``qd`` to be evaluated on first access: post-processing asks only for the few
    rows it needs (:meth:`project`), which costs L·r·T instead of L·n·T."""

    system: LinearSystem
    t: np.ndarray               # (T,) s; t = 0 is the instant the carrier frame coincides with the fixed frame
    _q: np.ndarray | None       # (n, T) m (None: evaluated from ``lines`` on first access)
    _qd: np.ndarray | None      # (n, T) m/s
    q_static: np.ndarray        # (n,) the static solution X̄
    solver: str
    meta: dict = field(default_factory=dict)
    contact_loss: bool = False  # mesh forces clipped at zero (tooth separation) when True
    qdd: np.ndarray | None = None  # (n, T) m/s², when the solver has it exactly (else differentiated)
    lines: object | None = None    # the solver's line spectrum of q incl. DC (frequency-domain solvers)
    _phasors: object | None = field(default=None, repr=False, compare=False)   # cached factored exp(iωt) tables
    s: np.ndarray | None = None    # (T,) kinematic time [s]: the nominal motion's clock (s = t at constant speed)
    sdot: np.ndarray | None = None  # (T,) ds/dt, the speed ratio [-] (1 at constant speed)

    def __post_init__(self):
        if (self._q is None or self._qd is None) and self.lines is None:
            raise ValueError("Response: give q and qd, or the line spectrum")

    # -- the nominal motion: kinematic time and carrier angle -------------------------------
    @property
    def kinematic_time(self) -> np.ndarray:
        """s(t) [s]: mesh phases, errors and the carrier angle follow it (= t at constant speed)."""
        return self.t if self.s is None else self.s

    @property
    def speed_ratio(self) -> np.ndarray:
        """ṡ(t) [-]."""
        return np.ones_like(self.t) if self.sdot is None else self.sdot

    @property
    def phi(self) -> np.ndarray:
        """Carrier angle φ(t) = Ω·s(t) [rad]: the angle between the carrier frame and the fixed frame."""
        return self.system.Omega * self.kinematic_time

    @property
    def phidot(self) -> np.ndarray:
        """φ̇(t) = Ω·ṡ(t) [rad/s]."""
        return self.system.Omega * self.speed_ratio

    @property
    def q(self) -> np.ndarray:
        if self._q is None:
            self._q = self.lines.evaluate(self.t)
        return self._q

    @property
    def qd(self) -> np.ndarray:
        if self._qd is None:
            self._qd = self.lines.derivative().evaluate(self.t)
        return self._qd

    def project(self, R, order: int = 0) -> np.ndarray:
        """``R·q⁽ᵒʳᵈᵉʳ⁾(t)`` for a (r, n) matrix R: order 0 displacement [m], 1 velocity [m/s],
        2 acceleration [m/s²] (exact from the lines when the solver has them)."""
        R = np.atleast_2d(np.asarray(R, float))
        if self.lines is not None:
            freqs = self.lines.freqs
            amps = (self.lines.amps @ R.T) * ((2j * np.pi * freqs) ** order)[:, None]
            if self._phasors is None or self._phasors.freqs is not freqs:
                self._phasors = Phasors(freqs, self.t)
            return self._phasors.evaluate(amps)
        if order == 0:
            return R @ self.q
        if order == 1:
            return R @ self.qd
        return R @ self.acceleration()

    def acceleration(self, rows=None) -> np.ndarray:
        """q̈ on ``rows`` (slice or index array; all DOFs if None): exact from the lines when the solver
        has them, else the stored array, else a numerical derivative of q̇."""
        rows = slice(None) if rows is None else rows
        if self.lines is not None:
            return self.project(np.eye(self.system.n)[rows], 2)
        if self.qdd is not None:
            return self.qdd[rows]
        return np.gradient(self.qd[rows], self.t, axis=1)

    def dof(self, name: str) -> np.ndarray:
        i = self.system.index(name)
        return self.q[i] if self._q is not None else self.project(np.eye(1, self.system.n, i))[0]


def coupling_forces(resp: Response, couplings) -> dict[str, np.ndarray]:
    """Global (Z, Y) force histories [N] of the journal on its housing, shape (2, T), for each
    coupling (bearing or support), by its one law (:class:`mbs.model.coupling.Coupling`) at the
    response's carrier angle φ(t)."""
    couplings = list(couplings)
    if not couplings:
        return {}
    rows = np.vstack([np.vstack([c.Uj, c.Uh]) for c in couplings])
    RQ, RV = resp.project(rows), resp.project(rows, 1)
    phi = resp.phi
    cs, sn, pd = np.cos(phi), np.sin(phi), resp.phidot
    out = {}
    for i, c in enumerate(couplings):
        Pj, Ph = RQ[4 * i:4 * i + 2], RQ[4 * i + 2:4 * i + 4]
        Vj, Vh = RV[4 * i:4 * i + 2], RV[4 * i + 2:4 * i + 4]
        out[c.name] = c.force_global(Pj, Ph, Vj, Vh, cs, sn, pd)
    return out
