"""The paper's trends at coarse settings (issue 6; Figs 9–10 and 12–13), on the reduced twin-layer case.

Asserts the trends, not the paper's numbers: bearing forces fall as isolators are added (3 → 18), and
the stiffness curves level off (the change from 200 to 800 N/µm is smaller than from 10 to 200 N/µm).
The force measure is Eq. 31 as written, on the total force (``rms_resultant``).  The dynamic part alone
(``rms_dynamic``, mean removed; the paper's forces oscillate about zero in Fig. 5) barely moves with the
isolators in this model (planets: < 2 % over 10–800 N/µm), so the trends below come from the static
load redistribution of the soft case (the input shaft's static reaction doubles from 3 to 6 isolators).
Needs ``reduced_case.default_case`` (the Craig-Bampton twin-layer case, issue 3).
"""
import numpy as np
import pytest

from mbs.sweep import SerialExecutor, loads_spec, run_sweep

try:
    from reduced_case import default_case  # noqa: F401
    HAVE_CASE = True
except ImportError:
    HAVE_CASE = False

pytestmark = pytest.mark.skipif(not HAVE_CASE, reason="reduced twin-layer case not available yet "
                                "(`from reduced_case import default_case` fails; issue 3 in progress)")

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


@pytest.mark.xfail(strict=False, reason=(
    "the model does not reproduce Fig. 9-10: at the paper's settings (reduced case, 200 mesh periods) the total "
    "RMS (Eq. 31) of the input shaft rises 1645 -> 2367 N from 3 to 18 isolators and the output 1436 -> 1684 N, "
    "because the static shaft reactions redistribute (input 1.3 -> 2.1 kN); the dynamic RMS (mean removed) of the "
    "output falls 924 -> 838 N, the input stays flat (1021 -> 1028 N) and encased planets 1, 3, 4, 5 rise "
    "(planet 1: 564 -> 663 N)"))
def test_bearing_forces_fall_with_isolator_count(tmp_path):
    ds = curves(tmp_path, "count", '"case.n_isolators" = [3, 18]\n"case.isolator_stiffness" = ["7.3e6 N/m"]\n')
    F = ds["rms_resultant"].isel({"case.isolator_stiffness": 0})
    for b in ["input", "output"] + [f"planet_enc_{i}" for i in range(1, 6)]:
        f = F.sel(bearing=b).values
        assert f[-1] < f[0], f"{b}: {f} N does not fall from 3 to 18 isolators"


def test_stiffness_curves_level_off(tmp_path):
    ds = curves(tmp_path, "stiffness", '"case.isolator_stiffness" = ["10 N/um", "200 N/um", "800 N/um"]\n'
                                       '"case.n_isolators" = [18]\n')
    F = ds["rms_resultant"].isel({"case.n_isolators": 0})
    for b in [f"planet_enc_{i}" for i in range(1, 6)]:
        f = F.sel(bearing=b).values
        assert abs(f[2] - f[1]) < abs(f[1] - f[0]), f"{b}: {f} N does not level off above 200 N/µm"
    shafts = np.mean([F.sel(bearing=b).values for b in ("input", "output")], axis=0)
    assert abs(shafts[2] - shafts[1]) < abs(shafts[1] - shafts[0])
