"""Literature validation of the lumped planetary stage (:mod:`mbs.model.lumped`).

The lumped stage follows Lin & Parker (1999) [LP99]: three DOF per member
(u = r·θ, x, y; planets on radial/tangential axes), mesh springs along the
lines of action, sun/ring/carrier on bearings to ground, planets on bearings
to the carrier.  Two published tables of natural frequencies are reproduced:

[LP99]  J. Lin, R. G. Parker, "Analytical characterization of the unique
        properties of planetary gear free vibration", J. Vib. Acoust. 121
        (1999) 316-321: Table 1 (parameters), Table 2 (natural frequencies);
        also J. Lin, PhD thesis, Ohio State University (2000), Table C.1 /
        Table 3.1 (N = 3, 4, 5).
[CP12]  C. G. Cooley, R. G. Parker, "Vibration properties of high-speed
        planetary gears with gyroscopic effects", J. Vib. Acoust. 134 (2012)
        061014: Table 1 (parameters), Table 2 (dimensionless natural
        frequencies ω/sqrt(k_p/m_p) at carrier speed Ω_c = 0).

The tables were read from their open-source reproductions, which quote them
verbatim as the expected values of their own regression tests:
  * github.com/gfsReboucas/Drivetrain, ``Lin_Parker_99.m`` (``test_01`` =
    LP99 Table 1/2 and Lin 2000 Table C.1/3.1; ``test_02`` = CP12 Table 1/2 at
    Ω_c = 0), and
  * github.com/gfsReboucas/Drivetrain-python, ``tests/test_lin_parker_1999.py``
    (same numbers, grouped into rotational / translational / planet modes).
Each table entry is compared to the model within 0.1 % (the observed maximum
deviation is 0.037 % for LP99 and 0.048 % for CP12, see the notes below).

Geometry note (why the radii below are not Table 1's)
-----------------------------------------------------
LP99/CP12 write the model in u = r·θ coordinates and tabulate I/r²; the radii
then never enter the equations: every mesh is a unit-lever spring whose line
makes the pressure angle α with the planet's tangential axis.  ``mbs.model.lumped``
instead builds the real line-of-action geometry (line tangent to the sun /
ring base circle at ψ ∓ α) and takes each body's lever arm from it.  That is
the same model only if the geometry closes, r_s + r_p = R cos α_s and
r_r − r_p = R cos α_r.  The Table 1 "base diameters" of LP99 (77.4, 100.3,
275.0 mm, carrier 176.8 mm) do not close with α = 24.6° (R cos α = 80.4 mm vs
r_s + r_p = 88.85 mm and r_r − r_p = 87.35 mm): with them the planet's lever
arms become 41.7/57.1 mm instead of 50.15 mm and the spectrum moves by up to
≈ 5 % (e.g. the 1091 Hz translational pair → 1041 Hz).  The tests therefore
keep every tabulated inertia, mass, stiffness and angle and choose radii that
close the geometry (two different closures, to show that the result does not
depend on the radii, as in LP99).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg as sla

from mbs.model.config import LumpedStage
from mbs.model.lumped import build_lumped_stage
from mbs.solvers.modal import run_modal
from mbs.model.system import assemble

TWO_PI = 2.0 * math.pi

# --------------------------------------------------------------------------------------------
# Lin & Parker (1999), Table 1 (= Lin 2000, Table C.1).  Sun, ring, carrier, planet.
#   mass [kg]               0.4    2.35   5.43   0.66
#   I/r² [kg]               0.39   3.0    6.29   0.61
#   diameter [mm]           77.4   275.0  176.8  100.3   (carrier: planet circle diameter)
#   mesh stiffness          k_sp = k_rp = 5e8 N/m
#   bearing stiffness       k_s = k_r = k_c = k_p = 1e8 N/m
#   torsional stiffness     k_su = 0, k_ru = 1e9 N/m, k_cu = 0 (as k_u on u = r θ)
#   pressure angle          α_s = α_r = 24.6°
# --------------------------------------------------------------------------------------------
LP99_ALPHA = math.radians(24.6)
LP99_RADII = dict(sun=77.4e-3 / 2, ring=275.0e-3 / 2, carrier=176.8e-3 / 2, planet=100.3e-3 / 2)
LP99_PARAMS = dict(
    mass_sun=0.4, mass_ring=2.35, mass_carrier=5.43, mass_planet=0.66,
    I_r2_sun=0.39, I_r2_ring=3.0, I_r2_carrier=6.29, I_r2_planet=0.61,
    pressure_angle_sun=LP99_ALPHA, pressure_angle_ring=LP99_ALPHA,
    k_mesh_sun=5e8, k_mesh_ring=5e8,
    k_bearing_sun=1e8, k_bearing_ring=1e8, k_bearing_carrier=1e8, k_bearing_planet=1e8,
    k_torsion_sun=0.0, k_torsion_ring=1e9, k_torsion_carrier=0.0,
    carrier_speed=0.0, sun_speed=0.0, sun_torque=0.0, mesh_damping_ratio=0.0, stiffness_harmonic=0.0,
)

# Lin & Parker (1999) Table 2 / Lin (2000) Table 3.1 [Hz]:
#   rotational (6 simple), translational (6, each multiplicity 2), planet (3, each multiplicity N − 3).
LP99_TABLE = {
    3: dict(rotational=[0.0, 1475.7, 1930.3, 2658.3, 7462.8, 11775.3],
            translational=[743.2, 1102.4, 1896.0, 2276.4, 6986.3, 9647.9],
            planet=[]),
    4: dict(rotational=[0.0, 1536.6, 1970.6, 2625.7, 7773.6, 13071.1],
            translational=[727.0, 1091.0, 1892.8, 2342.5, 7189.9, 10437.6],
            planet=[1808.2, 5963.8, 6981.7]),
    5: dict(rotational=[0.0, 1567.4, 2006.1, 2614.8, 8065.4, 14253.1],
            translational=[710.0, 1072.0, 1888.1, 2425.3, 7382.4, 11172.3],
            planet=[1808.2, 5963.8, 6981.7]),
}

# --------------------------------------------------------------------------------------------
# Cooley & Parker (2012), Table 1.  Sun, ring, carrier, planet.
#   mass [kg]               3.00   7.64   12.00  1.86
#   I/r² [kg]               1.75   8.09   6.80   1.25
#   base diameter [mm]      55.75  109.7  88.6   27.0
#   mesh stiffness          100 N/µm
#   support stiffness       20, 100, 50, 10 N/µm (sun, ring, carrier, planet)
#   torsional stiffness     20, 100, 100 N/µm (sun, ring, carrier)
#   pressure angle          20°
# --------------------------------------------------------------------------------------------
CP12_ALPHA = math.radians(20.0)
CP12_RADII = dict(sun=55.75e-3 / 2, ring=109.7e-3 / 2, carrier=88.6e-3 / 2, planet=27.0e-3 / 2)
CP12_PARAMS = dict(
    mass_sun=3.0, mass_ring=7.64, mass_carrier=12.0, mass_planet=1.86,
    I_r2_sun=1.75, I_r2_ring=8.09, I_r2_carrier=6.80, I_r2_planet=1.25,
    pressure_angle_sun=CP12_ALPHA, pressure_angle_ring=CP12_ALPHA,
    k_mesh_sun=100e6, k_mesh_ring=100e6,
    k_bearing_sun=20e6, k_bearing_ring=100e6, k_bearing_carrier=50e6, k_bearing_planet=10e6,
    k_torsion_sun=20e6, k_torsion_ring=100e6, k_torsion_carrier=100e6,
    carrier_speed=0.0, sun_speed=0.0, sun_torque=0.0, mesh_damping_ratio=0.0, stiffness_harmonic=0.0,
)
CP12_SCALE_HZ = math.sqrt(10e6 / 1.86) / TWO_PI   # ω is tabulated over sqrt(k_p / m_p)

# Cooley & Parker (2012) Table 2, Ω_c = 0 (dimensionless).
CP12_TABLE = {
    3: dict(rotational=[0.9296, 1.090, 1.358, 1.931, 5.566, 7.741],
            translational=[0.7432, 1.018, 1.265, 1.487, 4.976, 6.282],
            planet=[]),
    4: dict(rotational=[0.9077, 1.046, 1.317, 2.013, 5.809, 8.383],
            translational=[0.7199, 1.001, 1.317, 1.481, 5.153, 6.488],
            planet=[0.9617, 4.320, 5.672]),
    5: dict(rotational=[0.8802, 1.019, 1.281, 2.090, 6.030, 8.986],
            translational=[0.6992, 0.9863, 1.344, 1.496, 5.317, 6.693],
            planet=[0.9617, 4.320, 5.672]),
}

RTOL = 1e-3          # 0.1 %: table rounding (0.1 Hz / 4 significant figures) plus the N = 4 LP99 note
MULT_RTOL = 1e-7     # frequencies closer than this are one (repeated) natural frequency
SHAPE_TOL = 1e-8     # modal kinetic-energy fraction regarded as zero


def closed_geometry(radii: dict, alpha: float, closure: str) -> dict:
    """Radii that close the line-of-action geometry (see module docstring).

    ``"gears"`` keeps the tabulated sun and planet radii and derives carrier
    and ring; ``"carrier"`` keeps the tabulated carrier radius and scales the
    sun and planet radii to fit it.
    """
    r_s, r_p = radii["sun"], radii["planet"]
    if closure == "gears":
        R = (r_s + r_p) / math.cos(alpha)
    elif closure == "carrier":
        R = radii["carrier"]
        scale = R * math.cos(alpha) / (r_s + r_p)
        r_s, r_p = r_s * scale, r_p * scale
    else:
        raise ValueError(closure)
    return dict(base_radius_sun=r_s, base_radius_planet=r_p, carrier_radius=R, base_radius_ring=r_s + 2 * r_p)


def stage(params: dict, radii: dict, alpha: float, n_planets: int, closure: str):
    p = dataclasses.replace(LumpedStage(), n_planets=n_planets, **params,
                            **closed_geometry(radii, alpha, closure))
    return assemble(build_lumped_stage(p))


def classified_modes(system, n_planets: int) -> dict:
    """Undamped, non-gyroscopic modes split into Lin & Parker's three types.

    rotational: central members (s, r, c) only rotate; translational: central
    members only translate; planet: central members do not move.  The test of
    each eigenvector is exact for every vector of a repeated eigenspace, so
    the arbitrary basis that ``eigh`` returns there does not matter.
    """
    names = system.dof_names
    w2, phi = sla.eigh(system.K, system.M)
    f = np.sqrt(np.clip(w2, 0.0, None)) / TWO_PI
    scale = np.sqrt(w2.max())
    f[np.abs(w2) < 1e-10 * scale ** 2] = 0.0
    energy = phi * (system.M @ phi)          # kinetic-energy fraction per DOF (columns sum to 1)
    central = [b + "." for b in ("s", "r", "c")]
    rot_idx = [i for i, n in enumerate(names) if n[:2] in central and n.endswith(".x")]
    tra_idx = [i for i, n in enumerate(names) if n[:2] in central and not n.endswith(".x")]
    out = {"rotational": [], "translational": [], "planet": [], "unclassified": []}
    for k in range(len(f)):
        e_rot, e_tra = energy[rot_idx, k].sum(), energy[tra_idx, k].sum()
        if e_rot < SHAPE_TOL and e_tra < SHAPE_TOL:
            kind = "planet"
        elif e_tra < SHAPE_TOL:
            kind = "rotational"
        elif e_rot < SHAPE_TOL:
            kind = "translational"
        else:
            kind = "unclassified"
        out[kind].append((f[k], phi[:, k]))
    return out


def distinct(freqs) -> list[tuple[float, int]]:
    """(frequency, multiplicity) of a sorted list of natural frequencies."""
    groups: list[list[float]] = []
    for x in sorted(freqs):
        if groups and abs(x - groups[-1][0]) <= MULT_RTOL * max(abs(x), 1.0):
            groups[-1].append(x)
        else:
            groups.append([x])
    return [(float(np.mean(g)), len(g)) for g in groups]


def check_against_table(modes: dict, table: dict, n_planets: int, scale: float = 1.0) -> float:
    """Assert structure and values; return the max relative deviation from the table."""
    assert not modes["unclassified"], "a mode is neither rotational, translational nor planet"
    expected_multiplicity = {"rotational": 1, "translational": 2, "planet": n_planets - 3}
    worst = 0.0
    for kind in ("rotational", "translational", "planet"):
        got = distinct([fk for fk, _ in modes[kind]])
        ref = sorted(v * scale for v in table[kind])
        assert len(got) == len(ref), f"{kind}: {len(got)} distinct frequencies, table has {len(ref)}"
        for (fk, mult), fr in zip(got, ref):
            assert mult == expected_multiplicity[kind], f"{kind} {fk:.1f} Hz has multiplicity {mult}"
            if fr == 0.0:
                assert fk == 0.0
                continue
            dev = abs(fk - fr) / fr
            worst = max(worst, dev)
            assert dev <= RTOL, f"{kind}: model {fk:.2f} Hz vs table {fr:.2f} Hz ({100 * dev:.3f} %)"
    return worst


def check_rotational_planets_identical(system, modes: dict, n_planets: int):
    """Lin & Parker: in rotational modes all planets move identically (in their own axes)."""
    names = system.dof_names
    blocks = [[names.index(f"p{i}.{d}") for d in ("x", "H", "V")] for i in range(1, n_planets + 1)]
    for fk, v in modes["rotational"]:
        amp = np.abs(v).max()
        for b in blocks[1:]:
            np.testing.assert_allclose(v[b], v[blocks[0]], atol=1e-7 * amp, err_msg=f"{fk:.1f} Hz")


@pytest.mark.parametrize("closure", ["gears", "carrier"])
@pytest.mark.parametrize("n_planets", [3, 4, 5])
def test_lin_parker_1999_table2(n_planets, closure):
    """LP99 Table 2 (N = 3, 4, 5): every natural frequency, type and multiplicity.

    N = 3 and 5 agree to the table's 0.1 Hz rounding.  For N = 4 three entries
    differ by more than rounding (model 727.27 / 1091.16 / 1536.54 Hz vs table
    727.0 / 1091.0 / 1536.6 Hz, ≤ 0.037 %); the MATLAB reproduction reports
    the same 727.27 / 1091.2 / 1536.5 Hz, so this is the table, not the model.
    """
    s = stage(LP99_PARAMS, LP99_RADII, LP99_ALPHA, n_planets, closure)
    assert s.n == 3 * (n_planets + 3)
    modes = classified_modes(s, n_planets)
    worst = check_against_table(modes, LP99_TABLE[n_planets], n_planets)
    assert worst < 4e-4
    check_rotational_planets_identical(s, modes, n_planets)
    # exactly one rigid-body mode (free carrier/sun rotation), and it is rotational
    assert sum(fk == 0.0 for fk, _ in modes["rotational"]) == 1


@pytest.mark.parametrize("n_planets", [3, 4, 5])
def test_cooley_parker_2012_table2_zero_speed(n_planets):
    """CP12 Table 2 at Ω_c = 0 (dimensionless, ω / sqrt(k_p/m_p)); max deviation 0.048 %."""
    s = stage(CP12_PARAMS, CP12_RADII, CP12_ALPHA, n_planets, "gears")
    modes = classified_modes(s, n_planets)
    check_against_table(modes, CP12_TABLE[n_planets], n_planets, scale=CP12_SCALE_HZ)
    check_rotational_planets_identical(s, modes, n_planets)
    # the project's modal solver (state-space, Ω = 0, undamped) gives the same spectrum
    f_solver = np.sort(run_modal(s, damped=False).natural_frequencies_Hz)
    f_eigh = np.sort([fk for kind in ("rotational", "translational", "planet") for fk, _ in modes[kind]])
    np.testing.assert_allclose(f_solver, f_eigh, rtol=1e-8)


@pytest.mark.parametrize("n_planets", [3, 4, 5])
def test_lin_parker_1999_table2_with_the_tables_own_radii(n_planets):
    """The lumped form keeps the literature's lever-arm convention (mbs.model.lumped), so the paper's Table 1
    radii — which do not close geometrically — reproduce Table 2 directly (the defaults of LumpedStage
    are that Table 1; carrier radius 88.4 mm)."""
    import dataclasses
    from mbs.model.config import LumpedStage
    from mbs.model.lumped import build_lumped_stage
    from mbs.model.system import assemble
    system = assemble(build_lumped_stage(dataclasses.replace(LumpedStage(), n_planets=n_planets)))
    modes = classified_modes(system, n_planets)
    assert check_against_table(modes, LP99_TABLE[n_planets], n_planets) < RTOL
