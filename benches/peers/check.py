"""One independent checker for every trajectory of the fastest-motion benchmark.

A trajectory is given as a *sampler*: ``sampler(dt)`` returns a dict with
``t`` (N,) starting at 0 with steps of at most ``dt``, and ``q``, ``qd``,
``qdd`` (N, 6). ``plan.trajectory`` is such a sampler, and so are the peers'.
The checker does not trust anything the trajectory says about itself except
its positions and derivatives at the sampled instants:

- torques are recomputed with Pinocchio's RNEA (the PUMA built from the same
  DH table, ``benches/peers/puma.py``) on a grid of at most 0.1 ms, and the
  largest ``|τ_j| / τ_max,j`` is reported;
- the derivatives must be those of the positions (on each step the mean
  velocity ``Δq/Δt`` lies between the end velocities, the mean acceleration
  ``Δq̇/Δt`` between the end accelerations, within a tolerance), so a
  trajectory cannot pass by reporting small accelerations;
- the clearance between the PUMA's link capsules and the scene's obstacles is
  computed with coal (hpp-fcl) on poses at most 1e-4 rad apart (every joint),
  the poses from Pinocchio's forward kinematics; a cylinder obstacle is a
  capsule (as adjconf and the seed treat it), a plate the points within its
  half-thickness of the rectangle, a box a box;
- joint limits (1e-9 rad), start and goal matched (1e-6 rad), at rest at
  both ends (1e-6 rad/s).

Use::

    from peers.check import check_trajectory
    from peers.puma import Task
    task = Task.from_scenario("crates/adjconf-core/data/scenarios/puma560_sphere.toml")
    result = check_trajectory(task, lambda dt: plan.trajectory(dt))
    assert result.ok, result.failures
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .puma import Kinematics, Task

#: Longest time step of the torque check (s).
TORQUE_DT = 1e-4
#: Largest joint step between two poses of the clearance check (rad).
POSE_STEP = 1e-4
#: Allowed relative torque excess, max |τ|/τ_max ≤ 1 + TORQUE_TOLERANCE.
TORQUE_TOLERANCE = 1e-3
#: Allowed clearance shortfall below the margin (m).
CLEARANCE_TOLERANCE = 1e-6
JOINT_LIMIT_TOLERANCE = 1e-9
END_TOLERANCE = 1e-6
REST_TOLERANCE = 1e-6
#: A joint counts as saturated at a sample where |τ|/τ_max ≥ this (reported, not checked).
SATURATED = 0.99
#: Allowed derivative inconsistency, relative to the largest |q̇| or |q̈|.
DERIVATIVE_TOLERANCE = 1e-2


@dataclass
class CheckResult:
    """What the checker measured; ``ok`` when every check passed."""

    ok: bool
    duration: float
    torque_ratio: float
    torque_joint: int
    torque_time: float
    min_clearance: float
    clearance_pair: str
    clearance_time: float
    joint_limit_excess: float
    start_error: float
    goal_error: float
    start_speed: float
    end_speed: float
    derivative_error: float
    torque_samples: int
    poses: int
    saturation: list = field(default_factory=list)
    failures: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        verdict = "ok" if self.ok else "FAILS: " + "; ".join(self.failures)
        return (
            f"T={self.duration:.4f} s, max|tau|/tau_max={self.torque_ratio:.4f}, "
            f"clearance={self.min_clearance:.5f} m ({self.clearance_pair}), {verdict}"
        )


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector `axis`."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _euler_rpy(roll, pitch, yaw) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


class ClearanceModel:
    """coal shapes of the link capsules and obstacles; clearances of one pose."""

    def __init__(self, task: Task, kinematics: Kinematics):
        import coal

        self.coal = coal
        self.kin = kinematics
        self.request = coal.DistanceRequest()
        self.result = coal.DistanceResult()
        self.obstacles = []  # (coal shape, Transform3s, offset subtracted from the distance)
        for i, o in enumerate(task.obstacles):
            kind = o["kind"]
            if kind == "sphere":
                shape, pose, offset = coal.Sphere(o["radius"]), (np.eye(3), np.asarray(o["center"], float)), 0.0
            elif kind in ("cylinder", "capsule"):
                a, b = np.asarray(o["from"], float), np.asarray(o["to"], float)
                shape = coal.Capsule(o["radius"], float(np.linalg.norm(b - a)))
                pose, offset = (_rotation_z_to(b - a), (a + b) / 2), 0.0
            elif kind == "plate":
                p1, p2, p3 = (np.asarray(v, float) for v in o["vertices"])
                e1, e2 = p2 - p1, p3 - p1
                if abs(e1 @ e2) > 1e-9 * np.linalg.norm(e1) * np.linalg.norm(e2):
                    raise ValueError(f"obstacle {i}: the checker handles rectangular plates only")
                n = np.cross(e1, e2)
                rotation = np.column_stack([e1 / np.linalg.norm(e1), e2 / np.linalg.norm(e2), n / np.linalg.norm(n)])
                shape = coal.Box(float(np.linalg.norm(e1)), float(np.linalg.norm(e2)), 0.0)
                pose, offset = (rotation, p1 + (e1 + e2) / 2), float(o["half_thickness"])
            elif kind == "box":
                he = np.asarray(o["half_extents"], float)
                roll, pitch, yaw = o.get("rpy", [0.0, 0.0, 0.0])
                shape, pose, offset = coal.Box(*(2 * he)), (_euler_rpy(roll, pitch, yaw), np.asarray(o["center"], float)), 0.0
            else:
                raise ValueError(f"obstacle {i}: kind '{kind}' is not handled by the checker")
            self.obstacles.append((shape, coal.Transform3s(*pose), offset))
        self.capsules = []  # (name, body, coal shape, local rotation, local centre)
        for c in task.capsules:
            a, b = np.asarray(c["from"], float), np.asarray(c["to"], float)
            self.capsules.append(
                (c["name"], int(c["link"]), coal.Capsule(c["radius"], float(np.linalg.norm(b - a))), _rotation_z_to(b - a), (a + b) / 2)
            )

    def clearances(self, q) -> np.ndarray:
        """Signed distances (capsules × obstacles) at configuration q (m)."""
        coal = self.coal
        frames = self.kin.frames(q)
        out = np.empty((len(self.capsules), len(self.obstacles)))
        for i, (_, body, shape, rot, centre) in enumerate(self.capsules):
            frame = frames[body]
            pose = coal.Transform3s(frame.rotation @ rot, frame.act(centre))
            for j, (obstacle, obstacle_pose, offset) in enumerate(self.obstacles):
                self.result.clear()
                out[i, j] = coal.distance(shape, pose, obstacle, obstacle_pose, self.request, self.result) - offset
        return out

    def pair_name(self, i, j) -> str:
        return f"{self.capsules[i][0]} vs obstacle {j}"


_KINEMATICS = None


def kinematics() -> Kinematics:
    """The process's one Pinocchio model (built on first use)."""
    global _KINEMATICS
    if _KINEMATICS is None:
        _KINEMATICS = Kinematics()
    return _KINEMATICS


def _sample(sampler, dt):
    traj = sampler(dt)
    t = np.asarray(traj["t"], float)
    return t, np.asarray(traj["q"], float), np.asarray(traj["qd"], float), np.asarray(traj["qdd"], float)


def _derivative_error(t, x, xd) -> float:
    """Largest excess of the mean rate Δx/Δt outside [min, max] of xd at the step's ends, relative."""
    h = np.diff(t)[:, None]
    mean = np.diff(x, axis=0) / h
    lo, hi = np.minimum(xd[:-1], xd[1:]), np.maximum(xd[:-1], xd[1:])
    excess = np.maximum(lo - mean, mean - hi).clip(min=0.0)
    return float(excess.max() / max(np.abs(xd).max(), 1e-12))


def check_trajectory(task: Task, sampler, *, torque_dt=TORQUE_DT, pose_step=POSE_STEP, clearance=True) -> CheckResult:
    """Check one trajectory of `task` (see the module docs); never raises on a bad trajectory.

    `clearance=False` skips the (slow) clearance part: a quick torque/limits/ends check.
    """
    kin = kinematics()
    failures = []
    t, q, qd, qdd = _sample(sampler, torque_dt)
    if t[0] != 0.0 or np.any(np.diff(t) <= 0) or np.diff(t).max() > torque_dt * (1 + 1e-9):
        failures.append(f"time grid: t0={t[0]}, steps {np.diff(t).min():.3g}..{np.diff(t).max():.3g} s")
    tau = kin.rnea_batch(q, qd, qdd)
    ratio = np.abs(tau) / task.tau_max
    k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    torque_ratio, torque_joint, torque_time = float(ratio[k, j]), int(j + 1), float(t[k])
    if torque_ratio > 1 + TORQUE_TOLERANCE:
        failures.append(f"torque {torque_ratio:.4f} x limit (joint {torque_joint} at t={torque_time:.4f} s)")
    derivative_error = max(_derivative_error(t, q, qd), _derivative_error(t, qd, qdd))
    if derivative_error > DERIVATIVE_TOLERANCE:
        failures.append(
            f"derivatives inconsistent with positions: a step's mean rate lies {derivative_error:.3g} "
            "(relative) outside its end samples (a motion between the samples is not represented)"
        )
    excess = float(max((task.q_lo - q).max(), (q - task.q_hi).max()))
    if excess > JOINT_LIMIT_TOLERANCE:
        failures.append(f"joint limit exceeded by {excess:.3g} rad")
    start_error = float(np.abs(q[0] - task.q_start).max())
    goal_error = float(np.abs(q[-1] - task.q_goal).max())
    start_speed, end_speed = float(np.abs(qd[0]).max()), float(np.abs(qd[-1]).max())
    if start_error > END_TOLERANCE or goal_error > END_TOLERANCE:
        failures.append(f"start/goal missed by {start_error:.3g}/{goal_error:.3g} rad")
    if start_speed > REST_TOLERANCE or end_speed > REST_TOLERANCE:
        failures.append(f"not at rest at the ends ({start_speed:.3g}/{end_speed:.3g} rad/s)")

    # Clearance on poses at most `pose_step` apart (re-sampled finer when needed).
    min_clearance, pair, clearance_time, poses = np.inf, "no obstacle", 0.0, 0
    if task.obstacles and clearance:
        model = ClearanceModel(task, kin)
        tp, qp = t, q
        step = np.abs(np.diff(qp, axis=0)).max()
        for _ in range(4):
            if step <= pose_step:
                break
            tp, qp, _, _ = _sample(sampler, torque_dt * 0.9 * pose_step / step)
            step = np.abs(np.diff(qp, axis=0)).max()
        if step > pose_step:
            failures.append(f"could not sample poses {pose_step} rad apart (step {step:.3g})")
        poses = len(tp)
        for k in range(poses):
            d = model.clearances(qp[k])
            i, j = np.unravel_index(int(np.argmin(d)), d.shape)
            if d[i, j] < min_clearance:
                min_clearance, pair, clearance_time = float(d[i, j]), model.pair_name(i, j), float(tp[k])
        if min_clearance < task.margin - CLEARANCE_TOLERANCE:
            failures.append(f"clearance {min_clearance:.5f} m < margin {task.margin} m ({pair} at t={clearance_time:.4f} s)")
    return CheckResult(
        ok=not failures,
        duration=float(t[-1]),
        torque_ratio=torque_ratio,
        torque_joint=torque_joint,
        torque_time=torque_time,
        min_clearance=float(min_clearance),
        clearance_pair=pair,
        clearance_time=clearance_time,
        joint_limit_excess=excess,
        start_error=start_error,
        goal_error=goal_error,
        start_speed=start_speed,
        end_speed=end_speed,
        derivative_error=derivative_error,
        torque_samples=len(t),
        poses=poses,
        saturation=[float(x) for x in (ratio >= SATURATED).mean(axis=0)],
        failures=failures,
    )
