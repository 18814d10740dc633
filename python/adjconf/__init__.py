"""adjconf: fast, collision-free, dynamically feasible motions for robot manipulators.

The main entry points:

* :class:`Robot` — a robot model (presets ``puma560`` and ``planar2r``, URDF,
  DH tables) with kinematics and dynamics over numpy arrays.
* :mod:`adjconf.errors` — the exceptions every entry point raises.
"""

from adjconf import errors
from adjconf._core import Robot, __version__

__all__ = ["Robot", "errors", "__version__"]
