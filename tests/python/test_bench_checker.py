"""The fastest-motion benchmark's independent checker and symbolic model (benches/peers).

These tests pin the tools the benchmark judges adjconf with: the casadi RNEA
and kinematics against Pinocchio, the symbolic clearances against coal, coal
against adjconf's own clearances, and the checker against trajectories
whose verdict is known in closed form (a time-optimal line is at the torque
limit; the same path 10 % faster must exceed it, since every torque but
gravity's scales with the square of the speed-up). They need the peer
packages (pin, coal, casadi, toppra) and are skipped without them.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

for name in ("pinocchio", "coal", "casadi", "toppra"):
    pytest.importorskip(name)

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benches"))

from peers import pipeline, symbolic  # noqa: E402
from peers.check import ClearanceModel, check_trajectory, kinematics  # noqa: E402
from peers.puma import Task  # noqa: E402

SCENARIOS = ROOT / "crates" / "adjconf-core" / "data" / "scenarios"


def task(name):
    return Task.from_scenario(SCENARIOS / f"puma560_{name}.toml")


def test_casadi_rnea_and_frames_match_pinocchio():
    assert symbolic.verify_against_pinocchio(states=100) <= 1e-9
    assert symbolic.verify_frames_against_pinocchio(states=20) <= 1e-12


@pytest.mark.parametrize("scene", ["sphere", "cylinder", "plate", "sphere_cylinder"])
def test_coal_clearances_match_adjconf_and_the_symbolic_ones(scene):
    t = task(scene)
    model = ClearanceModel(t, kinematics())
    g, _ = symbolic.clearance_function(t.capsules, t.obstacles, 0.0)
    rng = np.random.default_rng(3)
    for _ in range(30):
        q = t.q_start + rng.uniform(-0.6, 0.6, 6)
        ours = model.clearances(q)
        theirs = t.scenario.clearances(q)
        for d, i, j in zip(theirs["distance"], theirs["capsule"], theirs["obstacle"]):
            assert ours[i, j] == pytest.approx(d, abs=1e-6)
        # the symbolic rows (d² − need²)/need have the sign of the clearance
        rows = np.asarray(g(q)).ravel()
        moving = ours[[k for k, c in enumerate(t.capsules) if c["link"] != 0]]
        if t.obstacles[0]["kind"] != "plate":  # one row per pair: exact distance
            need = np.array([c["radius"] + o["radius"] for c in t.capsules if c["link"] != 0 for o in t.obstacles])
            core = np.sqrt(rows * need + need**2)
            assert core - need == pytest.approx(moving.ravel(), abs=1e-6)
        else:  # plate: the smallest row decides
            assert (rows.min() >= 0) == (moving.min() >= 0)


def test_checker_passes_the_time_optimal_line_and_fails_it_faster():
    t = task("free")
    timed, why = pipeline.straight_line(t)
    assert why is None
    result = check_trajectory(t, timed.sample)
    assert result.ok, result.failures
    assert 0.99 <= result.torque_ratio <= 1.001
    k = 1.1  # the same path, 10 % faster: q̇ × k, q̈ × k²

    def faster(dt):
        s = timed.sample(dt * k)
        return {"t": s["t"] / k, "q": s["q"], "qd": s["qd"] * k, "qdd": s["qdd"] * k * k}

    fast = check_trajectory(t, faster)
    assert not fast.ok
    assert fast.torque_ratio > 1.1


def test_checker_catches_collision_limits_ends_and_false_derivatives():
    t = task("sphere")
    # the straight line collides here (adjconf's dense motion check says so too)
    line = pipeline.toppra_time(t, pipeline.line_path(t.q_start, t.q_goal))
    result = check_trajectory(t, line.sample)
    assert not result.ok and result.min_clearance < 0
    m = t.scenario.motion_clearance(t.q_start, t.q_goal, profile="straight")
    assert result.min_clearance == pytest.approx(m["distance"], abs=2e-4)

    def lying(dt):  # accelerations reported as zero: torques would look like gravity only
        s = line.sample(dt)
        return {**s, "qdd": np.zeros_like(s["qdd"])}

    assert any("derivatives" in f for f in check_trajectory(t, lying).failures)

    def shifted(dt):  # ends 1 mrad off the goal
        s = line.sample(dt)
        return {**s, "q": s["q"] + 1e-3 * np.linspace(0, 1, len(s["t"]))[:, None]}

    assert any("start/goal" in f for f in check_trajectory(t, shifted).failures)
