"""The isolator studies at coarse settings (Figs 9–10 and 12–14), on the reduced twin-layer case:
what the model shows, on the total (Eq. 31 as written, ``rms_resultant``) and the dynamic RMS (mean
removed, ``rms_dynamic``).

With the train attached to the case physically (carrier tilt, supports against the case: issue 16) the
static loads no longer redistribute with the isolators (the journals' and planets' means change by
< 1 %), so both RMS measures move only with the dynamics:

* count 3 → 18: the carrier journals' dynamic forces fall (input −0.5 %, output −27 % at these settings, with
  the output shaft carried by the carrier: the paper's direction), their total RMS does not rise; the
  encased planets' total RMS is their static mesh reaction (±0.3 %);
* stiffness 10 → 200 → 800 N/µm: the encased planets' dynamic RMS falls (the paper's direction), the
  journals' dynamic RMS rises and faster above 200 N/µm (the paper's level-off is not reproduced),
  B_m rises (the paper: falls) and B_p barely moves (< 1e-3).
"""
import numpy as np
import pytest

pytestmark = pytest.mark.slow       # the quick tier (-m "not slow") leaves this module out

from mbs.studies.sweep import SerialExecutor, loads_spec, run_sweep


COARSE = """
[config]
case.model = "reduced"
bearings.theory = "short"
solver.n_mesh_periods = 50
"""


def curves(tmp_path, name, parameters):
    rep = run_sweep(loads_spec(COARSE + "[parameters]\n" + parameters), tmp_path / name, executor=SerialExecutor(),
                    figures=False)
    assert rep.failed == 0 and rep.done == rep.n_cases
    import xarray as xr
    return xr.open_dataset(tmp_path / name / "sweep.nc", engine="h5netcdf")


def test_isolator_count(tmp_path):
    ds = curves(tmp_path, "count", '"case.n_isolators" = [3, 18]\n"case.isolator_stiffness" = ["7.3e6 N/m"]\n')
    sel = {"case.isolator_stiffness": 0}
    tot, dyn = ds["rms_resultant"].isel(sel), ds["rms_dynamic"].isel(sel)
    mean = ds["bearing_force_mean"].isel(sel)
    for b in ("input", "output"):
        t, d = tot.sel(bearing=b).values, dyn.sel(bearing=b).values
        assert t[1] < 1.01 * t[0] and d[1] < d[0], f"{b}: total {t}, dynamic {d} N from 3 to 18"
    for b in ["input", "output"] + [f"planet_enc_{i}" for i in range(1, 6)]:
        m = mean.sel(bearing=b).values                       # (count, direction)
        assert np.linalg.norm(m[1] - m[0]) < 0.01 * np.linalg.norm(m[0]), f"{b}: static load {m} N redistributes"
    for i in range(1, 6):
        t = tot.sel(bearing=f"planet_enc_{i}").values
        assert abs(t[1] / t[0] - 1) < 5e-3, f"planet_enc_{i}: total {t} N"


def test_isolator_stiffness(tmp_path):
    ds = curves(tmp_path, "stiffness", '"case.isolator_stiffness" = ["10 N/um", "200 N/um", "800 N/um"]\n'
                                       '"case.n_isolators" = [18]\n')
    sel = {"case.n_isolators": 0}
    dyn, B = ds["rms_dynamic"].isel(sel), ds["B"].isel(sel)
    for i in range(1, 6):
        d = dyn.sel(bearing=f"planet_enc_{i}").values
        assert d[2] < d[1] < d[0], f"planet_enc_{i}: dynamic {d} N does not fall with the isolator stiffness"
    for b in ("input", "output"):
        d = dyn.sel(bearing=b).values
        assert d[0] < d[1] < d[2] and d[2] - d[1] > d[1] - d[0], f"{b}: dynamic {d} N"
    bm = B.sel(stage="encased").values
    bp = B.sel(stage="differential").values
    assert bm[0] < bm[1] < bm[2]
    assert np.ptp(bp) < 1e-3
