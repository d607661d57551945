"""Parametric sweeps of the gearbox model.

The pieces are separate and small (OpenMDAO style: describe → generate → run → record):

* :mod:`.spec`       the sweep description (TOML), validated with one-line :class:`~gearbox_base.units.ConfigError`;
* :mod:`.cases`      case generation: every case a fully resolved, validated config dict and its hash;
* :mod:`.executors`  where cases run: :class:`SerialExecutor`, :class:`DaskExecutor` (LocalCluster or
                     an existing scheduler);
* :mod:`.worker`     what a worker does with one case (build its own model from the config dict);
* :mod:`.store`      the resumable results store (one atomic JSON file per case) and the combined view;
* :mod:`.runner`     run the missing cases of a sweep through an executor into a store;
* :mod:`.figures`    plots in the style of the paper's Figs 9–14.

>>> from mbs import sweep
>>> spec = sweep.load_spec("sweeps/paper_isolator_count.toml")
>>> cases = sweep.generate_cases(spec)
>>> sweep.run_sweep(spec, "out/count", executor=sweep.SerialExecutor())
"""
from .cases import Case, generate_cases
from .executors import DaskExecutor, Executor, SerialExecutor, make_executor
from .runner import SweepReport, run_sweep
from .spec import SweepSpec, load_spec, loads_spec, spec_from_dict
from .store import ResultStore

__all__ = ["Case", "generate_cases", "DaskExecutor", "Executor", "SerialExecutor", "make_executor",
           "SweepReport", "run_sweep", "SweepSpec", "load_spec", "loads_spec", "spec_from_dict", "ResultStore"]
