"""Centre-of-mass-space planning of the planar 2R robot (SPEC §5).

``plan`` moves the robot's centre of mass (CM) with bang-bang profiles that
minimise the peak base reaction force, possibly changing elbow parity on the
inner (folded) or outer (stretched) boundary of the CM annulus. Every
strategy is re-checked densely on the robot itself.

Example::

    from adjconf import cmspace
    result = cmspace.plan(
        obstacles=[[[5, -1], [8, -1], [8, -0.2], [5, -0.2]]],
        start=(-1.04, 1.43), goal_point=(6.0, 0.6), goal_parity="elbow-up",
        duration=1.0)
    print(result.best.name, result.best.peak_force)
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from adjconf import _core
from adjconf.errors import InvalidInputError, SizeMismatchError

__all__ = ["CmResult", "CmStrategy", "plan", "write_report"]


@dataclass
class CmStrategy:
    """One strategy: ``elbow-up``, ``elbow-down`` (stay in that parity),
    ``inner`` or ``outer`` (change parity on that boundary).

    Arrays have one row per sample: ``t`` (N,), ``cm``, ``cm_velocity``,
    ``cm_acceleration``, ``q``, ``qd``, ``qdd``, ``tau`` (N, 2), ``elbow_up``
    (N,) bool and ``clearance`` (N,). Infeasible strategies without a path
    have empty arrays and NaN numbers. ``search`` describes the scan that
    started the search (``variables``, ``values`` and ``steps`` per
    variable: the grid's resolution; ``candidates``, ``checked``,
    ``grid_peak_force``, ``refined``), ``None`` when the strategy does not
    apply.
    """

    name: str
    feasible: bool
    reason: Optional[str]
    peak_force: float
    peak_acceleration: float
    segment_times: List[float]
    switch: Optional[Dict[str, Any]]
    via_points: List[Dict[str, Any]]
    min_clearance: float
    free_variables: List[float]
    search: Optional[Dict[str, Any]]
    t: np.ndarray
    cm: np.ndarray
    cm_velocity: np.ndarray
    cm_acceleration: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    elbow_up: np.ndarray
    clearance: np.ndarray

    @property
    def switch_point(self) -> Optional[np.ndarray]:
        """The boundary point ``C`` (m), or ``None``."""
        return None if self.switch is None else np.asarray(self.switch["point"])

    @property
    def tangent_speed(self) -> Optional[float]:
        """The signed tangent speed at ``C`` (m/s, positive =
        counter-clockwise, as ``switch["tangent_speed"]``), or ``None``."""
        return None if self.switch is None else self.switch["tangent_speed"]


@dataclass
class CmResult:
    """What ``plan`` found: the CM space, both obstacle maps, the start and
    goal, every strategy and the best one."""

    space: Dict[str, Any]
    maps: Dict[str, np.ndarray]
    start: List[float]
    start_cm: List[float]
    start_parity: str
    goal: Dict[str, Dict[str, Any]]
    goal_parity: str
    single_map: bool
    duration: float
    strategies: List[CmStrategy]
    best_index: Optional[int]
    obstacles: List[np.ndarray] = field(default_factory=list)

    @property
    def best(self) -> Optional[CmStrategy]:
        """The feasible strategy with the smallest peak force, or ``None``."""
        return None if self.best_index is None else self.strategies[self.best_index]

    def strategy(self, name: str) -> CmStrategy:
        """The strategy named ``name``."""
        for s in self.strategies:
            if s.name == name:
                return s
        raise KeyError(f"strategy: unknown name '{name}'; expected elbow-up, elbow-down, inner or outer")

    def summary(self) -> Dict[str, Any]:
        """A JSON-serialisable summary (no per-sample arrays)."""

        def num(x):
            return None if x is None or (isinstance(x, float) and math.isnan(x)) else x

        return {
            "space": self.space,
            "start": self.start,
            "start_cm": self.start_cm,
            "start_parity": self.start_parity,
            "goal": self.goal,
            "goal_parity": self.goal_parity,
            "single_map": self.single_map,
            "duration": self.duration,
            "best": None if self.best is None else self.best.name,
            "strategies": [
                {
                    "name": s.name,
                    "feasible": s.feasible,
                    "reason": s.reason,
                    "peak_force": num(s.peak_force),
                    "peak_acceleration": num(s.peak_acceleration),
                    "segment_times": s.segment_times,
                    "switch": s.switch,
                    "via_points": s.via_points,
                    "min_clearance": num(s.min_clearance),
                    "search": s.search,
                }
                for s in self.strategies
            ],
        }


def _from_scenario(scenario: Any) -> Dict[str, Any]:
    """Explicit arguments from a scenario object with a ``cm_task``.

    The hook for ``adjconf.Scenario``: it reads ``scenario.robot`` (lengths,
    masses, com, optional inertias / link_radius), ``scenario.obstacles``
    (polygons with ``vertices``) and ``scenario.cm_task`` (start, goal_point,
    goal_parity, duration), by attribute or by key. The robot's ``tau_max``
    (``[robot]`` of a planar2r scenario), if any, becomes the
    ``torque_limits`` option unless the options give their own.
    """

    def get(obj, name, default=None):
        if isinstance(obj, dict):
            return obj.get(name, default)
        return getattr(obj, name, default)

    # An adjconf.Scenario exposes the planar robot's parameters as `planar2r`.
    robot = get(scenario, "planar2r") or get(scenario, "robot")
    task = get(scenario, "cm_task")
    if robot is None or task is None:
        raise InvalidInputError("scenario: needs a [robot] and a [cm_task] section")
    obstacles = [list(get(o, "vertices")) for o in (get(scenario, "obstacles") or get(scenario, "obstacle") or [])]
    return dict(
        lengths=get(robot, "lengths", (4.0, 4.0)),
        masses=get(robot, "masses", (0.5, 0.5)),
        com=get(robot, "com", (2.0, 2.0)),
        inertias=get(robot, "inertias"),
        link_radius=get(robot, "link_radius", 0.0) or 0.0,
        obstacles=obstacles,
        start=get(task, "start"),
        goal_point=get(task, "goal_point"),
        goal_parity=get(task, "goal_parity", "any"),
        duration=get(task, "duration"),
        tau_max=get(robot, "tau_max"),
    )


def _numbers(name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):  # a non-number, or rows of unequal length
        raise TypeError(f"{name}: must be a regular array of numbers, got {value!r}") from None


def _number(name: str, value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name}: must be a number, got {value!r}") from None


def _pair(name: str, value: Any) -> List[float]:
    arr = _numbers(name, value)
    if arr.shape != (2,):
        raise SizeMismatchError(f"{name}: expected 2 numbers, got shape {arr.shape}")
    return [float(arr[0]), float(arr[1])]


def plan(
    scenario_or_none: Any = None,
    *,
    lengths: Sequence[float] = (4.0, 4.0),
    masses: Sequence[float] = (0.5, 0.5),
    com: Sequence[float] = (2.0, 2.0),
    inertias: Optional[Sequence[float]] = None,
    link_radius: float = 0.0,
    obstacles: Sequence[Sequence[Sequence[float]]] = (),
    start: Optional[Sequence[float]] = None,
    goal_point: Optional[Sequence[float]] = None,
    goal_parity: str = "any",
    duration: Optional[float] = None,
    options: Optional[Dict[str, Any]] = None,
) -> CmResult:
    """Plans every strategy of a CM-space task and picks the best.

    Pass either a scenario object (anything with ``robot``, ``obstacles``
    and ``cm_task``) or the explicit keyword arguments: the robot
    (``lengths``, ``masses``, ``com`` = ``lc1, lc2``, optional ``inertias``,
    ``link_radius``), ``obstacles`` as lists of counter-clockwise vertices,
    ``start`` = ``(θ1, θ2)`` (rad), ``goal_point`` (m), ``goal_parity``
    (``"elbow-up"``, ``"elbow-down"`` or ``"any"``), ``duration`` (s) and
    ``options`` (``grid``, ``samples``, ``check_samples``, ``opt_samples``,
    ``starts``, ``budget``, ``single_map``, ``contact_tolerance``,
    ``crossing_radial_acceleration``, ``continuous_crossing``: make the joint
    velocities continuous through the boundary point, at some peak force;
    ``singular_margin``: the distance (m, default 0.02) the path keeps from
    both singular circles away from the boundary point; ``torque_limits``:
    ``(τ1, τ2)`` (N·m) bounds on ``|τ|`` of the robot's inverse dynamics;
    ``scan``: the search grid ``(t_C values, angles, tangent speeds)``).

    Bad input raises the :mod:`adjconf.errors` class of the fault, with a
    message naming the argument or key: ``NonFiniteError`` (NaN or infinite
    numbers), ``SizeMismatchError`` (wrong shapes), ``UnknownNameError``
    (an unknown ``goal_parity`` or option), ``InvalidInputError`` (a duration
    that is not positive, a goal out of reach, a colliding or singular start,
    a negative mass, a non-convex polygon, a bad option value) — all of them
    ``ValueError`` — and ``TypeError`` for values of the wrong type.
    """
    if scenario_or_none is not None:
        args = _from_scenario(scenario_or_none)
    else:
        if start is None or goal_point is None or duration is None:
            raise TypeError("plan: needs a scenario or start, goal_point and duration")
        args = dict(
            lengths=lengths, masses=masses, com=com, inertias=inertias, link_radius=link_radius,
            obstacles=obstacles, start=start, goal_point=goal_point, goal_parity=goal_parity,
            duration=duration,
        )
    if options is not None and not isinstance(options, dict):
        raise TypeError(f"options: must be a dict, got {type(options).__name__}")
    if args.get("tau_max") is not None and "torque_limits" not in (options or {}):
        options = dict(options or {}, torque_limits=_pair("robot.tau_max", args["tau_max"]))
    polys = []
    for i, poly in enumerate(args["obstacles"]):
        arr = _numbers(f"obstacles[{i}]", poly)
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise SizeMismatchError(f"obstacles[{i}]: expected an (n, 2) vertex list, got shape {arr.shape}")
        polys.append(arr)
    raw = _core._cm_plan(
        _pair("lengths", args["lengths"]),
        _pair("masses", args["masses"]),
        _pair("com", args["com"]),
        [p.tolist() for p in polys],
        _pair("start", args["start"]),
        _pair("goal_point", args["goal_point"]),
        str(args["goal_parity"]),
        _number("duration", args["duration"]),
        None if args["inertias"] is None else _pair("inertias", args["inertias"]),
        _number("link_radius", args["link_radius"]),
        options,
    )
    strategies = [CmStrategy(**s) for s in raw["strategies"]]
    return CmResult(
        space=raw["space"],
        maps=raw["maps"],
        start=raw["start"],
        start_cm=raw["start_cm"],
        start_parity=raw["start_parity"],
        goal=raw["goal"],
        goal_parity=raw["goal_parity"],
        single_map=raw["single_map"],
        duration=raw["duration"],
        strategies=strategies,
        best_index=raw["best"],
        obstacles=polys,
    )


def write_report(result: CmResult, out_dir: str) -> Dict[str, str]:
    """Writes ``report.json`` and the figures (``cm_maps.png``,
    ``cm_paths.png``, ``cm_joints.png``, ``cm_accelerations.png``,
    ``cm_torques.png``) into ``out_dir``; returns the paths written."""
    from adjconf import plot

    os.makedirs(out_dir, exist_ok=True)
    written = {}
    path = os.path.join(out_dir, "report.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(result.summary(), f, indent=2)
    written["report"] = path
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    for name, fn in [
        ("cm_maps", plot.cm_maps),
        ("cm_paths", plot.cm_paths),
        ("cm_joints", plot.cm_joints),
        ("cm_accelerations", plot.cm_accelerations),
        ("cm_torques", plot.cm_torques),
    ]:
        fig = fn(result)
        fig = fig if hasattr(fig, "savefig") else fig.figure
        p = os.path.join(out_dir, f"{name}.png")
        fig.savefig(p, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written[name] = p
    return written
