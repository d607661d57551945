"""single_thread(): every BLAS the solvers use runs on one thread inside the block, including scipy's,
which is loaded only by the first scipy.linalg import (a fresh process, so nothing is loaded yet)."""
import json
import subprocess
import sys

import pytest

CODE = """
import json
from mbs.studies.sweep.threads import single_thread
from threadpoolctl import threadpool_info
with single_thread():
    import scipy.linalg
    inside = [(i["filepath"], i["num_threads"]) for i in threadpool_info() if i["user_api"] == "blas"]
print(json.dumps(inside))
"""


def test_single_thread_covers_scipy_blas_loaded_later():
    pytest.importorskip("threadpoolctl")
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True,
                         env={"PATH": "/usr/bin:/bin", "OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2"})
    libs = json.loads(out.stdout.strip().splitlines()[-1])
    assert len(libs) >= 2, libs            # numpy's and scipy's bundled OpenBLAS
    assert all(n == 1 for _, n in libs), libs
