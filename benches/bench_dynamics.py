"""Batch RNEA from Python: adjconf against Pinocchio and the Robotics Toolbox.

Usage: python benches/bench_dynamics.py [--states 100000]

Times inverse dynamics over N random states of the PUMA 560 (the DH table of
crates/adjconf-core/data/robots/puma560.json, rigid body), the UR5 and the
Panda (the shipped URDFs, Panda fingers locked), and checks that all
implementations agree. Peers are optional: whatever is not installed
(``pip install pin roboticstoolbox-python``) is skipped.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import adjconf

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ROOT / "crates" / "adjconf-core" / "data" / "robots"


def best_of(fn, repeats=3):
    """Smallest wall time of `repeats` runs (seconds) and the last result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def pinocchio_puma():
    """The PUMA 560 in Pinocchio, built from the same DH table."""
    import pinocchio as pin

    spec = json.loads((ROBOTS / "puma560.json").read_text())
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, link in enumerate(spec["links"]):
        joint = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        # Standard DH: the body frame {i} is the joint frame moved by Tz(d) Tx(a) Rx(alpha).
        ca, sa = np.cos(link["alpha"]), np.sin(link["alpha"])
        after = pin.SE3(
            np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]], float), np.array([link["a"], 0, link["d"]], float)
        )
        inertia = pin.Inertia(link["m"], np.array(link["r"], float), np.array(link["I"], float))
        model.appendBodyToJoint(joint, after.act(inertia), pin.SE3.Identity())
        parent, placement = joint, after
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    return model


def pinocchio_urdf(name):
    import pinocchio as pin

    if name == "ur5":
        return pin.buildModelFromUrdf(str(ROBOTS / "ur5.urdf"))
    full = pin.buildModelFromUrdf(str(ROBOTS / "panda.urdf"))
    locked = [full.getJointId(j) for j in ("panda_finger_joint1", "panda_finger_joint2")]
    return pin.buildReducedModel(full, locked, pin.neutral(full))


def rtb_puma():
    import roboticstoolbox as rtb

    robot = rtb.models.DH.Puma560()
    for link in robot.links:  # rigid body only, as adjconf's model
        link.Jm = 0.0
        link.B = 0.0
        link.Tc = [0.0, 0.0]
        link.G = 1.0
    return robot


def run(n_states: int):
    rng = np.random.default_rng(0)
    results = []
    for name in ("puma560", "ur5", "panda"):
        robot = adjconf.Robot.preset(name)
        n = robot.dof
        lo, hi = np.clip(robot.joint_limits[:, 0], -np.pi, np.pi), np.clip(robot.joint_limits[:, 1], -np.pi, np.pi)
        q = rng.uniform(lo, hi, (n_states, n))
        qd = rng.uniform(-2, 2, (n_states, n))
        qdd = rng.uniform(-5, 5, (n_states, n))
        row = {"robot": name, "states": n_states}

        t, tau = best_of(lambda: robot.rnea(q, qd, qdd))
        row["adjconf batch (µs/state)"] = 1e6 * t / n_states
        k = min(n_states, 20000)
        t, _ = best_of(lambda: [robot.rnea(q[i], qd[i], qdd[i]) for i in range(k)], repeats=1)
        row["adjconf per call (µs/state)"] = 1e6 * t / k

        try:
            import pinocchio as pin

            model = pinocchio_puma() if name == "puma560" else pinocchio_urdf(name)
            data = model.createData()
            t, ref = best_of(
                lambda: np.array([pin.rnea(model, data, q[i], qd[i], qdd[i]).copy() for i in range(k)]), repeats=1
            )
            row["pinocchio per call (µs/state)"] = 1e6 * t / k
            row["max |adjconf − pinocchio| (N·m)"] = float(np.max(np.abs(ref - tau[:k])))
        except ImportError:
            pass

        if name == "puma560":
            try:
                rtb = rtb_puma()
                m = min(n_states, 20000)
                t, ref = best_of(lambda: rtb.rne(q[:m], qd[:m], qdd[:m]), repeats=1)
                row["rtb rne batch (µs/state)"] = 1e6 * t / m
                row["max |adjconf − rtb| (N·m)"] = float(np.max(np.abs(np.asarray(ref) - tau[:m])))
            except ImportError:
                pass
        results.append(row)
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=100_000)
    args = parser.parse_args()
    print(f"# {platform.processor() or platform.machine()}, Python {platform.python_version()}, adjconf {adjconf.__version__}")
    for row in run(args.states):
        print(row["robot"])
        for key, value in row.items():
            if key != "robot":
                print(f"  {key:38s} {value:.4g}" if isinstance(value, float) else f"  {key:38s} {value}")


if __name__ == "__main__":
    main()
