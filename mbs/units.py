"""Re-export of :mod:`gearbox_base.units` (moved there so that reduced_case can use it without mbs)."""
from gearbox_base.units import *  # noqa: F401,F403
from gearbox_base.units import __all__  # noqa: F401
