"""adjconf: fast, collision-free, dynamically feasible motions for robot manipulators.

The main entry points:

* :class:`Robot` — a robot model (presets ``puma560``, ``ur5``, ``panda`` and
  ``planar2r``, URDF, DH tables) with kinematics and dynamics over numpy arrays.
* :mod:`adjconf.optimize` — ``minimize``, an SQP solver with scipy's interface.
* :mod:`adjconf.errors` — the exceptions every entry point raises.
"""

from adjconf import errors, optimize
from adjconf._core import Robot, __version__

__all__ = ["Robot", "errors", "optimize", "__version__"]
