"""adjconf: fast, collision-free, dynamically feasible motions for robot manipulators."""

from adjconf import optimize
from adjconf._core import __version__

__all__ = ["__version__", "optimize"]
