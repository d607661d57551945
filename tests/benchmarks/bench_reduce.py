"""Benchmark of the reduced-case pipeline (not a test; run by hand).

    python tests/benchmarks/bench_reduce.py                   # default coarse mesh, geometry -> file
    python tests/benchmarks/bench_reduce.py --paper           # paper-scale Tet10 (>= 800k nodes, h = 15 mm), two-level
    python tests/benchmarks/bench_reduce.py --paper --direct  # same mesh, single-level CB of the whole case (> 20 GB)
    python tests/benchmarks/bench_reduce.py --paper --mesh-size 0.03 --cutoff 800 [--mesh FILE.msh]
    python tests/benchmarks/bench_reduce.py --level2 [--repeat 20]   # with_isolators on the cached default case

Default: builds the geometry and the coarse Tet10 mesh, reduces both shells (two-level,
no cache), assembles 18 isolators and writes the reduced-case file.  ``--paper``: meshes
the same geometry finely (853k nodes at the default 15 mm; the paper's model has 829k) and runs
the same two-level pipeline as ``gearbox reduce`` (both shells reduced with all 102 candidate
seats as interfaces, then 18 isolators assembled), printing nodes, DOFs, each phase's time and
the peak memory; the cutoff defaults to 800 Hz there (see the printed note).  ``--direct``:
single-level Craig-Bampton of the whole case with the 18 isolators, as in the paper.

Measured here (2 cores, 24 GiB; 2026-12-12, seventh session; no thread variables set).  The run
now prints the CPU steal (core-seconds the hypervisor took): the VM's speed swings with it, so
compare runs at similar steal only.
  paper scale, same mesh, all 102 seats per row, after the faster assembly (one sort for pattern and
    positions, in-place element matrices), the single-precision eigen tolerance 1e-4 (one Krylov step
    fewer per shell), the Krylov basis in 256-column Fortran chunks with in-place GEMMs, the seat
    modes' modal part subtracted in their own layout on all cores, and strided column blocks for
    MKL's spmm: 273.9, 243.5 (under py-spy) and 248.9 s at 0.1-0.2 % steal (median 248.9 s; 271.0 s
    just before PARDISO's upper triangle was taken by one mask), peak 12.08-12.10 GB.  Even at ~0 %
    steal the speed varies (inner factorisation 29.9-36.9 s between these runs).  Split (273.9 s run): inner
    shell 101 s (+ assembly 12.4 on the critical path; factorisation 36.9, eigen 17.2 for 80 vectors
    in 5 steps, seat modes 16.0, projection 19.4), outer 154 s (factorisation 55.8, eigen 41.6 for
    128 vectors in 8 steps, seat modes 25.7, projection 25.6).  Back-to-back just before it, the
    sixth-session code (3e9ac53): 344.0 s, 12.34 GB at 5 % steal (its inner factorisation took the
    same 36.9 s; its outer eigen 85.9 s).  Superelement against the double-precision run: frequencies
    below 800 Hz within 1.74e-5, bore FRFs within 9.97e-4 (1.7e-5 / 1.03e-3 before).  Both targets
    met: <= 300 s with 9-19 % to spare at low steal, <= 14 GB with 1.9 GB to spare.  In the slow
    phases the same code takes longer: 381.7 s at 13.8 % steal (inner factorisation 46.7 s, outer
    86.9 s), and `gearbox reduce` on the same mesh (the same pipeline plus the cache and checkpoint
    files and the progress display) 327.7 and 302.6 s at 2-3 % steal, peak 12.7 GB (its inner
    factorisation 42.2-42.4 s: the machine, not the command, was slower).
  default, cold, geometry -> file: 22.9, 24.1, 23.9 s (median 23.9 s), peak 0.94 GB, steal <= 1.9 %.
    Tried and dropped: the Gram products as (A V)ᵀ V (no faster); PARDISO's improved two-level
    factorisation (iparm[23] = 10) and serial METIS (iparm[1] = 2) (same factor, no faster); the
    parallel forward/backward solve settings (iparm[24] = 0/1/2: same).
Sixth session:
  paper scale, same mesh, all 102 seats per row, after 16-column Krylov blocks (were 32) and the seat
    modes solved 128 columns at a time straight into a Fortran-ordered array: 300.4 and 301.0 s,
    peak 12.27 / 12.34 GB.  Split (2nd run): inner shell 110 s (assembly 13, factorisation 35, eigen
    21 for 96 vectors in 6 steps, attachment modes 19, projection 23), outer 171 s (factorisation 62,
    eigen 57 for 144 vectors in 9 steps, attachment modes 23, projection 23).  Back-to-back A/B later
    in a slow phase: fifth-session code 466.5 s, 13.87 GB, this code 348.4 s, 12.34 GB -- but the
    unchanged phases (assembly + factorisation) also ran 0.77x as long in the second run (the VM sped
    up), so at equal speed the changed phases (eigen + seat modes) are ~0.89x and the whole run
    ~0.92x: ~300 s in a medium phase, ~350 s in a slow one.  Time target (<= 300 s) still NOT met
    with margin; memory (<= 14 GB) met with 1.7 GB to spare.  Earlier this session, the
    fifth-session code: 386.2 s, 13.87 GB.
  default, cold, this code, in the slow phase right after the A/B: 31.5, 28.9, 26.4 s (median 28.9 s),
    peak 0.91-0.93 GB; the block sizes interleaved on the default shells (level 1 only, five runs
    each): 16 -> median 24.8 s, 32 -> 25.2 s.
    Superelement against the double-precision run: frequencies below 800 Hz within 1.7e-5, bore FRFs
    within 1.03e-3 (unchanged).  Tried and dropped (measured): a Krylov space seeded with the seat
    loads' static responses and grown by inverse iteration on the unconverged Ritz vectors (no fewer
    steps than the random start); PARDISO's sparse right-hand-side solve (iparm[30] = 2: seat solves
    42 % faster, but the marked DOFs ordered last grew the factor 673 -> 878 M entries, 21 -> 46 s);
    a node-graph METIS ordering passed as a user permutation (analysis 10.8 -> 5.9 s, but factor
    +3.5 % entries and 3.6 s slower); 3x3 BSR or MKL-optimised sparse products (no faster); a scalar
    (node) mass matrix for M x X (no faster); 128-column Gram blocks (no faster); stopping the eigen
    iteration on an extrapolated error (one step less per shell, but the margin band 0.7 % off).
Fifth session:
  paper scale, same mesh and seats as below, after single-precision factors (0.25 M DOF on), MKL sparse
    BLAS, PARDISO's threads freed inside craig_bampton, the outer shell assembled during the inner's
    reduction and the memory trims: 380.6, 394.6 and 389.6 s in three runs (the VM's speed varied by
    ~25 % between them), peak 16.29 -> 13.70 / 13.87 GB after the memory trims -- memory target met,
    time target (<= 5 min) still NOT met.  Typical split (run 3): inner shell 124 s (assembly 17,
    factorisation 37 = analysis ~10 + single factor ~18-25, eigen 29 for 160 Krylov vectors,
    attachment modes 23, projection 23), outer shell 240 s with its assembly (30 s) hidden behind the
    inner's reduction (4 s wait): factorisation 71 (in core now: 4.4 GB single factor), eigen 83 (224
    vectors), attachment modes 49, projection 32.  Superelement against the double-precision run
    (546 s): frequencies below 800 Hz within 1.6e-5, bore FRFs within 1.1e-5 static, 1e-3 at 700 Hz
    among dense modes.  Single-precision random-solve errors: inner 2.4e-4, outer 4.4e-3
    (refinement ratio 0.24: accepted).
    Then with the margin-band convergence (level-1 modes converged to the superelement cutoff only):
    310.5 s, 13.87 GB on the same mesh (a fast phase of the VM; same superelement: 1.6e-5 / 1e-3 vs
    double); on a 836,460-node mesh (h = 15.15 mm, nearest the paper's 828,873 nodes): 314.3 s before
    it and 346.1 s after it in a slow phase (peaks 13.45 / 12.97 GB).  So ~310-350 s: the <= 300 s
    target is still missed by 3-15 %.
    --counts 3,6,9,12,15,18 (36 seats, the counts of the Figs 9-11 validation study): 249.2 s, peak
    13.87 GB -- both targets met for that study (attachment modes + projection 16 s inner, 19 s outer,
    instead of 46 and 81 s for 102 seats).
  default, cold: 25.2 s, peak 1.04 GB (shells below 0.25 M DOF stay in double precision).
Earlier (third and fourth sessions):
  default, cold (geometry -> file): 24.8 s and 24.7 s (26.2 / 27.3 s with OMP_NUM_THREADS=1), peak
    1.4 GB -- target <= 30 s met; the eigen solves are 13 s of it (K-free Rayleigh-Ritz + block 32:
    interleaved medians 7.64 -> 5.68 s and 14.13 -> 11.28 s for the two shells).  Earlier: 36.8 s,
    48.9 s before the pattern assembly and the blockwise projection.
  paper scale, h = 15 mm, 853,425 nodes, 485,432 Tet10, --mesh reused (meshing 21 s apart):
    all 102 seats per row: 546 s and 592 s in two runs, peak 13.07 GB (in the inner shell's projection).  Inner shell
    (940,884 DOF, factor 5.4 GB in core) 165 s: assembly 13, factor 48, eigen 41 (46 modes),
    attachment modes 31 (306), projection 33.  Outer shell (1,600,233 DOF, factor 8.9 GB OUT OF
    CORE: PARDISO's in-core estimate exceeded the 9.6 GB budget) 340 s: assembly 20, factor 129,
    eigen 96 (39 modes), attachment modes 66, projection 45 (second run: eigen 132, attachment modes
    85 -- the out-of-core solves vary with what the page cache holds).  Krylov basis at convergence:
    192 vectors for the inner shell's 4 fixed-interface modes below 1 kHz (+ 42 second-order constraint
    modes), 256 for the outer's 39; one 32-column iteration costs ~6 s in core (0.94 M DOF) and 14-22 s
    out of core (1.6 M DOF).
    --counts 3,6,9,12,15,18 (36 seats): 511 s, peak 12.39 GB, same superelement frequencies to the
    printed digits; attachment + projection 28 s (inner) and 41 s (outer) instead of 63 and 110 s, but
    the factorisations ran 1.5x slower in that run (73 / 143 s: a noisy VM).
  Memory target (<= 14 GB) met; time target (<= 5 min) NOT met: the two PARDISO factorisations alone
    take 177-216 s on 2 cores and the shift-invert eigen solves another 137-156 s.  Before this
    session the outer shell passed 20.5 GB in its eigen solve and the run was stopped.  "Peak" is the
    process's peak resident memory (ru_maxrss); the out-of-core factor's files (8.3 GB on disk) sat
    in the OS page cache meanwhile (10 GB cached at most), which the kernel can drop under pressure.
``--level2``: median and minimum time of ``TwinLayerCase.with_isolators`` on the
cached default shells over isolator counts 3..18 and several stiffnesses (each count's shell
diagonalisation is cached after its first call; the first calls are reported apart), against
the plain dense reference route (``tests/reduction_reference.py``), and the superelement sizes.

Measurements behind the defaults and comments of reduced_case (moved here from the library):
  linalg.factor: METIS nested dissection OpenMP-parallel (iparm[1] = 3): analysis 17 -> 10 s at
    0.94 M DOF.  Single-precision factors from 0.25 M DOF on (0.94 M DOF, 2 cores): factor 36.0 ->
    17.6 s, 32-RHS solve 3.8 -> 1.9 s, in-core estimate 7.1 -> 4.4 GB; the solves then accurate to
    ~3e-4 (random solution; 2e-7 residual).  SINGLE_PRECISION_MAX_ERROR: tiny case, outer shell
    random-solve error 6.7e-3 -> superelement 2e-6; refinement ratio 0.008 (inner) and 0.24 (outer
    paper-scale shell), ~1 for a (nearly) singular matrix, whose random-solve error alone can be
    small (9e-4 for a free body).  Factor memory budget (40 % of the memory): 13.0 GB peak with a
    7 GB inner-shell factor.  mkl_free_buffers after a factor: the paper-scale outer shell's
    projection ran 5 GB higher without.  The upper triangle by one mask: scipy's triu (via COO) took
    ~2 s of the 1.6 M-DOF outer shell's factorisation.
  linalg.sparse: MKL's sparse BLAS on the 0.95 M-DOF inner-shell stiffness, 64 columns, 2 cores:
    0.57 s against 1.89 s for row blocks in threads and 3.2 s for scipy (mass: 0.36 / 0.75 / 1.4 s);
    a column slice passed with its row stride: 64 of the 306 seat-mode columns 0.7 s against 1.0 s
    with a copy.  Row blocks in threads: 1.8x on 2 cores for a 64-column block of a 1e6-DOF stiffness.
  linalg.threads: OpenBLAS on one thread around PARDISO: 54 s -> 14 s for one eigen solve; limiting
    "blas" limits PARDISO too (0.94 M DOF factor 17.6 -> 35.1 s).
  linalg.eigen: the basis in chunks -- doubling one contiguous array peaked at 3x the basis (20.4 GB
    for 576 vectors of the 1.6 M-DOF outer shell); one GEMM per chunk in place: 1.6 M DOF, 128
    vectors, a 16-column block, 2 cores: Qᵀ Y 0.75 -> 0.25 s and X -= Q A 1.03 -> 0.52 s.  The
    local first Gram-Schmidt pass: the pass over the whole basis was a third of an outer-shell eigen
    solve.  INEXACT_TOL 1e-4: with single-precision solves the change of the Ritz values stagnates
    (1.6 M-DOF outer shell: 3.2e-6, 1.1e-6, 5.9e-7, then 3-6e-7 for ten more iterations; double
    falls from 3.2e-6 to 1.3e-8 in one), before that it contracts by 0.016-0.06 per step (inner
    shell 3.6, 5.9e-2, 1.6e-3, 6.2e-5, 3.8e-6; outer 1.2e-2, 7.5e-4, 2.7e-5, 1.2e-6): frequencies
    to ~3e-6, one step (4-8 s per paper-scale shell) before 1e-5 would stop.  EIGEN_BLOCK 16:
    0.94 M-DOF inner shell (4 modes, single) 160 vectors in 5 steps, 34.0 s with 32, 96 in 6 steps,
    26.6 s with 16; default shells, outer, medians of five runs 10.7 s with 32, 8.5 s with 16 (64
    slower than 32).  The Rayleigh quotients of the Ritz vectors agree with the recurrence's Kr to
    1.5e-10 on the default shells.
  reduction: seat loads per solve (0.94 M DOF, 256 loads): 12.6 s in blocks of 128, 14.9 s in 64;
    the float32 seat modes save 2 GB at the paper-scale outer shell's peak; the seat modes' modal
    part subtracted across the layouts cost 7.8 s at paper scale.
  fe.node_pattern: one sort of the pair keys, paper-scale inner shell, 18 M pairs: 1.95 s against
    3.7 s for a sparse-matrix pattern and a binary search per pair.
  superelement: the lazy frequencies' dense eigen solve takes ~10-30 ms at 328 DOF.
  level1: the second shell assembled in a thread while the first is reduced: paper scale, both
    assemblies 43.8 -> 29.8 s.
  gmsh_case: HXT with two threads differed by ~0.1 % of the nodes from run to run and was barely
    faster (248k nodes: 5.2 s against 5.6-6.1 s), so one thread.
  substructure: with_isolators on one BLAS thread (two OpenBLAS threads made it 50x slower on the
    loaded 2-core machine); one threadpoolctl controller (its scan cost ~4 ms per call, 5 % of a
    level-2 reduction).
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))      # tests/: the reference routes


def peak_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 ** 2


def steal_core_s() -> float | None:
    """Core-seconds the hypervisor took from this VM so far (``steal`` in /proc/stat; None off Linux).
    The machine's speed swings with it: printed so that runs can be compared."""
    try:
        with open("/proc/stat") as f:
            return int(f.readline().split()[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def level2(repeat: int = 20) -> int:
    import numpy as np
    from reduction_reference import reference_with_isolators

    from reduced_case.case_file import default_shells
    from reduced_case.seats import DEFAULT_C_RADIAL_NS_M
    from reduced_case.substructure import _blas_controller

    t = time.perf_counter()
    case = default_shells()
    print(f"default shells loaded in {time.perf_counter() - t:.1f} s (cache: reduced once per mesh)")
    counts = list(range(3, 19))
    stiff = [7.3e6, 7.3e7, 2e8, 8e8]
    first = []
    for n in counts:                      # first call per count: builds the per-count shell cache
        t = time.perf_counter()
        case.with_isolators(n)
        first.append(time.perf_counter() - t)
    rng = np.random.default_rng(0)
    cases = [(int(rng.choice(counts)), float(rng.choice(stiff))) for _ in range(repeat)]

    def timed(reference=False, **kw):
        ts = []
        for n, k in cases:
            t = time.perf_counter()
            if reference:
                with _blas_controller().limit(limits=1, user_api="blas"):     # as with_isolators
                    se = reference_with_isolators(case, n, k, DEFAULT_C_RADIAL_NS_M, **kw)
            else:
                se = case.with_isolators(n, k, **kw)
            ts.append(time.perf_counter() - t)
        return np.array(ts), se

    fast, _ = timed()
    plain, _ = timed(damper_modes=False)
    ref, _ = timed(reference=True)
    old, _ = timed(reference=True, damper_modes=False)   # = the implementation before the fast route
    print(f"with_isolators over {repeat} calls (counts 3..18, k in {stiff} N/m), one BLAS thread:")
    print(f"  fast route (default)           median {np.median(fast) * 1e3:6.1f} ms  min {fast.min() * 1e3:6.1f} ms"
          f"  (first call per count: median {np.median(first) * 1e3:.1f} ms)")
    print(f"  reference route                median {np.median(ref) * 1e3:6.1f} ms  min {ref.min() * 1e3:6.1f} ms"
          f"  -> {np.median(ref) / np.median(fast):.1f}x")
    print(f"  fast, no dashpot modes         median {np.median(plain) * 1e3:6.1f} ms  min {plain.min() * 1e3:6.1f} ms")
    print(f"  old (reference, no dashpots)   median {np.median(old) * 1e3:6.1f} ms  min {old.min() * 1e3:6.1f} ms"
          f"  -> {np.median(old) / np.median(plain):.1f}x")
    for n in (3, 18):
        a, b = case.with_isolators(n), case.with_isolators(n, damper_modes=False)
        print(f"  {n:2d} isolators: {a.n_dof} DOF ({b.n_dof} without the dashpot modes)")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--level2", action="store_true", help="time with_isolators on the cached default case")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--paper", action="store_true")
    ap.add_argument("--direct", action="store_true", help="single-level CB of the whole case (with --paper)")
    ap.add_argument("--mesh", type=Path, default=None, help="reuse a .msh written by an earlier run (skips meshing)")
    ap.add_argument("--mesh-size", type=float, default=None)
    ap.add_argument("--cutoff", type=float, default=None, help="Hz")
    ap.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "bench_reduce")
    ap.add_argument("--counts", default=None, help="isolator counts with candidate seats, e.g. 3,6,9,12,15,18 (default 3..18)")
    a = ap.parse_args(argv)
    if a.level2:
        return level2(a.repeat)

    from reduced_case.case_file import DEFAULT_MESH_SIZE, default_geometry
    from reduced_case.gmsh_case import build_mesh
    from reduced_case.mesh_io import read_mesh
    from reduction_reference import direct_superelement

    from reduced_case.level1 import DEFAULT_CUTOFF_HZ
    from reduced_case.seats import Isolators, Layout
    from reduced_case.substructure import TwinLayerCase

    g = default_geometry()
    layout = Layout.from_geometry(g)
    if a.counts:
        layout = layout.with_counts([int(c) for c in a.counts.split(",")])
    print(f"candidate seats: {len(layout.seats())} for isolator counts {list(layout.counts)}", flush=True)
    h = a.mesh_size or (0.015 if a.paper else DEFAULT_MESH_SIZE)
    fc = a.cutoff or (800.0 if a.paper else DEFAULT_CUTOFF_HZ)
    a.out.mkdir(parents=True, exist_ok=True)
    T = {}
    t0 = time.perf_counter()
    steal0 = steal_core_s()
    with tempfile.TemporaryDirectory() as td:
        t = time.perf_counter()
        msh = a.mesh or build_mesh(g, h, Path(td) / "case.msh")
        T["mesh"] = time.perf_counter() - t
        t = time.perf_counter()
        mesh = read_mesh(msh)
        T["read"] = time.perf_counter() - t
    n_el = sum(len(v) for v in mesh.volumes.values())
    print(f"mesh h = {h * 1000:.1f} mm: {mesh.n_nodes} nodes, {n_el} Tet10 elements, {3 * mesh.n_nodes} DOF "
          f"(mesh {T['mesh']:.1f} s, read {T['read']:.1f} s, peak {peak_gb():.2f} GB)", flush=True)
    if a.paper and mesh.n_nodes < 800_000:
        print(f"warning: {mesh.n_nodes} nodes < 800k; use a smaller --mesh-size", flush=True)
    if a.paper:
        print(f"cutoff {fc:.0f} Hz (level-1 shells {1.25 * fc:.0f} Hz): the paper-scale run keeps about the 30 modes of the "
              f"paper-scale prototype; the default {DEFAULT_CUTOFF_HZ:.0f} Hz would need ~250 modes per shell", flush=True)
    if not (a.paper and a.direct):
        t = time.perf_counter()
        case = TwinLayerCase.from_mesh(mesh, layout, cutoff_Hz=fc,
                                       progress=lambda ph, info: print(f"  {ph} {info} t={time.perf_counter() - t0:.1f}s "
                                                                       f"peak={peak_gb():.2f} GB", flush=True))
        T["level1"] = time.perf_counter() - t
        t = time.perf_counter()
        se = case.with_isolators(18)
        T["level2"] = time.perf_counter() - t
        for k, v in case.provenance["timings"].items():
            print(f"  {k:28s} {v:7.2f} s")
        print(f"level-1 modes {case.provenance['level1_modes']}")
    else:
        t = time.perf_counter()
        se, _ = direct_superelement(mesh, layout, Isolators.make(18), cutoff_Hz=fc)
        T["direct_cb"] = time.perf_counter() - t
        for k, v in se.provenance["timings"].items():
            print(f"  {k:28s} {v:7.2f} s")
    t = time.perf_counter()
    p = se.save(a.out / f"case-{'paper' if a.paper else 'default'}.npz")
    T["write"] = time.perf_counter() - t
    T["total"] = time.perf_counter() - t0
    print(f"superelement: {se.n_dof} DOF ({len(se.master_names)} masters x 6 + {se.n_dof - 42} modal), cutoff {fc:.0f} Hz")
    print("first frequencies (Hz):", " ".join(f"{f:.1f}" for f in se.frequencies_Hz[:12]))
    for k, v in T.items():
        print(f"{k:10s} {v:8.2f} s")
    print(f"peak memory {peak_gb():.2f} GB; wrote {p}")
    if steal0 is not None:
        st = steal_core_s() - steal0
        print(f"CPU steal during the run: {st:.1f} core-s ({100 * st / (T['total'] * (os.cpu_count() or 1)):.1f} % of "
              f"{os.cpu_count()} cores x {T['total']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
