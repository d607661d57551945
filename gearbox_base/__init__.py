"""What both :mod:`reduced_case` (the FE case, the lower layer) and :mod:`mbs` (the gear train) use:
unit parsing and the one-line :class:`~gearbox_base.units.ConfigError`, atomic file output, progress
reporting and user text files.  It imports neither of them."""
