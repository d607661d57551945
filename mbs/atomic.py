"""Re-export of :mod:`gearbox_base.atomic` (moved there so that reduced_case can use it without mbs)."""
from gearbox_base.atomic import *  # noqa: F401,F403
from gearbox_base.atomic import __all__  # noqa: F401
