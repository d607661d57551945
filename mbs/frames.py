"""Re-export of :mod:`gearbox_base.frames` (the one rotation helper of both packages)."""
from gearbox_base.frames import *  # noqa: F401,F403
from gearbox_base.frames import __all__  # noqa: F401
