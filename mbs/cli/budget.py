"""Up-front estimates of the memory and disk a run needs, refused with the figure and the limit.

The model of the peak resident memory (measured with ``/usr/bin/time``-style ``ru_maxrss`` on the
rigid case, 43 DOFs, and the coarse reduced case, 425 DOFs; the coefficients are the measured
slopes rounded up):

* steady states (fourier, exact): 350 MB + the line phasor tables (16 B per line and sample, kept up to
  1 GiB, then evaluated in chunks; ~180 lines rigid, ~390 reduced) + 1.2 kB per sample (forces,
  projections, the dataset);
* transient: 350 MB + 40 B per DOF and sample (q, q̇ and Exudyn's histories: 1.5 kB/sample measured
  at 43 DOFs, 13.7 kB at 425) over the recorded window and one settling chunk (≤ 1 s) + 1.2 kB per sample.

The disk a command writes, measured on the default window (51,200 samples): ``results.nc`` 20.46 MB (69 kB
fixed + 398 B per sample, from 1.34 MB at 3,200 samples), a figure 67-187 kB, ``summary.json`` 21 kB; a sweep
case record (``cases/<key>.json``) 25 kB.  The estimates round these up (:data:`DISK_PER_SAMPLE_B`,
:data:`FIGURE_B` ...) and are checked against the free space of ``--out``'s file system before any work,
with the figures in MB where GB would read 0.0.

The memory limit is the memory available now (``MemAvailable``), or ``GEARBOX_MEMORY_LIMIT_GB``.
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
DISK_PER_SAMPLE_B = 410.0  # results.nc per time sample (398 B measured)
RESULTS_FIXED_B = 100e3    # results.nc without its histories (69 kB measured)
FIGURE_B = 200e3           # one PNG (67-187 kB measured)
SUMMARY_B = 50e3           # summary.json (21 kB measured)
CASE_RECORD_B = 40e3       # one sweep or design record, cases/<key>.json (25 kB measured)
RUN_FIGURES = 5            # figures of gearbox run / transient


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


def results_bytes(n_samples: int) -> float:
    """Size of one ``results.nc`` of ``n_samples`` time samples [B]."""
    return RESULTS_FIXED_B + n_samples * DISK_PER_SAMPLE_B


def check_free(out, need: float, what: str, hint: str = "shorten the window or give --out elsewhere") -> None:
    """Refuse when ``need`` bytes (``what`` they are) would not fit on the file system of ``out``."""
    p = Path(out).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        free = shutil.disk_usage(p).free
    except OSError:
        return
    if need > free:
        raise ConfigError(f"--out: {what} would take ~{_gb(need)}, the file system of {str(p)!r} has {_gb(free)} "
                          f"free; {hint}")


def check_disk(out, cfg, n_periods: int | None = None, files: int = 1, figures: int = RUN_FIGURES) -> None:
    """Refuse when the outputs of a run -- ``files`` results.nc, ``figures`` PNGs, the summary -- would not fit
    on the file system of ``out``."""
    need = files * results_bytes(samples(cfg, n_periods)) + figures * FIGURE_B + SUMMARY_B
    what = f"results.nc{f' ({files} of them)' if files > 1 else ''}" + (f", {figures} figures" if figures else "") + \
        " and summary.json"
    check_free(out, need, what)


def check_sweep_disk(out, cases, save_results: bool, figures: bool) -> None:
    """Refuse a sweep whose store (a record per case, its results.nc with ``save_results``), sweep.nc, summary
    and figures would not fit on the file system of ``out`` (the cases already in the store count too: a
    conservative bound)."""
    per = CASE_RECORD_B + (results_bytes(max(c.config["solver"]["n_mesh_periods"] * c.config["solver"]
                                             ["samples_per_period"] for c in cases)) if save_results and cases else 0)
    need = len(cases) * (per + 2e3) + SUMMARY_B + (6 * FIGURE_B if figures else 0)
    check_free(out, need, f"the store of {len(cases)} cases{' with their results.nc' if save_results else ''}, "
               "sweep.nc, summary.json" + (" and the figures" if figures else ""),
               "give --out elsewhere or sweep fewer cases")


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


def check_montecarlo(out, cfg, n_samples: int, n_units: int, n_inputs: int, figures: bool) -> None:
    """Refuse a Monte-Carlo run whose memory or disk would not fit, before any unit response.

    Per sample it keeps ``n_inputs`` inputs and 5P + 11 outputs (P planets: per-planet LSC of both mesh kinds,
    B of two stages, peak and both RMS of the P + 2 journals and planets and the foundation), as doubles: three
    copies at the peak (chunks, the concatenation, the dataset and its statistics); on disk samples.nc and the
    chunks kept for a resume.  Independently of the samples, the histories of the 1 + ``n_units`` unit
    responses, twice (the histories and the tables made of them)."""
    planets = cfg.differential.n_planets + cfg.encased.n_planets
    values = n_inputs + 5 * planets + 11
    T = samples(cfg)
    tables = 2 * 8.0 * (1 + n_units) * T * (2 * planets + 2 * (planets + 3))
    need = BASE_B + tables + 3 * 8.0 * values * n_samples
    limit = available_bytes()
    if need > limit:
        fit = max(0, int((limit - BASE_B - tables) / (3 * 8.0 * values)))
        raise ConfigError(f"--samples / montecarlo.samples: {n_samples} samples × {values} values each and "
                          f"{1 + n_units} unit responses of {T} time samples need ~{_gb(need)}; the limit is "
                          f"{_gb(limit)} (available memory): at most ~{fit} samples fit")
    disk = 2 * 8.0 * values * n_samples + (8 * FIGURE_B if figures else 0) + SUMMARY_B
    check_free(out, disk, f"samples.nc and the chunks kept for a resume ({n_samples} samples)" +
               (" and the figures" if figures else ""), "give --out elsewhere or draw fewer samples")


def check_optimize_disk(out, st) -> None:
    """Refuse an optimisation whose store (a record per proposed design and per reference design, counted from the
    population, the generations and the reference sweeps' closed-form sizes), its ``report`` design folders (a
    ``gearbox run`` each) and its figures would not fit on the file system of ``out``."""
    from ..studies.sweep import load_spec
    from ..studies.sweep.cases import count_cases
    designs = st.population * st.generations + sum(count_cases(load_spec(r)) for r in st.references)
    cfg = st.config()
    need = designs * CASE_RECORD_B + st.report * (results_bytes(samples(cfg)) + RUN_FIGURES * FIGURE_B + SUMMARY_B) \
        + 2 * FIGURE_B + 2 * SUMMARY_B
    check_free(out, need, f"the store of up to {designs} designs, {st.report} design report(s) (a gearbox run each) "
               "and the figures", "give --out elsewhere")
