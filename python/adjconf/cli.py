"""The ``adjconf`` command line.

``adjconf demo`` runs the built-in demonstration; further sub-commands
(``plan``, ``cm``) plan the scenarios of TOML files.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import adjconf


def _cubic(q0, q1, t_total, samples):
    """The rest-to-rest cubic q(s) = q0 + (q1 - q0)(3s² - 2s³) and its derivatives."""
    s = np.linspace(0.0, 1.0, samples)[:, None]
    dq = (q1 - q0)[None, :]
    q = q0 + dq * (3 * s**2 - 2 * s**3)
    qd = dq * (6 * s - 6 * s**2) / t_total
    qdd = dq * (6 - 12 * s) / t_total**2
    return s[:, 0] * t_total, q, qd, qdd


def _torque_table(robot, q0, q1, t_total, samples=6):
    t, q, qd, qdd = _cubic(np.asarray(q0, float), np.asarray(q1, float), t_total, samples)
    tau = robot.rnea(q, qd, qdd)
    width = max(11, *(len(name) for name in robot.names)) + 1
    header = "  t (s) " + "".join(f"{name:>{width}}" for name in robot.names)
    lines = [header]
    for tk, row in zip(t, tau):
        lines.append(f"{tk:7.3f} " + "".join(f"{v:{width}.3f}" for v in row))
    ratio = np.max(np.abs(tau) / robot.torque_limits[:, 1][None, :])
    return "\n".join(lines), ratio


def demo(_args) -> int:
    """Prints the torques of the PUMA 560 and the UR5 along rest-to-rest motions."""
    puma = adjconf.Robot.preset("puma560")
    start = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0]
    goal = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6]
    print("PUMA 560 (rigid body, standard DH): joint torques (N·m) along a 0.5 s rest-to-rest cubic")
    table, ratio = _torque_table(puma, start, goal, 0.5)
    print(table)
    print(f"largest torque ratio |τ|/τ_max: {ratio:.3f}")
    wrist_link, wrist_at = puma.points["wrist"]
    print("wrist centre at start:", np.round(puma.point(wrist_link, wrist_at, start), 4),
          " at goal:", np.round(puma.point(wrist_link, wrist_at, goal), 4))
    print()
    ur5 = adjconf.Robot.preset("ur5")
    print(f"UR5 (from its URDF, {ur5.dof} joints): joint torques (N·m) along a 1 s rest-to-rest cubic")
    table, _ = _torque_table(ur5, np.zeros(6), [0.8, -1.2, 1.5, -0.8, 0.6, 0.0], 1.0)
    print(table)
    print("centre of mass at the start:", np.round(ur5.com(np.zeros(6)), 4))
    return 0


def main(argv=None) -> int:
    """Entry point of the ``adjconf`` command."""
    parser = argparse.ArgumentParser(prog="adjconf", description=adjconf.__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=adjconf.__version__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="run the built-in demonstration")
    p.set_defaults(run=demo)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except adjconf.errors.AdjconfError as e:
        print(f"adjconf: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
