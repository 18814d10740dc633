"""The PUMA 560 as the peers see it: Pinocchio's model and the link frames.

Everything here is rebuilt from the shipped DH table
(crates/adjconf-core/data/robots/puma560.json) with Pinocchio, not taken from
adjconf's own kinematics or dynamics: the checker and the peer pipelines must
not share code with what they check. Only the task data (start, goal,
obstacles, margin, limits, the link capsules in their link frames) comes
from adjconf's scenario API, because that is what defines the problem.
"""

from __future__ import annotations

import importlib.util
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PUMA_JSON = ROOT / "crates" / "adjconf-core" / "data" / "robots" / "puma560.json"


def dh_table() -> list[dict]:
    """The six DH rows of the shipped PUMA 560 file (a, d, alpha, qlim, m, r, I)."""
    return json.loads(PUMA_JSON.read_text())["links"]


def pinocchio_model():
    """Pinocchio's PUMA 560, built from the DH table by benches/bench_dynamics.py."""
    spec = importlib.util.spec_from_file_location("bench_dynamics", ROOT / "benches" / "bench_dynamics.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.pinocchio_puma()


def dh_after(link: dict):
    """Tz(d)·Tx(a)·Rx(alpha): DH frame {i} relative to joint i's rotated frame."""
    import pinocchio as pin

    ca, sa = np.cos(link["alpha"]), np.sin(link["alpha"])
    rotation = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]], float)
    return pin.SE3(rotation, np.array([link["a"], 0.0, link["d"]], float))


@dataclass
class Task:
    """One motion problem: scene, limits and end configurations (all from the scenario)."""

    name: str
    q_start: np.ndarray
    q_goal: np.ndarray
    q_lo: np.ndarray
    q_hi: np.ndarray
    tau_max: np.ndarray
    margin: float
    capsules: list[dict]
    obstacles: list[dict]
    path: str = ""
    scenario: object = field(default=None, repr=False)

    @staticmethod
    def from_scenario(path) -> "Task":
        """The task of a scenario file, read through adjconf's loader."""
        import tomllib

        import adjconf

        scenario = adjconf.Scenario.load(str(path))
        robot = scenario.robot
        task = tomllib.loads(Path(path).read_text())["task"]
        limits = np.asarray(robot.joint_limits, float)
        tau = np.asarray(robot.torque_limits, float)
        if not np.allclose(tau[:, 0], -tau[:, 1]):
            raise ValueError(f"{path}: the peers assume symmetric torque limits, got {tau.tolist()}")
        return Task(
            name=scenario.name,
            q_start=np.array(task["start"], float),
            q_goal=np.array(task["goal"], float),
            q_lo=limits[:, 0].copy(),
            q_hi=limits[:, 1].copy(),
            tau_max=tau[:, 1].copy(),
            margin=float(task.get("margin", 0.0)),
            capsules=[dict(c) for c in robot.capsules],
            obstacles=[dict(o) for o in scenario.obstacles],
            path=str(path),
            scenario=scenario,
        )


class Kinematics:
    """Pinocchio's PUMA: link frame poses and inverse dynamics."""

    def __init__(self):
        import pinocchio as pin

        self.pin = pin
        self.model = pinocchio_model()
        self.data = self.model.createData()
        self.after = [dh_after(link) for link in dh_table()]

    def frames(self, q) -> list:
        """World poses (pin.SE3) of the base (index 0) and DH frames {1}…{6}."""
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        return [pin.SE3.Identity()] + [self.data.oMi[i + 1] * self.after[i] for i in range(6)]

    def rnea(self, q, qd, qdd) -> np.ndarray:
        """Joint torques of one state (N·m)."""
        return self.pin.rnea(self.model, self.data, q, qd, qdd).copy()

    def rnea_batch(self, q, qd, qdd) -> np.ndarray:
        """Joint torques of a batch of states, (N, 6)."""
        out = np.empty_like(np.asarray(q, float))
        for k in range(len(q)):
            out[k] = self.pin.rnea(self.model, self.data, q[k], qd[k], qdd[k])
        return out
