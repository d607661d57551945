"""Up-front estimates of the memory and disk a run needs, refused with the figure and the limit.

The model of the peak resident memory (measured with ``/usr/bin/time``-style ``ru_maxrss`` on the
rigid case, 43 DOFs, and the coarse reduced case, 425 DOFs; the coefficients are the measured
slopes rounded up):

* steady states (fourier, exact): 350 MB + the line phasor tables (16 B per line and sample, kept up to
  1 GiB, then evaluated in chunks; ~180 lines rigid, ~390 reduced) + 1.2 kB per sample (forces,
  projections, the dataset);
* transient: 350 MB + 40 B per DOF and sample (q, q̇ and Exudyn's histories: 1.5 kB/sample measured
  at 43 DOFs, 13.7 kB at 425) over the recorded window and one settling chunk (≤ 1 s) + 1.2 kB per sample.

``results.nc`` holds (3·bearings + meshes + 2) doubles per sample (20.4 MB for the default window).
The limit is the memory available now (``MemAvailable``), or ``GEARBOX_MEMORY_LIMIT_GB``.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from ..model.kinematics import compound_kinematics
from gearbox_base.env import memory_limit_bytes, size_text
from gearbox_base.units import ConfigError

BASE_B = 350e6
PHASOR_CAP_B = 1024 * 2 ** 20
LINES = 400                 # phasor lines assumed before the solve (measured 181 rigid, 387 reduced)
PER_SAMPLE_B = 1.2e3
PER_DOF_SAMPLE_B = 40.0
DISK_PER_SAMPLE_B = 8 * (3 * 10 + 16 + 2)     # 10 bearings, 16 meshes


def available_bytes() -> float:
    return memory_limit_bytes()


def samples(cfg, n_periods: int | None = None) -> int:
    return int((n_periods or cfg.solver.n_mesh_periods) * cfg.solver.samples_per_period)


def estimate_bytes(solver: str, n_samples: int, n_dof: int, settle_samples: int = 0) -> float:
    """Peak memory of one run (see the module docstring)."""
    if solver == "transient":
        T = n_samples + settle_samples
        return BASE_B + T * (PER_DOF_SAMPLE_B * n_dof) + n_samples * PER_SAMPLE_B
    return BASE_B + min(16.0 * LINES * n_samples, PHASOR_CAP_B) + n_samples * PER_SAMPLE_B


def _gb(b: float) -> str:
    return size_text(b)


def check_memory(cfg, solver: str, n_dof: int, n_periods: int | None = None, window_field: str | None = None,
                 settle_auto: bool = False, parallel: int = 1) -> float:
    """Refuse a run whose estimate exceeds the available memory; returns the estimate [B].

    ``window_field``: what sets the window (named in the message); ``parallel``: runs at once (sweep workers)."""
    T = samples(cfg, n_periods)
    settle = 0
    if solver == "transient" and settle_auto and cfg.lumped_stage is None:
        settle = int(compound_kinematics(cfg).frequencies_Hz["f1"] * cfg.solver.samples_per_period)  # ≤ 1 s chunk
    per = estimate_bytes(solver, T, n_dof, settle)
    limit = available_bytes()
    if parallel * per > limit:
        spp = cfg.solver.samples_per_period
        n_fit = _periods_that_fit(solver, n_dof, settle, limit / parallel, spp)
        raise ConfigError(f"{window_field or '[solver] n_mesh_periods'}: {T} samples ({T // spp} periods × {spp} samples) "
                          f"× {n_dof} DOFs need ~{_gb(parallel * per)} ({solver}"
                          f"{f', {parallel} runs at once' if parallel > 1 else ''}); the limit is {_gb(limit)} "
                          f"(available memory): at most ~{n_fit} periods fit")
    return parallel * per


def _periods_that_fit(solver, n_dof, settle, limit, spp) -> int:
    lo, hi = 0, 10 ** 9
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if estimate_bytes(solver, mid * spp, n_dof, settle) <= limit:
            lo = mid
        else:
            hi = mid - 1
    return lo


def check_disk(out, cfg, n_periods: int | None = None, files: int = 1) -> None:
    """Refuse when ``results.nc`` (``files`` of them) would not fit on the file system of ``out``."""
    need = files * samples(cfg, n_periods) * DISK_PER_SAMPLE_B
    p = Path(out).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        free = shutil.disk_usage(p).free
    except OSError:
        return
    if need > free:
        raise ConfigError(f"--out: results.nc would take ~{_gb(need)}, the file system of {str(p)!r} has {_gb(free)} free; "
                          "shorten the window or give --out elsewhere")


REDUCE_PER_NODE_B = 15e3    # gearbox reduce, peak: 12.1 GB measured at 853k nodes (Tet10, 2 shells)


def check_reduction_memory(n_nodes: int, mesh_size: float | None = None) -> float:
    """Refuse a reduction whose peak (measured rate per node) cannot fit, even with the factor out of core
    (which ``REDUCED_CASE_OUT_OF_CORE=auto`` does by itself, roughly halving the peak).  ``mesh_size`` [m]: the
    nodes are estimated before meshing at that size (a lower bound), and the message says so."""
    need = BASE_B + REDUCE_PER_NODE_B * n_nodes
    limit = available_bytes()
    from reduced_case.linalg.environment import choice
    ooc = choice("REDUCED_CASE_OUT_OF_CORE") != "never"
    if (0.5 * need if ooc else need) > limit:
        fit = int((limit / (0.5 if ooc else 1.0) - BASE_B) / REDUCE_PER_NODE_B)
        what = (f"mesh_size (--mesh-size): {mesh_size:g} m gives at least ~{n_nodes:.3g} nodes (estimated from the "
                "solid volume, before meshing), which" if mesh_size else f"mesh: {n_nodes} nodes")
        raise ConfigError(f"{what} need ~{_gb(need)} to reduce ({_gb(REDUCE_PER_NODE_B * 853e3)} "
                          f"measured at 0.85 M nodes{', about half with the factor out of core' if ooc else ''}); the "
                          f"limit is {_gb(limit)} (available memory): use a coarser --mesh-size (~{fit} nodes fit)")
    return need
