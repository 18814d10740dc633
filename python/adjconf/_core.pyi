"""Type stubs of the compiled extension (the classes re-exported by ``adjconf``).

Every method taking a state accepts one state ``(n,)`` or a batch ``(N, n)``
and returns arrays with the batch axis first when given a batch.
"""

from os import PathLike
from typing import Any, Callable, Literal, Optional, Sequence, Union, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["__version__", "Robot", "_minimize", "Plan", "Scenario", "_cm_plan"]

__version__: str

_Array = NDArray[np.float64]
_Link = Union[int, str]

@final
class Robot:
    """A robot model: a serial chain with inertias, limits, named points and capsules."""

    @staticmethod
    def preset(
        name: str,
        *,
        lengths: Optional[Sequence[float]] = None,
        masses: Optional[Sequence[float]] = None,
        com: Optional[Sequence[float]] = None,
        inertias: Optional[Sequence[float]] = None,
        link_radius: float = 0.0,
    ) -> Robot: ...
    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        base: Optional[str] = None,
        tip: Optional[str] = None,
        locked: Optional[dict[str, float]] = None,
        package_dirs: Optional[list[Union[str, PathLike[str]]]] = None,
        srdf: Optional[Union[str, PathLike[str]]] = None,
        self_collision: bool = True,
        collision: str = "hulls",
        ignore_missing_meshes: bool = False,
    ) -> Robot: ...
    @staticmethod
    def from_urdf_string(
        text: str,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        locked: Optional[dict[str, float]] = None,
        package_dirs: Optional[list[Union[str, PathLike[str]]]] = None,
        srdf: Optional[Union[str, PathLike[str]]] = None,
        self_collision: bool = True,
        collision: str = "hulls",
        ignore_missing_meshes: bool = False,
    ) -> Robot: ...
    @staticmethod
    def from_dh(rows: list[dict[str, Any]], convention: str = "standard", name: str = "dh") -> Robot: ...
    @property
    def name(self) -> str: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def dof(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def joint_limits(self) -> _Array: ...
    @property
    def torque_limits(self) -> _Array: ...
    @property
    def gravity_vector(self) -> list[float]: ...
    @property
    def points(self) -> dict[str, tuple[int, list[float]]]: ...
    @property
    def tracked_point(self) -> Optional[str]: ...
    @property
    def significant_points(self) -> list[str]: ...
    @property
    def capsules(self) -> list[dict[str, Any]]: ...
    def frames(self, q: ArrayLike) -> _Array: ...
    def point(self, link: _Link, at: ArrayLike, q: ArrayLike) -> _Array: ...
    def point_jacobian(self, link: _Link, at: ArrayLike, q: ArrayLike) -> _Array: ...
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> _Array: ...
    def rnea_derivatives(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> tuple[_Array, _Array]: ...
    def gravity(self, q: ArrayLike) -> _Array: ...
    def mass_matrix(self, q: ArrayLike) -> _Array: ...
    def com(self, q: ArrayLike) -> _Array: ...
    def com_jacobian(self, q: ArrayLike) -> _Array: ...
    def time_optimal_line(
        self,
        q_start: ArrayLike,
        q_end: ArrayLike,
        *,
        grid_points: int = 100,
        check_per_interval: int = 10,
        dt: float = 0.001,
        discretisation: str = "interpolation",
    ) -> dict[str, Any]: ...

@final
class Scenario:
    """A scenario: robot, obstacles and task, as read from a TOML file."""

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> Scenario: ...
    @staticmethod
    def from_toml(text: str, base_dir: Optional[Union[str, PathLike[str]]] = None) -> Scenario: ...
    @staticmethod
    def builtin() -> dict[str, str]: ...
    @property
    def name(self) -> str: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    @property
    def parts(self) -> list[str]: ...
    @property
    def self_pairs(self) -> list[tuple[int, int]]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def cm_task(self) -> Optional[dict[str, Any]]: ...
    @property
    def planar2r(self) -> Optional[dict[str, Any]]: ...
    def clearances(self, q: ArrayLike) -> dict[str, NDArray[Any]]: ...
    def clearance_gradient(self, q: ArrayLike) -> _Array: ...
    def in_collision(self, q: ArrayLike) -> Union[bool, NDArray[np.bool_]]: ...
    def motion_clearance(
        self,
        q0: ArrayLike,
        q1: ArrayLike,
        profile: Literal["cubic", "straight"] = "cubic",
        tolerance: float = 1e-4,
    ) -> dict[str, Any]: ...
    def adjacent(self, q_from: ArrayLike, target: ArrayLike, **options: Any) -> dict[str, Any]: ...
    def plan(self, **options: Any) -> Plan: ...

@final
class Plan:
    """The result of ``Scenario.plan``: configured nodes, graph, path and trajectories."""

    @property
    def name(self) -> str: ...
    @property
    def report(self) -> dict[str, Any]: ...
    @property
    def attempts(self) -> list[dict[str, Any]]: ...
    @property
    def nodes(self) -> NDArray[np.int64]: ...
    @property
    def node_numbers(self) -> NDArray[np.uint64]: ...
    @property
    def node_points(self) -> _Array: ...
    @property
    def grid_points(self) -> _Array: ...
    @property
    def configurations(self) -> _Array: ...
    @property
    def edges(self) -> list[tuple[int, int, float, str]]: ...
    @property
    def path(self) -> list[int]: ...
    @property
    def path_configurations(self) -> _Array: ...
    @property
    def path_edge_times(self) -> _Array: ...
    @property
    def smoothing(self) -> dict[str, Any]: ...
    @property
    def smoothed_knot_times(self) -> _Array: ...
    @property
    def fastest(self) -> dict[str, Any]: ...
    def trajectory(
        self, dt: float = 0.005, kind: str | None = None, smoothed: bool | None = None
    ) -> dict[str, _Array]: ...
    def plot(self, **kwargs: Any) -> Any: ...


# The private entry points behind ``adjconf.optimize.minimize`` and
# ``adjconf.cmspace.plan``.
def _minimize(
    fun: Callable[..., Any],
    jac: Callable[..., Any],
    x0: ArrayLike,
    lo: ArrayLike,
    hi: ArrayLike,
    m_eq: int,
    eq_fun: Optional[Callable[..., Any]],
    eq_jac: Optional[Callable[..., Any]],
    m_ineq: int,
    ineq_fun: Optional[Callable[..., Any]],
    ineq_jac: Optional[Callable[..., Any]],
    hess: Optional[Callable[..., Any]],
    hess_lagrangian: bool,
    max_iterations: int,
    tol: float,
    feasibility_tol: float,
    time_limit: float,
    record_history: bool,
    callback: Optional[Callable[[int, Any, float], Any]] = None,
    min_iterations: int = 0,
    relative_termination: bool = False,
    inertia_correcting: bool = False,
    escape_saddles: bool = False,
) -> dict[str, Any]: ...
def _cm_plan(
    lengths: Sequence[float],
    masses: Sequence[float],
    com: Sequence[float],
    obstacles: list[dict[str, Any]],
    start: Sequence[float],
    goal_point: Sequence[float],
    goal_parity: str,
    duration: float,
    inertias: Optional[Sequence[float]] = None,
    link_radius: float = 0.0,
    options: Optional[dict[str, Any]] = None,
) -> dict[str, Any]: ...
