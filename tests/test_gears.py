"""Gear geometry vs values derived independently from the paper's Table 2 (normal module 2.5 mm, αn = 20°,
β = 25°, standard addendum, no profile shift; listed below), and the Eq. 8–9 Fourier series vs an exact
contact-line-length integral."""
import math

import numpy as np
import pytest

from mbs.model import gears as G

AN, BETA, MN = math.radians(20), math.radians(25), 2.5e-3


def test_transverse_angles_and_pitch():
    assert math.degrees(G.transverse_pressure_angle(AN, BETA)) == pytest.approx(21.8802, abs=5e-5)
    assert math.degrees(G.base_helix_angle(AN, BETA)) == pytest.approx(23.3990, abs=5e-5)
    assert G.transverse_base_pitch(MN, AN, BETA) * 1e3 == pytest.approx(8.0417, abs=5e-5)


@pytest.mark.parametrize("z, rb_mm", [(41, 52.475), (94, 120.308), (229, 293.090), (91, 116.468), (59, 75.512), (209, 267.493)])
def test_base_radii(z, rb_mm):
    assert G.base_radius(z, MN, AN, BETA) * 1e3 == pytest.approx(rb_mm, abs=5e-4)


@pytest.mark.parametrize("z1, z2, internal, eps", [(41, 94, False, 1.5366), (94, 229, True, 1.6462),
                                                   (91, 59, False, 1.5577), (59, 209, True, 1.6268)])
def test_transverse_contact_ratio(z1, z2, internal, eps):
    assert G.transverse_contact_ratio(z1, z2, MN, AN, BETA, internal) == pytest.approx(eps, abs=5e-5)


def test_overlap_ratio_per_helix():
    assert G.overlap_ratio(0.060, MN, BETA) == pytest.approx(3.2286, abs=5e-5)
    assert G.overlap_ratio(0.080, MN, BETA) == pytest.approx(4.3048, abs=5e-5)


def test_harmonic_magnitudes_of_model_notes():
    A, B = G.fourier_coefficients(1.5366, 3.2286, 5)
    pct = np.hypot(A, B) * 100
    assert pct == pytest.approx([2.670, 0.231, 0.356, 0.030, 0.060], abs=1e-3)


@pytest.mark.parametrize("ea, eb", [(1.5366, 3.2286), (1.6462, 3.2286), (1.5577, 4.3048), (1.3, 0.7)])
def test_fourier_series_equals_exact_contact_length(ea, eb):
    """Eq. 9 (complex, incl. phase) vs the FFT of the exact line-length function; tolerance 2e-5 of the
    mean from the 4000-strip face discretisation and 4096-point time sampling."""
    tau = np.arange(4096) / 4096
    L = G.exact_contact_length(tau, ea, eb)
    c = np.fft.rfft(L) / len(L)
    assert c[0].real == pytest.approx(1.0, abs=1e-4)
    A, B = G.fourier_coefficients(ea, eb, 5)
    np.testing.assert_allclose(2 * c[1:6], A - 1j * B, atol=2e-5)
    # and the closed form of the magnitude, 2|sin(kπεα)·sin(kπεβ)|/(k²π²εαεβ)
    h = np.arange(1, 6)
    mag = 2 * np.abs(np.sin(h * np.pi * ea) * np.sin(h * np.pi * eb)) / (h ** 2 * np.pi ** 2 * ea * eb)
    np.testing.assert_allclose(np.hypot(A, B), mag, rtol=1e-10, atol=1e-14)


def test_mesh_stiffness_evaluation_matches_harmonics():
    ms = G.MeshStiffness(2e9, *G.fourier_coefficients(1.5366, 3.2286, 5))
    tau = np.linspace(0, 1, 257)
    k_direct = ms(tau - 0.3)
    kappa = ms.complex_harmonics(0.3)
    f = 1.0
    k_lines = ms.k_mean + (kappa[None, :] * np.exp(2j * np.pi * np.outer(tau, np.arange(1, 6)) * f)).real.sum(axis=1)
    np.testing.assert_allclose(k_lines, k_direct, rtol=1e-12)


def test_iso6336_stiffness_in_expected_range():
    """c' of ISO 6336-1 method B for solid steel gears is ~14 N/(mm·µm) times cos β; c_γα ~ 18–22."""
    c = G.iso6336_single_tooth_stiffness(41, 94, BETA, AN) / 1e9
    assert 11 < c < 15
    k = G.iso6336_mesh_stiffness(c * 1e9, 1.5366, 0.12)
    assert 1.5e9 < k < 3e9
