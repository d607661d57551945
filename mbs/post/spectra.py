"""Line spectra of the bearing forces and their split by origin (static, rotation orders, mesh orders).

For a frequency-domain solution (Fourier, exact) the bearing forces are themselves sums of lines: the
one coupling law (:class:`mbs.model.coupling.Coupling`) applied to the response's lines, the carrier-angle
rotation R(φ = Ωt) shifting a line at ω to ω ± Ω.  Their long-time mean square is exact per line,
``RMS² = |F₀|² + Σ_l |A_l|²/2``, so the RMS of Eq. 31 splits into groups of lines:

* ``static`` — the mean force;
* mesh orders ``h×f1``, ``h×f2`` (h ≤ 5) — lines within a sideband width w of h·f_mesh (the mesh
  harmonic with its rotation sidebands; w = 3 × the largest characteristic rotation frequency, at
  most half the lowest mesh frequency: 142 Hz on the default);
* rotation orders — lines below the lowest mesh frequency minus w, each assigned to the nearest
  multiple n·f (n ≤ 3) of a characteristic rotation frequency (fH, fp, fs1, fr1, fs2, fm) within
  0.5 % (or ``rotation other``);
* ``intermodulation`` — the rest (sums and differences of the two stages' mesh lines, e.g. f1 − f2).

The group values are RMS contributions [N] (square roots of their share of the mean square), so they
add in quadrature to the total RMS; a trend of the total can be traced to the group whose share moves.
"""
from __future__ import annotations

import numpy as np

from ..model.coupling import J2
from ..model.lines import Lines

ROTATION = ("fH", "fp", "fs1", "fr1", "fs2", "fm")
HARMONICS = 5
GROUPS = (("static",) + ROTATION + ("rotation other",) + tuple(f"{h}xf1" for h in range(1, HARMONICS + 1))
          + tuple(f"{h}xf2" for h in range(1, HARMONICS + 1)) + ("intermodulation",))


def rotate_lines(freqs: np.ndarray, A: np.ndarray, Omega: float) -> Lines:
    """Lines of R(Ωt)·x(t) for x = Re Σ A_l e^{iω_l t} (A: (L, 2)): ½(I − iJ)A at ω + Ω, ½(I + iJ)A at ω − Ω."""
    I = np.eye(2)
    up = 0.5 * A @ (I - 1j * J2).T
    dn = 0.5 * A @ (I + 1j * J2).T
    w = Omega / (2 * np.pi)
    return Lines.from_pairs(np.concatenate([freqs + w, freqs - w]), np.concatenate([up, dn]), (2,))


def force_lines(resp, coupling) -> Lines:
    """Global (Z, Y) line spectrum [N] of a coupling's force on its housing (response with ``lines``)."""
    X = resp.lines
    W = resp.system.Omega
    iw = (2j * np.pi * X.freqs)[:, None]
    Pj, Ph = X.amps @ coupling.Uj.T, X.amps @ coupling.Uh.T
    dc = X.freqs == 0
    if coupling.periodic:
        # u = R(φ)Pj − Ph, u̇ = R(φ)(Vj + ΩJPj) − Vh
        Rp = rotate_lines(X.freqs, Pj, W)
        Rv = rotate_lines(X.freqs, iw * Pj + W * Pj @ J2.T, W)
        u = Rp + Lines(X.freqs, -Ph)
        ud = Rv + Lines(X.freqs, -iw * Ph)
        u = u + Lines.from_pairs([0.0], -coupling.offset[None, :], (2,))
        return Lines.from_pairs(np.concatenate([u.freqs, ud.freqs]),       # K u + C u̇, merged by frequency
                                np.concatenate([u.amps @ coupling.K.T, ud.amps @ coupling.C.T]), (2,))
    u = Pj - Ph
    u[dc] -= coupling.offset
    F = u @ coupling.K.T + (iw * (Pj - Ph)) @ coupling.C.T
    F[dc] = F[dc].real
    if coupling.frame == "carrier":
        return rotate_lines(X.freqs, F, W)
    return Lines(X.freqs.copy(), F)


def line_group(f: np.ndarray, freqs_Hz: dict) -> np.ndarray:
    """Group name of each line frequency f [Hz] (see the module docstring)."""
    f = np.asarray(f, float)
    meshes = [(k, freqs_Hz[k]) for k in ("f1", "f2") if freqs_Hz.get(k, 0) > 0]
    lowest = min((v for _, v in meshes), default=np.inf)
    rot = [freqs_Hz.get(k, 0.0) for k in ROTATION]
    width = min(3.0 * max(rot, default=0.0), 0.5 * lowest)
    out = np.full(f.shape, "intermodulation", dtype=object)
    out[f == 0] = "static"
    low = (f > 0) & (f < lowest - width)
    out[low] = "rotation other"
    best = np.full(f.shape, np.inf)
    for name in ROTATION:
        fc = freqs_Hz.get(name, 0.0)
        if fc <= 0:
            continue
        for n in (1, 2, 3):
            d = np.abs(f - n * fc)
            hit = low & (d <= 0.005 * n * fc) & (d < best)
            out[hit], best[hit] = name, d[hit]
    dist = np.full(f.shape, np.inf)
    for key, fm in meshes:
        for h in range(1, HARMONICS + 1):
            d = np.abs(f - h * fm)
            hit = (~low) & (f > 0) & (d <= width) & (d < dist)
            out[hit], dist[hit] = f"{h}x{key}", d[hit]
    return out


def rms_by_group(F: Lines, freqs_Hz: dict) -> dict[str, float]:
    """RMS contribution [N] of each group of a (Z, Y) force line spectrum; ``total`` their quadrature sum."""
    energy = np.where(F.freqs == 0, 1.0, 0.5) * (np.abs(F.amps) ** 2).sum(axis=1)
    groups = line_group(F.freqs, freqs_Hz)
    out = {g: float(np.sqrt(energy[groups == g].sum())) for g in GROUPS}
    out["total"] = float(np.sqrt(energy.sum()))
    return out


def bearing_rms_by_group(resp) -> dict[str, dict[str, float]]:
    """{bearing: {group: RMS [N]}} for every reported bearing of a line-spectrum response ({} otherwise)."""
    if resp.lines is None:
        return {}
    fq = resp.system.frequencies_Hz
    return {b.name: rms_by_group(force_lines(resp, b), fq) for b in resp.system.bearings if b.report}
