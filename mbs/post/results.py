"""ONE results schema for every solver: bearing forces, mesh forces, LSC, RMS, spectra.

Everything here is computed from a :class:`~mbs.solvers.response.Response` and the
:class:`~mbs.model.system.LinearSystem` it belongs to — the mesh and bearing
definitions are the system's own (no equation is retyped).

Definitions
-----------
* Bearing force: the force the journal exerts on its housing, by the element's one
  law (:class:`mbs.model.coupling.Coupling`: ``K u + C u̇``, static + dynamic) at the
  response's carrier angle φ(t), reported in the global frame as ``Z`` (= H) and
  ``Y`` (= V).
* Mesh force (paper Eq. 14): ``P = k(t)·(w·q + ε) + c·(w·q̇ + ε̇)``, clipped at
  zero only if the solver modelled tooth separation.
* LSC (paper Eq. 28–30), variant implemented: for mesh period k of the stage's
  mesh frequency and planet i, ``b_i(k) = N·max_k(P_i) / Σ_j max_k(P_j)``; the
  planet's LSC is ``max_k |b_i(k) − 1| + 1`` and the stage's ``B`` is the
  largest over its planets and both mesh kinds.  Only complete periods count.
* RMS resultant (Eq. 31): ``RMS(√(F_Y² + F_Z²))`` over the window.
* Spectra: single-sided amplitude spectra of the dynamic part (mean removed),
  Hann window with amplitude correction.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gearbox_base.atomic import atomic_output, atomic_write_text
from .metrics import DIRECTIONS, force_record, rms_dynamic
from ..solvers.response import Response, coupling_forces
from .saved import SavedResults, load_results
from .spectra import bearing_rms_by_group
from .view import ResultsView, amplitude_spectrum
from .. import __version__


def bearing_forces(resp: Response) -> dict[str, np.ndarray]:
    """Global (Z, Y) bearing force histories [N], shape (2, T), per reported bearing."""
    return coupling_forces(resp, [b for b in resp.system.bearings if b.report])


def foundation_force(resp: Response, bearing: dict | None = None) -> tuple[np.ndarray | None, np.ndarray, str]:
    """Force transmitted to the foundation (ship structure), global (Z, Y) [N], shape (2, T).

    * rigid case: every bearing and support whose housing is the case or ground passes its force on;
    * reduced case: the superelement's foundation recovery ``F = K_f q + C_f q̇ + M_f q̈`` (feet), which
      carries every element referenced to the case, plus the elements referenced to ground.
    Returns (foundation force or None if the case has no recovery matrices, the force entering the
    support structure — every element into the case or ground, the transmissibility's reference — and
    the method).
    """
    sysm = resp.system
    into = [c for c in sysm.couplings if c.reference in ("case", "ground")]
    known = bearing if bearing is not None else {}
    missing = [c for c in into if c.name not in known]
    forces = {**known, **coupling_forces(resp, missing)}
    entering = np.zeros((2, len(resp.t)))
    grounded = np.zeros_like(entering)
    for c in into:
        entering += forces[c.name]
        if c.reference == "ground":
            grounded += forces[c.name]
    case = sysm.train.case if sysm.train is not None else None
    if case is None:
        return entering, entering, "rigid case: bearing and support forces into the case and ground"
    if getattr(case, "foundation_K", None) is None:
        return None, entering, "reduced case without foundation recovery matrices"
    sl = slice(sysm.index(f"case.{case.dof_names[0]}"), sysm.n)
    Kf, Cf, Mf = (np.zeros((3, sysm.n)) for _ in range(3))
    Kf[:, sl], Cf[:, sl], Mf[:, sl] = case.foundation_K, case.foundation_C, case.foundation_M
    Fc = resp.project(Kf) + resp.project(Cf, 1) + resp.project(Mf, 2)
    Fc += case.foundation_weight_offset(sysm.train.gravity)[:, None]   # its own weight, distributed and on the feet
    return np.vstack([Fc[2], Fc[1]]) + grounded, entering, "reduced case: feet reaction recovery + elements to ground"


def mesh_forces(resp: Response) -> dict[str, np.ndarray]:
    """Dynamic mesh force histories P_i(t) [N] (paper Eq. 14)."""
    out = {}
    meshes = resp.system.meshes
    if not meshes:
        return out
    W = np.array([m.w for m in meshes])
    D, DD = resp.project(W), resp.project(W, 1)     # one pass over the lines for all meshes
    s, sd = resp.kinematic_time, resp.speed_ratio   # k(t), ε(t) follow the nominal motion
    for j, m in enumerate(meshes):
        delta = D[j] + m.eps.evaluate(s)
        ddelta = DD[j] + sd * m.eps.derivative().evaluate(s)
        P = m.stiffness(s) * delta + m.c * ddelta
        if resp.contact_loss:
            P = np.maximum(P, 0.0)
        out[m.name] = P
    return out


def load_sharing(P: np.ndarray, t: np.ndarray, f_mesh: float) -> np.ndarray:
    """b_i(k) of Eq. 28–29: (N_planets, n_periods) from mesh forces P (N_planets, T)."""
    n = P.shape[0]
    k = np.floor((t - t[0]) * f_mesh + 1e-9).astype(int)
    n_full = int(k[-1])  # the last, possibly partial, period is dropped
    if n_full < 1:
        raise ValueError("load sharing needs at least one complete mesh period in the time window")
    sel = k < n_full
    Pmax = np.full((n, n_full), -np.inf)
    for i in range(n):
        np.maximum.at(Pmax[i], k[sel], P[i, sel])
    return n * Pmax / Pmax.sum(axis=0, keepdims=True)


@dataclass
class Results(ResultsView):
    """Post-processed results of one run (any solver), with raw arrays and labelled accessors."""

    response: Response
    bearing: dict            # name -> (2, T) global Z, Y [N]
    mesh: dict               # name -> (T,) [N]
    lsc_periods: dict        # (stage, kind) -> (N_planets, n_periods)
    config: dict | None = None
    foundation: np.ndarray | None = None   # (2, T) global Z, Y [N]
    into_case: np.ndarray | None = None    # (2, T) total bearing force on the case [N]
    foundation_method: str = ""

    @classmethod
    def from_response(cls, resp: Response, config: dict | None = None) -> "Results":
        sysm = resp.system
        bf = bearing_forces(resp)
        mf = mesh_forces(resp)
        lsc = {}
        stages = sorted({m.stage for m in sysm.meshes})
        for st in stages:
            for kind in ("external", "internal"):
                ms = sorted([m for m in sysm.meshes if m.stage == st and m.kind == kind], key=lambda m: m.planet)
                if not ms:
                    continue
                P = np.vstack([mf[m.name] for m in ms])
                lsc[(st, kind)] = (load_sharing(P, resp.kinematic_time, ms[0].f_mesh) if ms[0].f_mesh > 0
                                   else np.ones((len(ms), 1)))
        fnd, into, how = foundation_force(resp, bf)
        return cls(resp, bf, mf, lsc, config, fnd, into, how)

    # -- what a results object offers beyond the view's accessors -------------------------
    @property
    def t(self) -> np.ndarray:
        return self.response.t

    @property
    def solver(self) -> str:
        return self.response.solver

    @property
    def frequencies_Hz(self) -> dict:
        return self.response.system.frequencies_Hz

    @classmethod
    def load(cls, path) -> SavedResults:
        """Re-open an output directory of ``gearbox run`` or ``gearbox transient`` (:func:`mbs.post.saved.load_results`)."""
        return load_results(path)

    # -- summary & files ------------------------------------------------------------------
    def summary(self) -> dict:
        sysm = self.response.system
        out = {"solver": self.response.solver,
               "frequencies_Hz": {k: float(v) for k, v in sysm.frequencies_Hz.items()},
               "window_s": float(self.t[-1] - self.t[0] + (self.t[1] - self.t[0])),
               "bearing_force_N": {}, "lsc": {}}
        for name, F in self.bearing.items():
            out["bearing_force_N"][name] = force_record(F)
        for st in sorted({k[0] for k in self.lsc_periods}):
            out["lsc"][st] = self.lsc(st)
        if self.foundation is None:
            out["foundation_force_N"] = {"available": False, "method": self.foundation_method}
        else:
            F, B = self.foundation, self.into_case
            out["foundation_force_N"] = {**force_record(F), "method": self.foundation_method}
            out["transmissibility"] = {"bearings_to_foundation_rms_dynamic": rms_dynamic(F) / max(rms_dynamic(B), 1e-30),
                                       "force_into_structure_rms_dynamic_N": rms_dynamic(B)}
        groups = bearing_rms_by_group(self.response)
        if groups:
            out["rms_by_line_N"] = groups      # Eq. 31 split by line origin (long-time, see mbs.post.spectra)
        out["spectral_lines"] = {name: {d: self.leading_lines(name, d) for d in DIRECTIONS}
                                 for name in self.bearing}
        out["solver_info"] = {k: v for k, v in self.response.meta.items() if k != "line_frequencies_Hz"}
        if "settled" in self.response.meta:       # a transient: whether the window starts in the steady state
            settled = self.response.meta["settled"]
            out["settled"] = None if settled is None else bool(settled)    # None: a fixed --settle, unchecked
        return out

    def to_dataset(self):
        import xarray as xr
        names = list(self.bearing)
        F = np.stack([self.bearing[n] for n in names])
        mnames = list(self.mesh)
        P = np.stack([self.mesh[n] for n in mnames])
        f, A = amplitude_spectrum(F, self.t[1] - self.t[0])
        ds = xr.Dataset(
            {"bearing_force": (("bearing", "direction", "time"), F, {"units": "N", "long_name": "bearing force on housing, global frame"}),
             "mesh_force": (("mesh", "time"), P, {"units": "N", "long_name": "dynamic mesh force (Eq. 14)"}),
             "bearing_force_spectrum": (("bearing", "direction", "frequency"), A, {"units": "N", "long_name": "single-sided amplitude, Hann window"}),
             "q_static": (("dof",), self.response.q_static, {"units": "m", "long_name": "static solution X̄"})},
            coords={"time": ("time", self.t, {"units": "s"}), "bearing": names, "direction": list(DIRECTIONS),
                    "mesh": mnames, "frequency": ("frequency", f, {"units": "Hz"}),
                    "dof": list(self.response.system.dof_names)})
        if self.foundation is not None:
            ds["foundation_force"] = (("direction", "time"), self.foundation,
                                      {"units": "N", "long_name": "force on the foundation, global frame",
                                       "method": self.foundation_method})
        for (st, kind), b in self.lsc_periods.items():
            ds[f"lsc_{st}_{kind}"] = ((f"planet_{st}", f"period_{st}_{kind}"), b,
                                      {"units": "1", "long_name": f"b_i(k), Eq. 28-29, {st} {kind}"})
        ds.attrs.update({"solver": self.response.solver, "package_version": __version__,
                         "config_json": json.dumps(self.config or {}),
                         "summary_json": json.dumps(self.summary()),
                         "frames": "global Z (horizontal, = H), Y (vertical, = V); see mbs.model.elements"})
        return ds

    def save(self, out_dir: str | os.PathLike, figures: bool = True) -> Path:
        """Write results.nc, summary.json (and figures) into ``out_dir`` atomically per file."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out / "summary.json", json.dumps(self.summary(), indent=1))
        with atomic_output(out / "results.nc", ".nc.tmp") as tmp:
            self.to_dataset().to_netcdf(tmp, engine="h5netcdf")
        if figures:
            from .plots import standard_figures
            standard_figures(self, out)
        return out
