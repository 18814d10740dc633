"""Type stubs of the compiled extension (the classes re-exported by ``adjconf``).

Every method taking a state accepts one state ``(n,)`` or a batch ``(N, n)``
and returns arrays with the batch axis first when given a batch.
"""

from os import PathLike
from typing import Any, Callable, Literal, Optional, Sequence, Union, final, type_check_only

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import NotRequired, TypedDict

__all__ = ["__version__", "Robot", "_minimize", "Plan", "Scenario", "_cm_plan"]

__version__: str

_Array = NDArray[np.float64]
_Link = Union[int, str]

# ---------------------------------------------------------------------------
# The dicts the methods return, key by key (tests/python/test_stub_results.py
# checks the keys and value types of real results against these). They exist
# for type checkers only (`@type_check_only`): import them under
# `if TYPE_CHECKING:`. Keys that are Python keywords (`from`) or hold a '-'
# need the functional form, kept to private bases and private names.

@type_check_only
class PlanReport(TypedDict):
    """``Plan.report``: the seed's Table 2 and what it lacked. Times that are
    infinite or undefined (no path; no converged attempt) are ``None``."""

    attempts: int
    converged: int
    convergence_percent: float
    mean_motion_time: Optional[float]
    mean_solve_seconds: Optional[float]
    nodes_configured: int
    nodes: int
    goal_reached: bool
    connections: int
    connections_tried: int
    planning_seconds: float
    time_limit_reached: bool
    solves_per_second: float
    path_time: Optional[float]
    smoothed_path_time: Optional[float]
    smoothing_used: bool
    smoothing_status: str
    smoothing_seconds: float
    fastest_time: Optional[float]
    fastest_used: bool
    fastest_status: str
    fastest_seconds: float
    path_edges: int
    levels: int
    failures: list[list[Union[str, int]]]  # [kind, count], most frequent first
    warnings: list[str]

@type_check_only
class StepResult(TypedDict):
    """``Scenario.adjacent``: one adjacent-configuration solve."""

    q: _Array
    t: float
    objective: float
    status: str
    converged: bool
    failure: Optional[str]
    iterations: int
    seconds: float
    torque_ratio: float
    clearance: float

_FromNode = TypedDict("_FromNode", {"from": int})

@type_check_only
class Attempt(StepResult, _FromNode):
    """``Plan.attempts``: a step result and the lattice edge (``from``, ``to``) it was tried on."""

    to: int
    level: int

@type_check_only
class Smoothing(TypedDict):
    """``Plan.smoothing``: the C² spline stage (NaN where not computed)."""

    used: bool
    status: str
    candidate_time: float
    torque_ratio: float
    clearance: float
    seconds: float

@type_check_only
class Fastest(TypedDict):
    """``Plan.fastest``: the fastest-trajectory stage (NaN where not computed)."""

    used: bool
    status: str
    candidate_time: float
    shortcut: list[int]
    iterations: int
    torque_ratio: float
    clearance: float
    seconds: float

@type_check_only
class Trajectory(TypedDict):
    """``Plan.trajectory``: samples ``t`` (N,) and ``q``, ``qd``, ``qdd``, ``tau`` (N, n)."""

    t: _Array
    q: _Array
    qd: _Array
    qdd: _Array
    tau: _Array

@type_check_only
class LineTiming(TypedDict):
    """``Robot.time_optimal_line``: the time-optimal timing of a straight joint line."""

    duration: float
    torque_ratio: float
    limit_scale: float
    s: _Array
    sd: _Array
    sdd: _Array
    t_grid: _Array
    t: _Array
    q: _Array
    qd: _Array
    qdd: _Array
    tau: _Array

_FromPoint = TypedDict("_FromPoint", {"from": list[float]})

@type_check_only
class Capsule(_FromPoint):
    """``Robot.capsules``: a collision capsule from ``from`` to ``to`` in link ``link``'s frame."""

    name: str
    link: int
    to: list[float]
    radius: float

@type_check_only
class Clearances(TypedDict):
    """``Scenario.clearances``: per pair (P,), or (N, P) for a batch; witnesses and normals (…, 3)."""

    distance: _Array
    capsule: NDArray[np.int64]
    obstacle: NDArray[np.int64]
    witness_robot: _Array
    witness_obstacle: _Array
    normal: _Array

@type_check_only
class MotionClearance(TypedDict):
    """``Scenario.motion_clearance``: the smallest clearance along a motion, where and of which pair."""

    distance: float
    s: float
    capsule: Optional[int]
    obstacle: Optional[int]
    poses: int

# ``Scenario.obstacles``: one dict per obstacle, by its ``kind``.
@type_check_only
class SphereObstacle(TypedDict):
    kind: Literal["sphere"]
    center: _Array
    radius: float

_FromArray = TypedDict("_FromArray", {"from": _Array})

@type_check_only
class SegmentObstacle(_FromArray):
    kind: Literal["cylinder", "capsule"]
    to: _Array
    radius: float

@type_check_only
class PlateObstacle(TypedDict):
    kind: Literal["plate"]
    vertices: _Array  # (3, 3)
    half_thickness: float

@type_check_only
class BoxObstacle(TypedDict):
    kind: Literal["box"]
    center: _Array
    half_extents: _Array
    rotation: _Array  # roll, pitch, yaw (rad)

@type_check_only
class PolygonObstacle(TypedDict):
    kind: Literal["polygon"]
    vertices: _Array  # (V, 2), counter-clockwise

# (Private: a stub-only alias would be a name missing at runtime to stubtest.)
_Obstacle = Union[SphereObstacle, SegmentObstacle, PlateObstacle, BoxObstacle, PolygonObstacle]

@type_check_only
class CmTask(TypedDict):
    """``Scenario.cm_task``: the ``[cm_task]`` section."""

    start: list[float]
    goal_point: list[float]
    goal_parity: Literal["elbow-up", "elbow-down", "any"]
    duration: float

@type_check_only
class Planar2r(TypedDict):
    """``Scenario.planar2r``: the planar 2R robot's parameters (``tau_max`` when the file gives it)."""

    lengths: list[float]
    masses: list[float]
    com: list[float]
    inertias: list[float]
    link_radius: float
    tau_max: NotRequired[list[float]]

@type_check_only
class _CmStrategy(TypedDict):
    name: str
    feasible: bool
    reason: Optional[str]
    peak_force: float
    peak_acceleration: float
    segment_times: list[float]
    switch: Optional[dict[str, Any]]  # boundary, time, point, tangent_speed (qd_before, qd_after)
    via_points: list[dict[str, Any]]  # time, position, velocity
    min_clearance: float
    free_variables: list[float]
    search: Optional[dict[str, Any]]  # the boundary strategies' grid search
    t: _Array
    cm: _Array
    cm_velocity: _Array
    cm_acceleration: _Array
    q: _Array
    qd: _Array
    qdd: _Array
    tau: _Array
    elbow_up: NDArray[np.bool_]
    clearance: _Array

# ``_cm_plan``: what ``adjconf.cmspace.plan`` builds its ``CmResult`` from;
# the nested tables stay dicts, as ``CmResult``'s and ``CmStrategy``'s
# fields declare them (a TypedDict is not a ``dict[str, Any]`` to mypy).
# ``_minimize``'s result stays a dict: ``adjconf.optimize`` replaces it with
# a dict of its own when a callback stops the solve.
@type_check_only
class _CmPlan(TypedDict):

    space: dict[str, Any]  # L1, L2, total_mass, inner_radius, outer_radius, lengths
    maps: dict[str, _Array]  # x, y and a clearance map per parity
    start: list[float]
    start_cm: list[float]
    start_parity: str
    goal: dict[str, dict[str, Any]]  # per parity: q, cm, clearance
    goal_parity: str
    single_map: bool
    duration: float
    strategies: list[_CmStrategy]
    best: Optional[int]  # index into strategies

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
    def capsules(self) -> list[Capsule]: ...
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
    ) -> LineTiming: ...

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
    def obstacles(self) -> list[_Obstacle]: ...
    @property
    def parts(self) -> list[str]: ...
    @property
    def self_pairs(self) -> list[tuple[int, int]]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def cm_task(self) -> Optional[CmTask]: ...
    @property
    def planar2r(self) -> Optional[Planar2r]: ...
    def clearances(self, q: ArrayLike) -> Clearances: ...
    def clearance_gradient(self, q: ArrayLike) -> _Array: ...
    def in_collision(self, q: ArrayLike) -> Union[bool, NDArray[np.bool_]]: ...
    def motion_clearance(
        self,
        q0: ArrayLike,
        q1: ArrayLike,
        profile: Literal["cubic", "straight"] = "cubic",
        tolerance: float = 1e-4,
    ) -> MotionClearance: ...
    def adjacent(self, q_from: ArrayLike, target: ArrayLike, **options: Any) -> StepResult: ...
    def plan(self, **options: Any) -> Plan: ...

@final
class Plan:
    """The result of ``Scenario.plan``: configured nodes, graph, path and trajectories."""

    @property
    def name(self) -> str: ...
    @property
    def report(self) -> PlanReport: ...
    @property
    def attempts(self) -> list[Attempt]: ...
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
    def smoothing(self) -> Smoothing: ...
    @property
    def smoothed_knot_times(self) -> _Array: ...
    @property
    def fastest(self) -> Fastest: ...
    def trajectory(
        self, dt: float = 0.005, kind: str | None = None, smoothed: bool | None = None
    ) -> Trajectory: ...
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
    obstacles: Sequence[Sequence[Sequence[float]]],
    start: Sequence[float],
    goal_point: Sequence[float],
    goal_parity: str,
    duration: float,
    inertias: Optional[Sequence[float]] = None,
    link_radius: float = 0.0,
    options: Optional[dict[str, Any]] = None,
) -> _CmPlan: ...
