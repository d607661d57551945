"""Isolator design optimisation (``gearbox optimize``): count, stiffness, damping and seat layout of the
vibration isolators against the foundation force, the bearing forces and the isolator mass, with load
sharing, bearing-load and resonance constraints.

* :mod:`.study`      the study file, validated;
* :mod:`.evaluate`   one design on a worker (steady state + modes) and its scoring;
* :mod:`.optimizer`  pymoo's mixed-variable GA over the sweep store and executor (resumable);
* :mod:`.runner`     the whole study; :mod:`.pareto` the Pareto set; :mod:`.report`, :mod:`.summary`,
  :mod:`.figures` the files.
"""
