import atexit
import functools
import os
import shutil
import tempfile

import pytest
from threadpoolctl import threadpool_limits

# A private reduced-case cache for this run (subprocesses inherit it): two suites on one machine never
# share or race on the user's cache; a test that is about the cache sets its own.
_CACHE = tempfile.mkdtemp(prefix="gearbox-test-cache-")
os.environ["MARINE_GEARBOX_CACHE"] = _CACHE
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

# A few-hundred-DOF dense algebra is fastest on one BLAS thread, and CI shares 2 cores.
threadpool_limits(1)

from mbs import api
from mbs.model.config import loads

RIGID = '[case]\nmodel = "rigid"\n'

# Without gravity the carrier journals carry no load and their film would whirl (a real instability of
# unloaded plain bearings); runs without gravity give those two bearings isotropic coefficients.
ISOTROPIC_CARRIER_JOURNALS = "".join(f"""
[bearing_coefficients.{n}]
kxx = "5e7 N/m"
kxy = 0
kyx = 0
kyy = "5e7 N/m"
cxx = "1e5 N*s/m"
cxy = 0
cyx = 0
cyy = "1e5 N*s/m"
""" for n in ("input", "output"))


@functools.lru_cache(maxsize=8)
def rigid_system(extra: str = ""):
    """The paper's gearbox with the rigid-case limit (bores fixed), assembled once per variant."""
    cfg = loads(RIGID + extra)
    return cfg, api.build_system(cfg)


@pytest.fixture(scope="session")
def baseline_rigid():
    return rigid_system()


@pytest.fixture(scope="session")
def reproduction_dir(tmp_path_factory):
    """One quick reproduction (gearbox reproduce --quick: 50-period window, 3 counts, 4 stiffnesses, both
    solvers, two sensitivity variants) shared by the tests that read it and by the paper notebooks."""
    from mbs.studies.reproduce import run_reproduction
    from mbs.studies.sweep import SerialExecutor
    out = tmp_path_factory.mktemp("reproduction")
    run_reproduction(out, ("fourier", "exact"), quick=True, executor=SerialExecutor(), log=lambda m: None)
    return out


def lumped_twin_layer_case(n_isolators: int, k_radial_N_m: float, c_radial_Ns_m: float):
    """A tiny stand-in for the reduced twin-layer case (tests only): the seven bores on a rigid inner shell
    of 800 kg (stiff 5e9 N/m links), the shell on n radial isolators to the ground; evenly spaced radial
    springs of stiffness k sum to (n/2)·k in every in-plane direction (tangential stiffness 0.1·k)."""
    import numpy as np
    from reduced_case.superelement import CaseSuperelement
    masters = ["in", "out"] + [f"m{j}" for j in range(1, 6)]
    names = [f"{m}.{d}" for m in masters for d in ("Y", "Z")] + ["inner.Y", "inner.Z"]
    n = len(names)
    K, C, M = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    ks = 5e9
    for i, m in enumerate(masters):
        for d, j in (("Y", n - 2), ("Z", n - 1)):
            a = names.index(f"{m}.{d}")
            K[np.ix_([a, j], [a, j])] += ks * np.array([[1, -1], [-1, 1]])
            M[a, a] = 5.0
    kk = 0.5 * n_isolators * (k_radial_N_m * 1.1)
    cc = 0.5 * n_isolators * (c_radial_Ns_m * 1.1)
    for j in (n - 2, n - 1):
        K[j, j] += kk
        C[j, j] += cc
        M[j, j] = 800.0
    fK = np.zeros((3, n))
    fC = np.zeros((3, n))
    fK[1, n - 2], fK[2, n - 1] = kk, kk   # force of the shell on the foundation through the isolators
    fC[1, n - 2], fC[2, n - 1] = cc, cc
    return CaseSuperelement(tuple(names), M, K, C, tuple(masters), foundation_K=fK, foundation_C=fC,
                            foundation_M=np.zeros((3, n)))


def assert_lsc_close(a, b, rel: float, what: str = ""):
    """Load-sharing values compared as the quantity b − 1 (``mbs.post.metrics.lsc_rel_diff``, the rule of
    `gearbox compare`), never as B itself: at B = 1.003 a tolerance on B is blind to B − 1."""
    import numpy as np
    from mbs.post.metrics import lsc_rel_diff
    worst = max(abs(lsc_rel_diff(x, y)) for x, y in zip(np.atleast_1d(a), np.atleast_1d(b)))
    assert worst <= rel, f"{what}: LSC − 1 differs by {worst:.3e} (relative to the reference's), tolerance {rel:g}"
    return worst
