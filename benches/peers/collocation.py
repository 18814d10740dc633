"""The physical limit: minimum-time optimal control of the PUMA by direct collocation (casadi/IPOPT).

The problem: states q, q̇; controls τ ∈ [−τ_max, τ_max]; joint limits;
clearance ≥ margin between every moving link capsule and every obstacle;
q(0) = q_start, q(T) = q_goal, q̇(0) = q̇(T) = 0; minimise the free final
time T.

Discretisation (N intervals of length h = T/N): the acceleration is
piecewise constant, a_k on interval k, and the states are integrated
exactly (q_{k+1} = q_k + h·q̇_k + h²/2·a_k, q̇_{k+1} = q̇_k + h·a_k), so the
solution *is* a trajectory (piecewise quadratic positions) that can be
sampled anywhere and handed to the checker without interpolation error. The
torque τ = RNEA(q, q̇, a_k) (inverse-dynamics form: τ is implied, not a
variable) is bounded at the start, middle and end of every interval (the
Interpolation idea of TOPP-RA, plus the midpoint); the clearance at every
node and interval midpoint, with a small safety `clearance_buffer` against
the dip between them. The RNEA is the casadi one of ``symbolic.py``, checked
against Pinocchio before use.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import symbolic
from .puma import Task

ACCEL_SCALE = 100.0  # the NLP's acceleration variables are a / ACCEL_SCALE


@dataclass
class Solution:
    duration: float
    intervals: int
    status: str
    iterations: int
    seconds: float
    initial_guess: str
    q: np.ndarray = field(repr=False)
    qd: np.ndarray = field(repr=False)
    a: np.ndarray = field(repr=False)

    def sample(self, dt):
        """The exact piecewise-quadratic trajectory at t = 0, dt, …, T."""
        T, N = self.duration, self.intervals
        h = T / N
        t = np.arange(0.0, T, dt)
        t = np.append(t, T) if T - t[-1] > 1e-12 else t
        t[-1] = T
        k = np.minimum((t / h).astype(int), N - 1)
        s = (t - k * h)[:, None]
        q = self.q[k] + self.qd[k] * s + 0.5 * self.a[k] * s * s
        qd = self.qd[k] + self.a[k] * s
        return {"t": t, "q": q, "qd": qd, "qdd": self.a[k].copy()}

    def as_dict(self) -> dict:
        return {
            "duration": self.duration,
            "intervals": self.intervals,
            "status": self.status,
            "iterations": self.iterations,
            "seconds": self.seconds,
            "initial_guess": self.initial_guess,
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "a": self.a.tolist(),
        }

    @staticmethod
    def from_dict(d) -> "Solution":
        return Solution(
            d["duration"], d["intervals"], d["status"], d["iterations"], d["seconds"], d["initial_guess"],
            np.asarray(d["q"]), np.asarray(d["qd"]), np.asarray(d["a"]),
        )


_VERIFIED = {}


def verified_rnea() -> ca.Function:
    """The casadi RNEA, after checking it against Pinocchio at random states (1e-9 N·m)."""
    if "rnea" not in _VERIFIED:
        worst = symbolic.verify_against_pinocchio()
        frames = symbolic.verify_frames_against_pinocchio()
        _VERIFIED["rnea"] = symbolic.rnea_function()
        _VERIFIED["report"] = {"rnea_max_abs_error": worst, "frames_max_abs_error": frames}
    return _VERIFIED["rnea"]


def verification_report() -> dict:
    verified_rnea()
    return dict(_VERIFIED["report"])


def initial_guess_from(sampler, N):
    """Node states and interval accelerations of a trajectory (its own duration)."""
    traj = sampler(1e-4)
    T = float(traj["t"][-1])
    tn = np.linspace(0.0, T, N + 1)
    q = np.column_stack([np.interp(tn, traj["t"], traj["q"][:, j]) for j in range(6)])
    qd = np.column_stack([np.interp(tn, traj["t"], traj["qd"][:, j]) for j in range(6)])
    a = np.diff(qd, axis=0) / (T / N)
    return T, q, qd, a


def solve(task: Task, guess, N=150, clearance_buffer=1e-4, limit_inset=1e-7, regularisation=1e-6, name="guess",
          max_iter=1500, tol=1e-9, print_level=0) -> Solution:
    """Minimum-time collocation from `guess` = (T, q (N+1, 6), qd (N+1, 6), a (N, 6))."""
    rnea = verified_rnea()
    clearance, _ = symbolic.clearance_function(task.capsules, task.obstacles, task.margin + clearance_buffer)
    T0, q0, qd0, a0 = guess
    opti = ca.Opti()
    T = opti.variable()
    Q = opti.variable(6, N + 1)
    V = opti.variable(6, N + 1)
    A_scaled = opti.variable(6, N)
    A = A_scaled * ACCEL_SCALE
    h = T / N
    # A tiny acceleration penalty picks, among the (nearly) time-optimal motions, one
    # without the wrist whipping about in its null space (the wrist joints'
    # inertias are 1e-4 of the arm's, so without it they swing between their
    # limits at no cost in time); it changes T by far less than the reported digits.
    opti.minimize(T + regularisation * h * ca.sumsqr(A_scaled))
    opti.subject_to(Q[:, 0] == task.q_start)
    opti.subject_to(Q[:, N] == task.q_goal)
    opti.subject_to(V[:, 0] == 0)
    opti.subject_to(V[:, N] == 0)
    opti.subject_to(V[:, 1:] == V[:, :-1] + h * A)
    opti.subject_to(Q[:, 1:] == Q[:, :-1] + h * V[:, :-1] + 0.5 * h * h * A)
    tau_map = rnea.map(N)
    q_mid = Q[:, :-1] + 0.5 * h * V[:, :-1] + 0.125 * h * h * A
    v_mid = V[:, :-1] + 0.5 * h * A
    tau_scale = ca.DM(1.0 / task.tau_max)
    for qq, vv in ((Q[:, :-1], V[:, :-1]), (q_mid, v_mid), (Q[:, 1:], V[:, 1:])):
        tau = tau_map(qq, vv, A) * ca.repmat(tau_scale, 1, N)
        opti.subject_to(opti.bounded(-1, ca.vec(tau), 1))
    lo, hi = ca.DM(task.q_lo + limit_inset), ca.DM(task.q_hi - limit_inset)
    opti.subject_to(opti.bounded(ca.repmat(lo, 1, N + 1), Q, ca.repmat(hi, 1, N + 1)))
    # Between nodes q is quadratic: its Bernstein control points are q_k, q_k + h/2·q̇_k
    # and q_{k+1}, and the curve stays in their hull, so bounding the middle one
    # keeps the whole interval within the limits (conservative by |a|·h²/8 at most).
    opti.subject_to(opti.bounded(ca.repmat(lo, 1, N), Q[:, :-1] + 0.5 * h * V[:, :-1], ca.repmat(hi, 1, N)))
    if clearance.size1_out(0) > 0:
        cmap = clearance.map(N + 1)
        opti.subject_to(ca.vec(cmap(Q)) >= 0)
        cmid = clearance.map(N)
        opti.subject_to(ca.vec(cmid(q_mid)) >= 0)
    opti.subject_to(opti.bounded(0.02, T, 5.0))
    opti.set_initial(T, T0)
    opti.set_initial(Q, q0.T)
    opti.set_initial(V, qd0.T)
    opti.set_initial(A_scaled, a0.T / ACCEL_SCALE)
    opti.solver(
        "ipopt",
        {"expand": True, "print_time": bool(print_level)},
        {"max_iter": max_iter, "tol": tol, "print_level": print_level, "mu_strategy": "adaptive", "sb": "yes"},
    )
    t0 = time.perf_counter()
    try:
        sol = opti.solve()
        status, getter = "Solve_Succeeded", sol.value
    except RuntimeError:
        status, getter = opti.return_status(), opti.debug.value
    seconds = time.perf_counter() - t0
    stats = opti.stats()
    return Solution(
        duration=float(getter(T)),
        intervals=N,
        status=str(stats.get("return_status", status)),
        iterations=int(stats.get("iter_count", -1)),
        seconds=seconds,
        initial_guess=name,
        q=np.asarray(getter(Q)).T.copy(),
        qd=np.asarray(getter(V)).T.copy(),
        a=(np.asarray(getter(A_scaled)) * ACCEL_SCALE).T.reshape(N, 6).copy(),
    )


def refine(task: Task, solution: Solution, N, **kw) -> Solution:
    """Solve again on N intervals from a previous solution."""
    return solve(task, initial_guess_from(solution.sample, N), N=N, name=solution.initial_guess + f" → N={N}", **kw)
