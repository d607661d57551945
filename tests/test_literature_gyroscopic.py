"""Gyroscopic (rotating-frame) eigenvalues at nonzero speed through the gearbox code path.

Every system below is built from :mod:`mbs.model.elements` bodies in the carrier frame, assembled by
:func:`mbs.model.system.assemble` (the only place G and Kω are formed) and solved by
:func:`mbs.solvers.modal.run_modal` — the same path as ``gearbox modes`` / ``gearbox campbell``.

Sign conventions (ours vs Cooley & Parker 2012)
-----------------------------------------------
A point of a carrier-frame body has inertial position ``r = R(Ωt)(c + q)``, with ``R`` the
rotation from H towards V (the positive sense of :mod:`mbs.model.elements`; a positive carrier speed turns
the carrier frame that way, as ``BearingCoupling.exact_matrices`` uses ``R(φ = Ωt)``), ``c`` the
nominal centre and ``q = (H, V)``.  With ``J = [[0, −1], [1, 0]]`` (``Ṙ = Ω R J``, ``J² = −I``)::

    r̈ = R(Ωt) [ q̈ + 2Ω J q̇ − Ω² q − Ω² c ].

The ``−Ω² c`` term is the steady centrifugal force (a constant load, ``GearTrain.centrifugal``; it
drops out of the modal problem), so each body contributes ``m (q̈ + 2ΩJ q̇ − Ω² q)``:
``G = 2m J`` (``G[H, V] = −2m``, ``G[V, H] = +2m``) and ``Kω = m I₂`` on its translations, nothing on
the torsional coordinate ``x = r θ`` (a planar spin about the axis has no gyroscopic moment), and
the equation is ``M q̈ + Ω G q̇ + (K_b + K_m − Ω² Kω) q = f`` — term for term the form of

[CP12]  C. G. Cooley, R. G. Parker, "Vibration properties of high-speed planetary gears with
        gyroscopic effects", J. Vib. Acoust. 134 (2012) 061014: per member
        ``G_j = [[0, −2m_j, 0], [2m_j, 0, 0], [0, 0, 0]]`` and ``K_Ωj = diag(m_j, m_j, 0)`` on
        (x_j, y_j, u_j), stiffness ``K_b + K_m − Ω_c² K_Ω``.  (Read from the open reproductions
        github.com/gfsReboucas/Drivetrain ``Lin_Parker_99.m`` and gfsReboucas/Drivetrain-python
        ``drivetrain/dynamics/lin_parker_1999.py``, which cite CP12 for these matrices.)

Both G and Kω are invariant under a rotation of a body's DOF axes (``J`` commutes with rotations),
so the planets' radial/tangential axes carry the same blocks.  Rotations by an axis angle do not
change the sign of G; reversing Ω does, and only the whirl direction of the modes shows it (the
frequency set is symmetric in Ω) — hence the whirl-direction test below.

What is reproduced from the literature
--------------------------------------
CP12's own nonzero-speed numbers (their eigenvalue-vs-carrier-speed figures, the divergence and
flutter speeds) could not be found in any readable copy, so they are NOT reproduced here; its
Ω_c = 0 table is reproduced in ``tests/test_literature_planetary.py``.  Reproduced instead is the
classic rotating-frame benchmark with a closed-form answer at every speed — the undamped Jeffcott
rotor with a non-isotropic shaft written in rotor-fixed coordinates:

[CB61]  S. H. Crandall, P. J. Brosens, "On the stability of rotation of a rotor with rotationally
        unsymmetric inertia and stiffness properties", J. Appl. Mech. 28 (1961) 567-570;
[G05]   G. Genta, "Dynamics of Rotating Systems", Springer (2005), the non-isotropic Jeffcott rotor
        studied in the rotor-fixed frame.
(Neither text was available to read here; the section and equation numbers are therefore not
quoted, and the characteristic equation is re-derived below. The result is the textbook one:
the frequencies follow a closed form, and the rotor is unstable (divergence) exactly between the
two critical speeds √(k_ξ/m) and √(k_η/m).)

A point mass m on a spring that turns with the frame, principal stiffnesses k_ξ, k_η along
rotating axes ξ, η (``ω_ξ² = k_ξ/m``, ``ω_η² = k_η/m``)::

    m(ξ̈ − 2Ωη̇ − Ω²ξ) + k_ξ ξ = 0,      m(η̈ + 2Ωξ̇ − Ω²η) + k_η η = 0.

With ``e^{λt}``: ``(λ² + ω_ξ² − Ω²)(λ² + ω_η² − Ω²) + 4Ω²λ² = 0``, i.e. for ``λ = iω``::

    ω² = [ S + 2Ω² ∓ √((ω_ξ² − ω_η²)² + 8Ω² S) ] / 2,      S = ω_ξ² + ω_η².

The discriminant is positive, so ω² is always real; the product of the roots
``(ω_ξ² − Ω²)(ω_η² − Ω²)`` is negative exactly for ``ω_ξ < Ω < ω_η``, where the lower root is
ω² < 0: a real eigenvalue pair ``λ = ±√(−ω²)`` (divergence).  For k_ξ = k_η it gives
``ω = |ω₀ ∓ Ω|`` (tests/test_campbell.py).  The band edges are the zeros of det(K − Ω²Kω), so they
test Kω alone (sign and size: with Kω missing or reversed there is no band); the re-stabilisation
above ω_η and the frequencies at every other speed test G (without it the rotor would diverge at
every Ω > ω_ξ).

Tolerance: the reference is exact, so the only error is the double-precision eigen-solution of a
4×4 state matrix, ~1e-13 relative; the tests use 1e-9 (relative to ω_ξ).

The last two tests apply the same path to the CP12 stage (Table 1 parameters, as in
``test_literature_planetary.py``) at nonzero carrier speed.  They are internal consistency checks
with their own derivations, not published numbers: (i) first-order perturbation of the repeated
(translational) eigenvalues, ``ω = ω₀ ± Ω|g|/2 + O(Ω²)`` with ``g = φ_aᵀ G φ_b`` from the Ω = 0
M-orthonormal pair, and (ii) the planet modes keep multiplicity N − 3 and an N-independent
frequency at speed, because G and Kω preserve the stage's cyclic symmetry.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg as sla

from mbs.model.config import LumpedStage
from gearbox_base.frames import rot
from mbs.model.lumped import build_lumped_stage
from mbs.model.elements import Bearing, Body, GearTrain, Support
from mbs.solvers.modal import run_modal
from mbs.model.system import assemble

from test_literature_planetary import CP12_ALPHA, CP12_PARAMS, CP12_RADII, closed_geometry

# Shaft/disc of the benchmark: the CP12 planet mass on 10 and 15 N/µm principal stiffnesses.
M_DISC = 1.86
K_XI, K_ETA = 10e6, 15e6
W_XI, W_ETA = math.sqrt(K_XI / M_DISC), math.sqrt(K_ETA / M_DISC)   # 2318.7 and 2839.8 rad/s
RTOL = 1e-9


def anisotropic_rotor(speed: float, axis_angle: float = 0.3, principal_angle: float = 0.7,
                      center=(0.04, 0.01)):
    """A carrier-frame body on a carrier-frame spring to ground with principal stiffnesses (K_XI, K_ETA).

    The principal axes are turned by ``principal_angle`` from the stage axes and the body's DOF axes
    by ``axis_angle``, and the body sits off the axis at ``center``: none of these may change the
    eigenvalues (the spring turns with the frame; Kω and G are rotation invariant).
    """
    c = np.asarray(center, float)
    K = rot(principal_angle) @ np.diag([K_XI, K_ETA]) @ rot(principal_angle).T
    disc = Body("d", "carrier", M_DISC, 0.0, 1.0, center=c, axis_angle=axis_angle, torsion=False)
    shaft = Bearing("shaft", "d", None, c, K, np.zeros((2, 2)), "carrier")
    return assemble(GearTrain([disc], [], [shaft], [], [], [], carrier_speed=speed, gravity=0.0,
                              centrifugal=False))


def closed_form_omega2(speed: float) -> np.ndarray:
    """[CB61]/[G05] roots ω² (λ = iω) of the non-isotropic Jeffcott rotor in rotating coordinates."""
    S = W_XI ** 2 + W_ETA ** 2
    root = math.sqrt((W_XI ** 2 - W_ETA ** 2) ** 2 + 8.0 * speed ** 2 * S)
    return np.array([(S + 2 * speed ** 2 - root) / 2, (S + 2 * speed ** 2 + root) / 2])


@pytest.mark.parametrize("ratio", [0.0, 0.25, 0.5, 0.8, 1.2, 3.0, 10.0])   # Ω / ω_η, all outside the band
def test_non_isotropic_rotor_frequencies_follow_the_closed_form(ratio):
    speed = ratio * W_ETA
    assert not W_XI <= speed <= W_ETA
    md = run_modal(anisotropic_rotor(speed), damped=False)
    assert not md.unstable
    assert np.all(np.abs(md.eigenvalues.real) < 1e-9 * W_XI)
    expected = np.sqrt(closed_form_omega2(speed))
    np.testing.assert_allclose(np.sort(md.eigenvalues.imag), expected, rtol=0, atol=RTOL * W_XI)
    # the same speed with the opposite sense gives the same frequencies
    md_rev = run_modal(anisotropic_rotor(-speed), damped=False)
    np.testing.assert_allclose(np.sort(md_rev.eigenvalues.imag), expected, rtol=0, atol=RTOL * W_XI)


@pytest.mark.parametrize("fraction", [0.02, 0.25, 0.5, 0.75, 0.98])
def test_non_isotropic_rotor_diverges_between_the_critical_speeds(fraction):
    speed = W_XI + fraction * (W_ETA - W_XI)
    md = run_modal(anisotropic_rotor(speed), damped=False)
    low, high = closed_form_omega2(speed)
    assert low < 0 < high
    sigma = math.sqrt(-low)
    lam = md.eigenvalues
    real = np.sort(lam[np.abs(lam.imag) < 1e-9 * W_XI].real)
    oscillatory = lam[np.abs(lam.imag) >= 1e-9 * W_XI]
    np.testing.assert_allclose(real, [-sigma, sigma], rtol=0, atol=RTOL * W_XI)
    np.testing.assert_allclose(oscillatory.imag, [math.sqrt(high)], rtol=0, atol=RTOL * W_XI)
    assert len(md.unstable) == 1
    assert md.unstable[0]["eigenvalue_real_1_s"] == pytest.approx(sigma, abs=RTOL * W_XI)


def test_divergence_band_edges_are_the_two_critical_speeds():
    """Stable just outside [ω_ξ, ω_η], unstable just inside: the Ω² Kω term has the right sign and size."""
    for edge, inside in ((W_XI, +1), (W_ETA, -1)):
        for side in (-1, +1):
            speed = edge * (1 + side * 1e-5)
            unstable = bool(run_modal(anisotropic_rotor(speed), damped=False).unstable)
            assert unstable == (side == inside), (edge, side)


@pytest.mark.parametrize("speed", [300.0, -300.0, 1500.0])
def test_isotropic_limit_whirl_directions(speed):
    """k_ξ = k_η: rotating-frame frequencies |ω₀ − Ω| and ω₀ + Ω (z = H + iV ∝ e^{iνt}, ν = −Ω ± ω₀).

    The ω₀ − Ω mode turns in the sense of Ω (it is the inertial forward whirl e^{iω₀t}), the ω₀ + Ω
    mode against it (backward whirl).  This fixes the sign of G relative to the positive sense of Ω.
    """
    k = K_XI
    w0 = math.sqrt(k / M_DISC)
    tr = GearTrain([Body("d", "carrier", M_DISC, 0.0, 1.0, torsion=False)], [], [], [],
                   [Support("s", "d", k)], [], carrier_speed=speed, gravity=0.0, centrifugal=False)
    md = run_modal(assemble(tr), damped=False)
    order = np.argsort(md.eigenvalues.imag)
    nu = md.eigenvalues.imag[order]
    np.testing.assert_allclose(nu, [abs(w0 - abs(speed)), w0 + abs(speed)], rtol=1e-12)
    for k_mode, expected_sense in zip(order, (math.copysign(1.0, speed), -math.copysign(1.0, speed))):
        a, b = md.shapes[0, k_mode], md.shapes[1, k_mode]            # H, V of q = Re(φ e^{iνt})
        om = md.eigenvalues[k_mode].imag
        sense = np.sign(-om * np.imag(np.conj(a) * b))               # sign of H V̇ − V Ḣ
        assert sense == expected_sense


# ---------------------------------------------------------------------------------------------------
# The Cooley & Parker (2012) stage at nonzero carrier speed (consistency checks, see the docstring)
# ---------------------------------------------------------------------------------------------------
W_P = math.sqrt(10e6 / 1.86)     # CP12's frequency scale sqrt(k_p / m_p) [rad/s]


def cp12_stage(n_planets: int, speed: float):
    p = dataclasses.replace(LumpedStage(), n_planets=n_planets, **{**CP12_PARAMS, "carrier_speed": speed},
                            **closed_geometry(CP12_RADII, CP12_ALPHA, "gears"))
    return assemble(build_lumped_stage(p))


def test_cp12_stage_gyroscopic_and_centripetal_matrices_have_the_published_form():
    s = cp12_stage(4, 0.3 * W_P)
    names = s.dof_names
    G_ref, Kw_ref = np.zeros_like(s.G), np.zeros_like(s.Komega)
    mass = {"s": 3.0, "r": 7.64, "c": 12.0}
    for i, n in enumerate(names):
        body, dof = n.split(".")
        if dof == "H":
            m = mass.get(body, 1.86)
            j = names.index(f"{body}.V")
            G_ref[i, j], G_ref[j, i] = -2 * m, 2 * m
            Kw_ref[i, i] = Kw_ref[j, j] = m
    np.testing.assert_array_equal(s.G, G_ref)
    np.testing.assert_array_equal(s.Komega, Kw_ref)
    np.testing.assert_allclose(s.K, s.Kb + s.Km - s.Omega ** 2 * Kw_ref, rtol=0, atol=0)
    np.testing.assert_allclose(s.D, s.Omega * G_ref, rtol=0, atol=0)   # undamped stage


@pytest.mark.parametrize("n_planets", [4, 5])
def test_cp12_stage_repeated_modes_split_linearly_with_carrier_speed(n_planets):
    """ω = ω₀ ± Ω|φ_aᵀGφ_b|/2 + O(Ω²) for every repeated Ω = 0 eigenvalue (simple ones move by O(Ω²)).

    At Ω = 1e-3 and 1e-2 of sqrt(k_p/m_p) the residual of that first-order law is ≈ 2.7·(Ω/√(k_p/m_p))²
    of the frequency scale (it scales with Ω², confirming the linear term); the bound is 4·(…)².
    """
    s0 = cp12_stage(n_planets, 0.0)
    w2, phi = sla.eigh(s0.K, s0.M)
    w = np.sqrt(np.clip(w2, 0.0, None))
    groups, i = [], 0
    while i < len(w):
        j = i + 1
        while j < len(w) and abs(w[j] - w[i]) <= 1e-7 * max(w[i], 1.0):
            j += 1
        groups.append(list(range(i, j)))
        i = j
    assert {len(g) for g in groups} <= {1, 2}
    splits = []
    for eps in (1e-3, 1e-2):
        speed = eps * W_P
        predicted = []
        for g in groups:
            if len(g) == 1:
                predicted.append(w[g[0]])
            else:
                Gp = phi[:, g].T @ s0.G @ phi[:, g]
                half = abs(Gp[0, 1]) * speed / 2
                predicted += [w[g[0]] - half, w[g[0]] + half]
                splits.append(abs(Gp[0, 1]))
        md = run_modal(cp12_stage(n_planets, speed), damped=False)
        assert not md.unstable
        got = np.sort(md.eigenvalues.imag)
        assert np.max(np.abs(got - np.sort(predicted))) <= 4.0 * eps ** 2 * W_P
    # the translational pairs do split (|g| between 0.3 and 2: 2 is the free isotropic mass of the test above)
    assert sum(0.3 < g < 2.0 for g in splits) >= 2 * 6


def test_cp12_planet_modes_stay_repeated_at_speed():
    """Planet modes (central members still) keep multiplicity N − 3 and an N-independent frequency at Ω ≠ 0."""
    speed = 0.3 * W_P
    repeated = {}
    for n in (5, 6):
        md = run_modal(cp12_stage(n, speed), damped=False)
        assert not md.unstable
        f = np.sort(md.eigenvalues.imag) / W_P
        groups = []
        for x in f:
            if groups and abs(x - groups[-1][0]) <= 1e-9 * x:
                groups[-1].append(x)
            else:
                groups.append([x])
        repeated[n] = sorted(g[0] for g in groups if len(g) > 1)
        assert all(len(g) in (1, n - 3) for g in groups)
    assert len(repeated[5]) == len(repeated[6]) == 3
    np.testing.assert_allclose(repeated[5], repeated[6], rtol=1e-9)


# ---------------------------------------------------------------------------------------------------
# A tilting rotor (the carrier on its two journals): the rotating-frame tilt terms against the fixed-frame
# closed form, and Exudyn's 3D rigid body (which knows nothing of G, Kω) against the same closed form.
TILT = dict(W=100.0, Id=2.0, Ip=3.0, k=1e6, a=0.3, m=50.0)


def tilting_rotor(W=TILT["W"]):
    """A carrier-frame rigid rotor (I_d, I_p) tilting on two isotropic fixed-frame journals at ±a, spin held by a
    torsion spring to ground."""
    from mbs.model.elements import TorsionSpring
    p = TILT
    body = Body("c", "carrier", p["m"], p["Ip"], 0.1, tilt=True, inertia_transverse=p["Id"], station=0.0)
    K = p["k"] * np.eye(2)
    brs = [Bearing(n, "c", None, np.zeros(2), K, np.zeros((2, 2)), "fixed", station=x) for n, x in
           (("in", -p["a"]), ("out", p["a"]))]
    return assemble(GearTrain([body], [], brs, [TorsionSpring("drive", "c", None, 1e6)], [], [], carrier_speed=W,
                              gravity=0.0, centrifugal=False))


def whirl_roots(W):
    """Fixed frame, I_d α̈ − I_pΩJα̇ + k_θα = 0 (k_θ = 2ka²): the forward and backward tilt whirl ω [rad/s]."""
    p = TILT
    kt = 2 * p["k"] * p["a"] ** 2
    d = math.sqrt((p["Ip"] * W) ** 2 + 4 * p["Id"] * kt)
    return (p["Ip"] * W + d) / (2 * p["Id"]), (-p["Ip"] * W + d) / (2 * p["Id"])


def test_rotating_frame_tilt_terms_reproduce_the_fixed_frame_whirl():
    """(2I_d − I_p)ΩJ and (I_p − I_d)Ω² on the carrier-frame tilts: the rotating-frame tilt frequencies are the
    fixed-frame forward and backward whirl shifted by the frame speed, |ω_f − Ω| and ω_b + Ω (1e-12)."""
    for W in (0.0, 100.0, 400.0):
        s = tilting_rotor(W)
        md = run_modal(s, damped=False)
        tilt = sorted(f for k, f in enumerate(md.natural_frequencies_Hz * 2 * math.pi)
                      if md.dominant_dofs(k, 1)[0] in ("c.rH", "c.rV"))
        wf, wb = whirl_roots(W)
        np.testing.assert_allclose(tilt, sorted([abs(wf - W), wb + W]), rtol=1e-12)


def test_exudyn_rigid_body_tilt_follows_the_closed_form():
    """Exudyn's NodeRigidBodyRxyz carrier (gyroscopic moments from its own 3D dynamics), released with a small tilt:
    the fixed-frame tilt history equals the closed-form free whirl of I_d α̈ − I_pΩJα̇ + k_θα = 0 over 0.19 s
    (~12 periods of the faster whirl; generalized-α without numerical damping at h = 16 µs: phase error
    ≈ (ωh)²/12 per radian ≈ 3e-6, 2.3e-4 of the amplitude at the end; the opposite gyroscopic sign would be
    off by 2: tolerance 1e-3)."""
    import scipy.linalg as sla
    from mbs.model.lines import Lines
    from mbs.solvers.transient import TransientOptions, run_transient
    p, W = TILT, TILT["W"]
    s = tilting_rotor(W)
    q0 = np.zeros(s.n)
    q0[s.index("c.rH")] = 1e-4                                        # released tilted (carrier frame = fixed at t=0)
    X = Lines(np.zeros(1), q0[None, :].astype(complex))
    r = run_transient(s, TransientOptions(n_periods=3, samples_per_period=100, steps_per_sample=40,
                                          initial="exact", initial_lines=X, settle=0.0, rho_inf=1.0))
    # closed form in the fixed frame, state [α, α̇]: released at rest in the carrier frame, so in the fixed frame
    # α̇(0) = Ω J α(0) (it turns with the frame)
    kt = 2 * p["k"] * p["a"] ** 2
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-kt / p["Id"] * np.eye(2), p["Ip"] * W / p["Id"] * J]])
    a0 = np.array([1e-4, 0.0])
    x0 = np.concatenate([a0, W * J @ a0])
    ref = np.array([(sla.expm(A * t) @ x0)[:2] for t in r.t])       # fixed frame
    beta = r.q[[s.index("c.rH"), s.index("c.rV")]]
    c, sn = np.cos(W * r.t), np.sin(W * r.t)
    alpha = np.vstack([c * beta[0] - sn * beta[1], sn * beta[0] + c * beta[1]])   # carrier -> fixed frame
    assert np.abs(alpha - ref.T).max() < 1e-3 * 1e-4, np.abs(alpha - ref.T).max()
