"""Re-export of :mod:`gearbox_base.progress` (moved there so that reduced_case can use it without mbs)."""
from gearbox_base.progress import *  # noqa: F401,F403
from gearbox_base.progress import __all__  # noqa: F401
