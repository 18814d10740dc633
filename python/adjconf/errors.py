"""Exceptions raised by adjconf.

Every error carries a message that names the argument, field or key at
fault. Errors caused by a bad value are also ``ValueError`` so that generic
code keeps working; wrong types raise ``TypeError``, except in the inputs
parsed by the scenario schema (``Robot.from_dh`` rows, ``Scenario.plan`` and
``adjacent`` options): there an unknown key or a wrong type is a
``ParseError``, exactly as the same key in a scenario file.
"""


class AdjconfError(Exception):
    """Base class of every adjconf error."""


class InvalidInputError(AdjconfError, ValueError):
    """An argument, field or key has a bad value."""


class SizeMismatchError(InvalidInputError):
    """An array has the wrong shape or length."""


class NonFiniteError(InvalidInputError):
    """A number that must be finite is NaN or infinite."""


class UnknownNameError(InvalidInputError, KeyError):
    """A link, point, joint, preset or key name is not known."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ModelError(InvalidInputError):
    """A robot description (URDF, DH table) cannot be turned into a model."""


class ParseError(InvalidInputError):
    """A file (scenario, URDF) cannot be read or parsed."""


class InfeasibleError(AdjconfError):
    """The problem has no solution (unreachable target, pose that cannot be held, ...)."""


class SolverError(AdjconfError):
    """A numerical solver failed."""


class CancelledError(AdjconfError):
    """A long call was cancelled through the Rust API's cancellation token
    (Ctrl-C raises ``KeyboardInterrupt`` itself)."""


class InternalError(AdjconfError):
    """A defect inside adjconf (a Rust panic caught at the Python boundary);
    the message says where. Please report it with the call that caused it."""


__all__ = [
    "AdjconfError",
    "InvalidInputError",
    "SizeMismatchError",
    "NonFiniteError",
    "UnknownNameError",
    "ModelError",
    "ParseError",
    "InfeasibleError",
    "SolverError",
    "CancelledError",
    "InternalError",
]
