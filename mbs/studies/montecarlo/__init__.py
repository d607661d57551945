"""Monte-Carlo load sharing and bearing loads over manufacturing tolerances (``gearbox montecarlo``).

The steady state is linear in the error amplitudes, so the responses to one unit error per error
degree of freedom are computed once and every sample is their superposition; only the nonlinear
step (the maxima over mesh periods and over the window) is done per sample, vectorised.

* :mod:`.study`      the study file (distributions with units or ISO 1328 tolerance multiples);
* :mod:`.variables`  error variables, the unit configs and the per-sample coefficients;
* :mod:`.responses`  one steady state per unit (executor jobs), histories by :mod:`mbs.post.results`;
* :mod:`.tables`     the histories laid out for the per-sample step; :mod:`.evaluate` that step;
* :mod:`.runner`     the whole run; :mod:`.stats` quantiles with intervals; :mod:`.report` the files.
"""
from .runner import MonteCarloResult, run_montecarlo
from .study import MonteCarloStudy, load_study, loads_study

__all__ = ["MonteCarloResult", "run_montecarlo", "MonteCarloStudy", "load_study", "loads_study"]
