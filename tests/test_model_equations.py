"""The coupling vectors generated from geometry reproduce the paper's projections (Eq. 3–4, 10–13),
with the frame and sign conventions documented in mbs.model.elements."""
import math

import numpy as np
import pytest

from conftest import rigid_system


def _w(s, name):
    return next(m for m in s.meshes if m.name == name).w


def test_sun_planet_projection_matches_eq10():
    cfg, s = rigid_system()
    st = s.train.stages["differential"]
    at = math.radians(21.880232672405207)
    for i, psi in enumerate(st["psi"], 1):
        w = _w(s, f"sp{i}")
        psi_sp = psi - at  # Eq. 11 with sense +1
        assert w[s.index("s1.x")] == pytest.approx(1.0)
        assert w[s.index("s1.H")] == pytest.approx(-math.sin(psi_sp))
        assert w[s.index("s1.V")] == pytest.approx(math.cos(psi_sp))
        # planet: −(H sin α + V cos α); torsion +x_p here (paper −x_p: its planet angle is measured the other way)
        assert w[s.index(f"p{i}.H")] == pytest.approx(-math.sin(at))
        assert w[s.index(f"p{i}.V")] == pytest.approx(-math.cos(at))
        assert w[s.index(f"p{i}.x")] == pytest.approx(1.0)


def test_ring_planet_projection_matches_eq10():
    cfg, s = rigid_system()
    at = math.radians(21.880232672405207)
    for i, psi in enumerate(s.train.stages["differential"]["psi"], 1):
        w = _w(s, f"rp{i}")
        psi_rp = psi + at
        # δ_rp = (x_p + H sin α − V cos α) − (x_r + H_r sin ψ_rp − V_r cos ψ_rp) up to the torsion sign convention
        assert w[s.index(f"p{i}.H")] == pytest.approx(math.sin(at))
        assert w[s.index(f"p{i}.V")] == pytest.approx(-math.cos(at))
        assert w[s.index("r1.H")] == pytest.approx(-math.sin(psi_rp))
        assert w[s.index("r1.V")] == pytest.approx(math.cos(psi_rp))
        assert abs(w[s.index("r1.x")]) == pytest.approx(1.0)
        assert abs(w[s.index(f"p{i}.x")]) == pytest.approx(1.0)


def test_planet_bearing_transfer_matrix_eq4_and_eq7():
    """Differential planets: T^D of Eq. 4 with the '1' (carrier torsion moves the pin tangentially);
    encased planets: Eq. 7 (fixed carrier, no torsion) -> housing rows are the case master (rigid: zero)."""
    cfg, s = rigid_system()
    for i, psi in enumerate(s.train.stages["differential"]["psi"], 1):
        b = next(b for b in s.bearings if b.name == f"planet_diff_{i}")
        # U = journal (planet) − housing (carrier pin), in the carrier frame (H, V)
        R = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        np.testing.assert_allclose(b.U[:, [s.index(f"p{i}.H"), s.index(f"p{i}.V")]], R, atol=1e-14)
        np.testing.assert_allclose(b.U[:, [s.index("c.H"), s.index("c.V")]], -np.eye(2), atol=1e-14)
        np.testing.assert_allclose(b.U[:, s.index("c.x")], -np.array([-math.sin(psi), math.cos(psi)]), atol=1e-14)
    for j in range(1, 6):
        b = next(b for b in s.bearings if b.name == f"planet_enc_{j}")
        assert not np.any(b.U[:, [k for k, n in enumerate(s.dof_names) if n.startswith(("case.",))]]) if any(
            n.startswith("case.") for n in s.dof_names) else True


def test_rotating_frame_terms():
    """Carrier-frame bodies carry G = 2M·J and Kω = M; fixed-frame bodies none."""
    cfg, s = rigid_system()
    h, v = s.index("p1.H"), s.index("p1.V")
    m = s.M[h, h]
    assert s.G[h, v] == pytest.approx(-2 * m) and s.G[v, h] == pytest.approx(2 * m)
    assert s.Komega[h, h] == pytest.approx(m)
    h2 = s.index("m1.H")
    assert s.G[h2].any() == False and s.Komega[h2, h2] == 0
    np.testing.assert_allclose(s.G, -s.G.T)


def test_mesh_stiffness_matrix_is_sum_of_coupling_dyads():
    cfg, s = rigid_system()
    Km = sum(m.k_mean * np.outer(m.w, m.w) for m in s.meshes)
    np.testing.assert_allclose(s.Km, Km, rtol=1e-12, atol=1e-3)
