"""Tests of mbs.bearings (journal-bearing dynamic coefficients) and mbs.bearings.oil.

Sign conventions under test: K, C in the caller's frame with the oil-film force
on the journal f = -K u - C u_dot; load_N is the external force on the journal.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from mbs.bearings import (
    BearingCoefficients,
    JournalBearingGeometry,
    bearing_coefficients,
    dimensionless_coefficients,
    oil_viscosity,
)
from gearbox_base.units import ConfigError


def rot(a):
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


# ---------------------------------------------------------------------------
# 1. Ocvirk closed form vs an independent numerical integration of the
#    short-bearing (half-Sommerfeld) pressure, in dimensional units.
# ---------------------------------------------------------------------------
MU, OMEGA, R, L, C = 0.03, 150.0, 0.05, 0.02, 80e-6
N_THETA = 40001
THETA = np.linspace(0.0, 2.0 * np.pi, N_THETA)[:-1]
DTH = 2.0 * np.pi / (N_THETA - 1)


def short_film_force(ex, ey, vx, vy):
    """Film force on the journal (N) of a short bearing, Gümbel condition, by quadrature.

    Short-bearing Reynolds equation d/dz(h^3 dp/dz) = 6 mu omega dh/dtheta + 12 mu dh/dt
    with p(+-L/2) = 0 gives int p dz = -mu L^3 (omega h_theta + 2 h_t) / (2 h^3);
    negative pressures are set to zero; F = -R int p (cos, sin) dtheta dz.
    """
    h = C - ex * np.cos(THETA) - ey * np.sin(THETA)
    h_th = ex * np.sin(THETA) - ey * np.cos(THETA)
    h_t = -vx * np.cos(THETA) - vy * np.sin(THETA)
    pz = np.maximum(-MU * L**3 * (OMEGA * h_th + 2.0 * h_t) / (2.0 * h**3), 0.0)
    return -R * DTH * np.array([np.sum(pz * np.cos(THETA)), np.sum(pz * np.sin(THETA))])


@pytest.mark.parametrize("eps", [0.2, 0.5, 0.8])
def test_short_theory_matches_numerical_short_bearing(eps):
    # journal displaced along axis 1 by e = eps c; the load that holds it there is -F
    f0 = short_film_force(eps * C, 0.0, 0.0, 0.0)
    load = -f0
    dx, dv = 1e-4 * C * (1 - eps), 1e-4 * C * OMEGA
    K = np.zeros((2, 2))
    Cm = np.zeros((2, 2))
    for j in range(2):
        e = np.eye(2)[j]
        K[:, j] = -(short_film_force(eps * C + dx * e[0], dx * e[1], 0, 0)
                    - short_film_force(eps * C - dx * e[0], -dx * e[1], 0, 0)) / (2 * dx)
        Cm[:, j] = -(short_film_force(eps * C, 0, dv * e[0], dv * e[1])
                     - short_film_force(eps * C, 0, -dv * e[0], -dv * e[1])) / (2 * dv)
    # attitude: from the load line to the line of centres (axis 1), in the rotation sense
    attitude = -math.atan2(load[1], load[0])

    geo = JournalBearingGeometry(2 * R, L, C)
    res = bearing_coefficients(load, OMEGA, MU, geo, theory="short")
    assert res.theory == "short"
    assert res.eccentricity == pytest.approx(eps, rel=1e-4)
    assert res.attitude_rad == pytest.approx(attitude, abs=1e-4)
    kscale = np.abs(K).max()
    cscale = np.abs(Cm).max()
    np.testing.assert_allclose(res.K, K, atol=1e-4 * kscale)
    np.testing.assert_allclose(res.C, Cm, atol=1e-4 * cscale)
    # Sommerfeld number definition S = mu N L D / W (R/c)^2, N in rev/s
    W = np.hypot(*load)
    assert res.sommerfeld == pytest.approx(MU * OMEGA / (2 * np.pi) * L * 2 * R / W * (R / C) ** 2, rel=1e-12)


# ---------------------------------------------------------------------------
# 2. Finite solver limits
# ---------------------------------------------------------------------------
# Small L/D: finite-difference Reynolds solution -> Ocvirk.  Tolerance on every
# coefficient: |k_fin - k_short| <= tol * max|k_short| (same for b), with
# tol = 2 % at L/D = 0.1 and 5 % at L/D = 0.25 (the short-bearing error grows
# like (L/D)^2); eccentricity within 1 % / 3 %.
@pytest.mark.parametrize("l_over_d, tol, eps_tol", [(0.1, 0.02, 0.01), (0.25, 0.05, 0.03)])
@pytest.mark.parametrize("ss", [1.0, 0.2])  # Ocvirk load parameter Ss = S pi (L/D)^2
def test_finite_approaches_ocvirk_for_short_bearings(l_over_d, tol, eps_tol, ss):
    s = ss / (math.pi * l_over_d**2)
    fin = dimensionless_coefficients(s, l_over_d, "finite")
    sho = dimensionless_coefficients(s, l_over_d, "short")
    assert fin.eccentricity == pytest.approx(sho.eccentricity, rel=eps_tol)
    assert fin.attitude_rad == pytest.approx(sho.attitude_rad, abs=math.radians(1.0))
    np.testing.assert_allclose(fin.k, sho.k, atol=tol * np.abs(sho.k).max())
    np.testing.assert_allclose(fin.b, sho.b, atol=tol * np.abs(sho.b).max())


@pytest.mark.parametrize("eps", [0.3, 0.6])
def test_finite_approaches_long_bearing_for_large_l_over_d(eps):
    """Gümbel condition, L/D -> infinity: infinitely long (Sommerfeld) bearing.

    Half-Sommerfeld long bearing, force per unit length (Hamrock, Schmid &
    Jacobson 2004, Fundamentals of Fluid Film Lubrication, ch. 10):
    W_r = 12 eps^2 / ((2+eps^2)(1-eps^2)), W_t = 6 pi eps / ((2+eps^2) sqrt(1-eps^2))
    in units of mu omega R^3 / c^2 per unit axial length/R.  End leakage makes the
    finite solution converge like D/L, so the check is on the Richardson
    extrapolation of L/D = 8 and 16 (eps within 0.005, attitude within 0.3 deg)
    plus the first-order convergence itself.
    """
    wr = 12 * eps**2 / ((2 + eps**2) * (1 - eps**2))
    wt = 6 * math.pi * eps / ((2 + eps**2) * math.sqrt(1 - eps**2))
    w_per_length = math.hypot(wr, wt)
    attitude = math.atan2(wt, wr)
    out = {}
    for ld in (8.0, 16.0):
        # S such that the long bearing would sit at eps: W_bar = 2 (L/D) / (pi S) = w_per_length * 2 L/D
        s = 1.0 / (math.pi * w_per_length)
        out[ld] = dimensionless_coefficients(s, ld, cavitation="gumbel", grid=(90, 40))
    err8 = out[8.0].eccentricity - eps
    err16 = out[16.0].eccentricity - eps
    assert 1.6 < err8 / err16 < 2.4  # first-order convergence in D/L
    assert 2 * out[16.0].eccentricity - out[8.0].eccentricity == pytest.approx(eps, abs=0.005)
    att_extrap = 2 * out[16.0].attitude_rad - out[8.0].attitude_rad
    assert att_extrap == pytest.approx(attitude, abs=math.radians(0.3))


# ---------------------------------------------------------------------------
# 3. Published table: Lund & Thomsen (1978)
# ---------------------------------------------------------------------------
# Lund, J. W. & Thomsen, K. K. (1978), "A calculation method and data for the
# dynamic coefficients of oil-lubricated journal bearings", in Topics in Fluid
# Film Bearing and Rotor Bearing System Design and Optimization, ASME, pp. 1-28:
# tables for the two-axial-groove cylindrical bearing (two 20-degree axial
# grooves at +-90 deg from the load, i.e. two 160-degree lands), isoviscous,
# Reynolds (Swift-Stieber) cavitation.  Frame: x along the load, y = x + 90 deg
# in the direction of rotation; S = mu N L D/W (R/c)^2, k = K c/W, b = C c omega/W.
# Numbers as transcribed in petrobras/ross, ross/tests/test_fluid_film_literature.py
# (LT_TWO_AXIAL_GROOVE); only the reference numbers are used here.
# Columns: S, eps, attitude (deg), Kxx, Kxy, Kyx, Kyy, Bxx, Bxy(=Byx), Byy.
LUND_THOMSEN_TWO_AXIAL_GROOVE = {
    0.5: [
        (1.656, 0.244, 65.85, 1.69, 5.06, -2.20, 1.95, 9.93, 2.15, 4.80),
        (0.917, 0.372, 57.45, 2.12, 4.01, -1.30, 1.85, 7.70, 2.06, 3.23),
        (0.580, 0.477, 51.01, 2.67, 3.70, -0.78, 1.75, 6.96, 1.94, 2.40),
        (0.379, 0.570, 45.43, 3.33, 3.64, -0.43, 1.68, 6.76, 1.87, 1.89),
        (0.244, 0.655, 40.25, 4.21, 3.74, -0.13, 1.64, 6.87, 1.82, 1.54),
    ],
    1.0: [
        (0.991, 0.150, 70.58, 1.56, 7.29, -2.16, 1.52, 14.66, 1.58, 4.49),
        (0.635, 0.224, 63.54, 1.62, 5.33, -1.57, 1.56, 10.80, 1.70, 3.41),
        (0.235, 0.460, 49.27, 2.19, 3.57, -0.80, 1.55, 7.36, 1.89, 2.19),
        (0.159, 0.559, 44.33, 2.73, 3.36, -0.48, 1.48, 6.94, 1.78, 1.74),
        (0.108, 0.650, 39.72, 3.45, 3.34, -0.23, 1.44, 6.89, 1.72, 1.43),
    ],
}
GROOVES_20DEG = ((math.pi / 2, math.radians(20.0)), (3 * math.pi / 2, math.radians(20.0)))
# Tolerance: the table is printed to 3 significant digits and computed on a
# coarse 1970s grid; 6 % relative on each coefficient, with an absolute floor
# of 0.05 for the entries that pass through zero (Kyx at high eps).  Measured
# on the default grid: max 5.1 % on entries with |ref| >= 0.5 (Kyx = -0.78 at
# L/D = 0.5, S = 0.58; all others <= 4.6 %), max 0.034 absolute on the smaller
# ones, eps within 0.001, attitude within 0.1 deg.
LT_RTOL, LT_ATOL = 0.06, 0.05


@pytest.mark.parametrize(
    "l_over_d, row",
    [(ld, row) for ld, rows in LUND_THOMSEN_TWO_AXIAL_GROOVE.items() for row in rows],
    ids=[f"LD{ld}-S{row[0]}" for ld, rows in LUND_THOMSEN_TWO_AXIAL_GROOVE.items() for row in rows],
)
def test_finite_solver_vs_lund_thomsen_1978(l_over_d, row):
    s, eps, att, kxx, kxy, kyx, kyy, bxx, bxy, byy = row
    res = dimensionless_coefficients(s, l_over_d, "finite", axial_grooves=GROOVES_20DEG)
    assert res.eccentricity == pytest.approx(eps, abs=0.005)
    assert math.degrees(res.attitude_rad) == pytest.approx(att, abs=0.5)
    ref_k = np.array([[kxx, kxy], [kyx, kyy]])
    ref_b = np.array([[bxx, bxy], [bxy, byy]])
    np.testing.assert_allclose(res.k, ref_k, rtol=LT_RTOL, atol=LT_ATOL, err_msg="K vs Lund & Thomsen 1978")
    np.testing.assert_allclose(res.b, ref_b, rtol=LT_RTOL, atol=LT_ATOL, err_msg="B vs Lund & Thomsen 1978")


def test_finite_plain_bearing_properties():
    """360° plain bearing: damping symmetric, grid-converged, differs from the grooved bearing."""
    coarse = dimensionless_coefficients(0.3, 1.0)
    fine = dimensionless_coefficients(0.3, 1.0, grid=(180, 24))
    np.testing.assert_allclose(coarse.b, coarse.b.T, atol=1e-6 * np.abs(coarse.b).max())
    np.testing.assert_allclose(coarse.k, fine.k, atol=0.02 * np.abs(fine.k).max())
    np.testing.assert_allclose(coarse.b, fine.b, atol=0.02 * np.abs(fine.b).max())
    assert coarse.eccentricity == pytest.approx(fine.eccentricity, abs=2e-3)
    # principal stiffness/damping positive, cross-coupled stiffness destabilising (Kxy > 0 > Kyx)
    assert coarse.k[0, 0] > 0 and coarse.k[1, 1] > 0 and coarse.k[0, 1] > 0 > coarse.k[1, 0]
    assert coarse.b[0, 0] > 0 and coarse.b[1, 1] > 0


# ---------------------------------------------------------------------------
# 4. Frames: rotation of the load, reversal of the speed, dimensional scaling
# ---------------------------------------------------------------------------
GEO = JournalBearingGeometry(diameter_m=0.12, length_m=0.06, radial_clearance_m=90e-6)


@pytest.mark.parametrize("theory", ["short", "finite"])
def test_rotating_the_load_rotates_k_and_c(theory):
    w, omega, mu = 8000.0, 2 * math.pi * 25, 0.02
    base = bearing_coefficients([w, 0.0], omega, mu, GEO, theory)
    for beta in (0.7, -2.0, math.pi):
        q = rot(beta)
        res = bearing_coefficients(q @ [w, 0.0], omega, mu, GEO, theory)
        np.testing.assert_allclose(res.K, q @ base.K @ q.T, atol=1e-9 * np.abs(base.K).max())
        np.testing.assert_allclose(res.C, q @ base.C @ q.T, atol=1e-9 * np.abs(base.C).max())
        assert res.eccentricity == pytest.approx(base.eccentricity, rel=1e-9)
        assert res.attitude_rad == pytest.approx(base.attitude_rad, rel=1e-9)


@pytest.mark.parametrize("theory", ["short", "finite"])
def test_reversing_the_speed_mirrors_k_and_c(theory):
    mu = 0.02
    load = np.array([0.0, -6000.0])  # gravity along -axis 2
    fwd = bearing_coefficients(load, 300.0, mu, GEO, theory)
    rev = bearing_coefficients(load, -300.0, mu, GEO, theory)
    m = np.diag([-1.0, 1.0])  # mirror across the load line (axis 2)
    np.testing.assert_allclose(rev.K, m @ fwd.K @ m, atol=1e-9 * np.abs(fwd.K).max())
    np.testing.assert_allclose(rev.C, m @ fwd.C @ m, atol=1e-9 * np.abs(fwd.C).max())
    assert not np.allclose(rev.K, fwd.K, atol=1e-3 * np.abs(fwd.K).max())  # cross terms change sign
    # a general load: mirror axis 2 of the load and of the coefficients
    load2 = np.array([3000.0, 2000.0])
    m2 = np.diag([1.0, -1.0])
    a = bearing_coefficients(load2, 300.0, mu, GEO, theory)
    b = bearing_coefficients(m2 @ load2, -300.0, mu, GEO, theory)
    np.testing.assert_allclose(b.K, m2 @ a.K @ m2, atol=1e-9 * np.abs(a.K).max())
    np.testing.assert_allclose(b.C, m2 @ a.C @ m2, atol=1e-9 * np.abs(a.C).max())


def test_load_frame_orientation_and_scaling():
    """With the load along axis 1 and positive speed, the caller frame is the load frame."""
    w, omega, mu = 5000.0, 200.0, 0.025
    res = bearing_coefficients([w, 0.0], omega, mu, GEO)
    c = GEO.radial_clearance_m
    dim = dimensionless_coefficients(res.sommerfeld, GEO.l_over_d)
    np.testing.assert_allclose(res.K, dim.k * w / c, rtol=1e-9)
    np.testing.assert_allclose(res.C, dim.b * w / (c * omega), rtol=1e-9)
    # same S (W and mu*omega doubled together) -> same eps, K doubles, C unchanged
    res2 = bearing_coefficients([2 * w, 0.0], 2 * omega, mu, GEO)
    assert res2.eccentricity == pytest.approx(res.eccentricity, rel=1e-9)
    np.testing.assert_allclose(res2.K, 2 * res.K, rtol=1e-8)
    np.testing.assert_allclose(res2.C, res.C, rtol=1e-8)
    # attitude is measured from the load line in the direction of rotation
    assert 0.0 < res.attitude_rad < math.pi / 2
    rev = bearing_coefficients([w, 0.0], -omega, mu, GEO)
    assert rev.attitude_rad == pytest.approx(res.attitude_rad, rel=1e-12)
    assert isinstance(res, BearingCoefficients)
    assert not res.K.flags.writeable


# ---------------------------------------------------------------------------
# 5. Bad input
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(diameter_m=0.0, length_m=0.05, radial_clearance_m=1e-4), "diameter_m"),
        (dict(diameter_m=0.1, length_m=-0.05, radial_clearance_m=1e-4), "length_m"),
        (dict(diameter_m=0.1, length_m=0.05, radial_clearance_m=0.0), "radial_clearance_m"),
        (dict(diameter_m=0.1, length_m=0.05, radial_clearance_m=0.06), "radial_clearance_m"),
        (dict(diameter_m=float("nan"), length_m=0.05, radial_clearance_m=1e-4), "diameter_m"),
    ],
)
def test_bad_geometry_raises(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        JournalBearingGeometry(**kwargs)


@pytest.mark.parametrize(
    "args, field",
    [
        (([0.0, 0.0], 100.0, 0.02), "load_N"),
        (([np.nan, 100.0], 100.0, 0.02), "load_N"),
        (([1.0, 2.0, 3.0], 100.0, 0.02), "load_N"),
        (([1000.0, 0.0], 0.0, 0.02), "speed_rad_s"),
        (([1000.0, 0.0], float("inf"), 0.02), "speed_rad_s"),
        (([1000.0, 0.0], 100.0, 0.0), "viscosity_Pa_s"),
        (([1000.0, 0.0], 100.0, -1e-3), "viscosity_Pa_s"),
        (([1000.0, 0.0], 100.0, float("nan")), "viscosity_Pa_s"),
        (([1e9, 0.0], 10.0, 0.02), "load_N"),  # beyond film capacity
    ],
)
@pytest.mark.parametrize("theory", ["short", "finite"])
def test_bad_arguments_raise_config_error(args, field, theory):
    with pytest.raises(ConfigError, match=field) as info:
        bearing_coefficients(*args, GEO, theory)
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_bad_theory_and_geometry_type():
    with pytest.raises(ConfigError, match="theory"):
        bearing_coefficients([1000.0, 0.0], 100.0, 0.02, GEO, "long")
    with pytest.raises(ConfigError, match="geometry"):
        bearing_coefficients([1000.0, 0.0], 100.0, 0.02, (0.1, 0.05, 1e-4))
    with pytest.raises(ConfigError, match="cavitation"):
        bearing_coefficients([1000.0, 0.0], 100.0, 0.02, GEO, cavitation="elrod")


# ---------------------------------------------------------------------------
# 6. Oil viscosity
# ---------------------------------------------------------------------------
def test_oil_viscosity_reference_points():
    assert oil_viscosity(68, 40) == pytest.approx(68e-6 * 870.0, rel=1e-9)
    assert oil_viscosity(68, 40, density_kg_m3=850.0) == pytest.approx(68e-6 * 850.0, rel=1e-9)
    # 100 C value: explicit, and the VI~100 rule for ISO VG 68 (8.5 cSt)
    assert oil_viscosity(68, 100, viscosity_index_100C_cSt=9.0) == pytest.approx(9.0e-6 * 870.0, rel=1e-9)
    assert oil_viscosity(68, 100) == pytest.approx(8.5e-6 * 870.0, rel=1e-9)
    assert oil_viscosity(32, 100) == pytest.approx(5.5e-6 * 870.0, rel=1e-9)


def test_oil_viscosity_walther_interpolation():
    # ASTM D341 by hand: log10 log10(nu + 0.7) linear in log10 T
    nu40, nu100, t = 68.0, 8.5, 60.0
    y = lambda nu: math.log10(math.log10(nu + 0.7))
    x = lambda tc: math.log10(tc + 273.15)
    yt = y(nu40) + (y(nu100) - y(nu40)) * (x(t) - x(40)) / (x(100) - x(40))
    nu_t = 10 ** (10**yt) - 0.7
    assert oil_viscosity(68, 60) == pytest.approx(nu_t * 1e-6 * 870, rel=1e-12)
    assert 25e-6 * 870 < oil_viscosity(68, 60) < 32e-6 * 870  # typical VG 68 at 60 C: ~28 cSt
    temps = np.linspace(20, 120, 11)
    mus = [oil_viscosity(46, tc) for tc in temps]
    assert np.all(np.diff(mus) < 0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(iso_vg=0.0), "iso_vg"),
        (dict(iso_vg=float("nan")), "iso_vg"),
        (dict(temperature_C=500.0), "temperature_C"),
        (dict(density_kg_m3=-1.0), "density_kg_m3"),
        (dict(viscosity_index_100C_cSt=80.0), "viscosity_index_100C_cSt"),
        (dict(iso_vg=5000.0), "iso_vg"),
    ],
)
def test_oil_viscosity_bad_input(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        oil_viscosity(**kwargs)
