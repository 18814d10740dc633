"""adjconf: fast, collision-free, dynamically feasible motions for robot manipulators.

The main entry points:

* :class:`Robot` — a robot model (presets ``puma560``, ``ur5``, ``panda`` and
  ``planar2r``, URDF, DH tables) with kinematics and dynamics over numpy arrays.
* :class:`Scenario` — a scenario file (robot, obstacles, task) and its
  collision queries: ``clearances``, ``clearance_gradient``, ``in_collision``,
  ``motion_clearance``.
* :mod:`adjconf.optimize` — ``minimize``, an SQP solver with scipy's interface.
* :mod:`adjconf.errors` — the exceptions every entry point raises.
* :func:`sweep` — plans every variation of a sweep file (docs/SWEEP.md) on
  a local process pool or on Ray, into one results table.
"""

from adjconf import errors, optimize
from adjconf._core import Robot, __version__
from adjconf._core import Scenario
from adjconf.sweep_run import sweep

__all__ = ["Robot", "Scenario", "errors", "optimize", "sweep", "__version__"]
