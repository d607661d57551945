"""Level 1 of the two-level substructuring: each shell of the twin-layer case reduced on its own.

The inner shell (masters = 7 bores, RBE2) and the outer shell (bolt holes fixed) are
Craig-Bampton reduced separately (once per mesh), each with residual attachment modes on every
*candidate* isolator seat of the :class:`~reduced_case.seats.Layout`.  A finished shell can be
checkpointed so that an interrupted paper-scale run resumes after it.
"""
from __future__ import annotations

import json
import os
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from gearbox_base.atomic import atomic_output
from gearbox_base.units import ConfigError

from . import fe
from .interfaces import seat_functionals
from .reduction import Master, Matrices, ReducedBody, craig_bampton

F_ENCASED_MESH = 538.3      # Hz, encased-stage mesh frequency f2
F_DIFF_MESH = 1944.4        # Hz, differential-stage mesh frequency f1
DEFAULT_CUTOFF_HZ = 1.5 * F_DIFF_MESH   # superelement modes kept up to 2917 Hz
LEVEL1_FACTOR = 1.25        # level-1 shells keep modes up to 1.25x the superelement cutoff
SHELLS = ("inner", "outer")


def _write_checkpoint(path, key: str, rb: ReducedBody):
    with atomic_output(path, ".tmp.npz") as tmp:
        np.savez(tmp, **rb.arrays(""), checkpoint_key=np.array(key), timings=np.array(json.dumps(rb.timings)))


def _read_checkpoint(path, key: str):
    """The finished shell (with its timings) of a checkpoint with the same content hash, else None."""
    if not os.path.exists(path):
        return None
    try:
        with np.load(path, allow_pickle=False) as d:
            if str(d["checkpoint_key"]) != key:
                return None
            rb = ReducedBody.from_arrays(d, "")
            rb.timings = json.loads(str(d["timings"]))
            return rb
    except Exception:
        return None      # unreadable (e.g. from an older version): reduce again


def _assemble_timed(sub, bname: str, material) -> tuple[Matrices, float]:
    """K, M of one shell's sub-mesh (a :class:`Matrices`, which craig_bampton empties) and the seconds taken."""
    t = time.perf_counter()
    return Matrices(fe.assemble(sub.nodes, sub.volumes[bname], material)), time.perf_counter() - t


def check_groups(mesh, layout) -> None:
    """The volume and surface groups the two shells need, or a ConfigError naming the missing one."""
    need = {"inner": [f"bore_{n}" for n in layout.master_names] + ["seat_inner"], "outer": ["bolt_holes", "seat_outer"]}
    for bname, groups in need.items():
        if bname not in mesh.volumes:
            raise ConfigError(f"mesh: missing volume group {bname!r}; the mesh has {sorted(mesh.volumes)}")
        for gname in groups:
            if gname not in mesh.surfaces and gname not in mesh.node_sets:
                raise ConfigError(f"mesh: missing group {gname!r} (on volume {bname!r})")


def reduce_shell(bname, sub, KM, t_assemble, layout, cutoff_Hz, level1_factor, keep_basis, progress):
    """Level-1 reduction of one shell from its assembled ``KM`` (a :class:`Matrices`)."""
    n_dof = KM[0].shape[0]
    seat_group, radius = ("seat_inner", layout.seat_radius_inner) if bname == "inner" else ("seat_outer", layout.seat_radius_outer)
    if seat_group not in sub.surfaces:
        raise ConfigError(f"mesh: missing group {seat_group!r} on volume {bname!r}")
    W = seat_functionals(sub.nodes, sub.surfaces[seat_group], layout.seats(), radius, layout.patch_radius, n_dof)
    if bname == "inner":
        masters = [Master(n, layout.master_xyz[i], sub.group_nodes(f"bore_{n}")) for i, n in enumerate(layout.master_names)]
        fixed = np.zeros(0, np.int64)
    else:
        masters = []
        if "bolt_holes" not in sub.surfaces and "bolt_holes" not in sub.node_sets:
            raise ConfigError("mesh: missing group 'bolt_holes' on volume 'outer' (the fixed feet)")
        fixed = sub.group_nodes("bolt_holes")
        fixed_dofs = (3 * np.asarray(fixed, np.int64)[:, None] + np.arange(3)).ravel()
        if W[:, fixed_dofs].nnz:
            raise ConfigError("mesh: the 'seat_outer' isolator patches touch the fixed 'bolt_holes' nodes "
                              "(their force would bypass the foundation-force recovery)")
    # the modes between the superelement cutoff and the level-1 one are margin (basis vectors
    # for the coupled case): converged up to the superelement cutoff only
    rb = craig_bampton(KM, None, sub.nodes, masters, fixed, level1_factor * cutoff_Hz, W=W, attachment=True,
                       name=f"{bname} shell", keep_basis=keep_basis, f_converge=cutoff_Hz,
                       progress=(lambda ph, info, b=bname: progress(ph, dict(info, body=b))) if progress else None)
    rb.timings = {"assemble": t_assemble, **rb.timings}
    return rb


def _resume(checkpoint, content_hash: str, progress) -> dict:
    """The shells finished by an earlier call with the same hash, read from their checkpoints."""
    bodies = {}
    for bname in SHELLS:
        rb = _read_checkpoint(f"{checkpoint}.{bname}.npz", content_hash)
        if rb is not None:
            bodies[bname] = rb
            if progress:
                progress("resumed", dict(body=bname))
    return bodies


def _reduce_remaining(mesh, todo, layout, cutoff_Hz, level1_factor, material, keep_basis, progress, on_done):
    """Assemble and reduce the shells ``todo``; ``on_done(name, shell)`` after each.  The second shell
    is assembled in a thread while the first is reduced (the assembly is mostly single-threaded numpy)."""
    subs = {b: mesh.body(b)[0] for b in todo}
    pool = ThreadPoolExecutor(1, thread_name_prefix="assemble")
    try:
        ahead = {b: pool.submit(_assemble_timed, subs[b], b, material) for b in todo[1:]}
        for bname in todo:
            if progress:
                progress("assemble", dict(body=bname, n_nodes=subs[bname].n_nodes))
            KM, t_assemble = ahead.pop(bname).result() if bname in ahead else _assemble_timed(subs[bname], bname, material)
            on_done(bname, reduce_shell(bname, subs.pop(bname), KM, t_assemble, layout, cutoff_Hz, level1_factor,
                                        keep_basis, progress))
    finally:                      # an error or Ctrl-C does not wait for the other shell's assembly
        pool.shutdown(wait=False, cancel_futures=True)


def reduce_shells(mesh, layout, cutoff_Hz: float = DEFAULT_CUTOFF_HZ, level1_factor: float = LEVEL1_FACTOR,
                  material=fe.STEEL, progress=None, provenance=None, content_hash: str = "", keep_basis: bool = False,
                  checkpoint=None) -> tuple[dict, dict]:
    """Both shells reduced: ``({"inner": ReducedBody, "outer": ReducedBody}, provenance)``.

    ``cutoff_Hz`` [Hz]: the superelement cutoff (the shells keep modes to ``level1_factor`` times it).
    ``checkpoint`` (a path prefix, with a non-empty ``content_hash``): each reduced shell is written
    to ``<checkpoint>.<shell>.npz`` as soon as it is done and read back by a later call with the
    same hash instead of being reduced again (the caller removes the files once the whole case is
    saved).  Not with ``keep_basis`` (bases are not saved)."""
    if not (cutoff_Hz > 0):
        raise ConfigError(f"cutoff_Hz: must be > 0 Hz, got {cutoff_Hz!r}")
    t0 = time.perf_counter()
    check_groups(mesh, layout)
    use_ckpt = checkpoint is not None and bool(content_hash) and not keep_basis
    bodies = _resume(checkpoint, content_hash, progress) if use_ckpt else {}
    resumed = list(bodies)

    def done(bname, rb):
        bodies[bname] = rb
        if use_ckpt:
            _write_checkpoint(f"{checkpoint}.{bname}.npz", content_hash, rb)
    _reduce_remaining(mesh, [b for b in SHELLS if b not in bodies], layout, cutoff_Hz, level1_factor, material,
                      keep_basis, progress, done)
    tm = {}
    for bname, rb in bodies.items():      # a resumed shell reports its original timings
        tm.update({f"{bname}.{k}": v for k, v in rb.timings.items()})
    prov = dict(provenance or {})
    prov.update(dict(cutoff_Hz=cutoff_Hz, level1_cutoff_Hz=level1_factor * cutoff_Hz,
                     material=vars(material) if hasattr(material, "__dict__") else dict(E=material.E, nu=material.nu, rho=material.rho),
                     n_nodes=int(mesh.n_nodes), order=mesh.order, timings=tm,
                     level1_modes=dict(inner=bodies["inner"].n_modes, outer=bodies["outer"].n_modes),
                     total_s=time.perf_counter() - t0))
    if resumed:
        prov["resumed_shells"] = resumed       # read from their checkpoints (timings: the original run)
    return bodies, prov
