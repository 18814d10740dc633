"""Every URDF of example-robot-data that Pinocchio loads also loads here, with
a tip given, and has Pinocchio's dynamics to 1e-9.

For each file: Pinocchio builds the fixed-base model; the tip is the body of
the deepest joint (most ancestors; first in Pinocchio's order on a tie);
adjconf loads the chain base -> tip, every other joint locked at 0; Pinocchio's
model is the reference. Compared at random states: RNEA torques, the mass matrix,
the gravity torques (Pinocchio's full model with the other joints at rest
at 0: a locked joint is a rigid one, so the chain's rows and block are the
reduced model's). Pinocchio 4.1 loads a `<mimic>` joint as an independent
one, adjconf as `multiplier*q + offset` of the joint it follows, so the tip
is chosen where the two agree: no mimic joint on the chain or following
one of its joints. Skips cleanly when Pinocchio or
example-robot-data is not installed.
"""

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
adjconf = pytest.importorskip("adjconf")


def _robots_root():
    try:
        import cmeel  # noqa: F401  (example-robot-data installs through cmeel)
    except ImportError:
        pass
    candidates = []
    for base in map(Path, __import__("sys").path):
        candidates.append(base / "cmeel.prefix" / "share" / "example-robot-data" / "robots")
    candidates.append(Path("/opt/openrobots/share/example-robot-data/robots"))
    for c in candidates:
        if c.is_dir():
            return c
    return None


ROOT = _robots_root()
if ROOT is None:
    pytest.skip("example-robot-data is not installed", allow_module_level=True)

URDFS = sorted(ROOT.glob("*/urdf/*.urdf")) + sorted(ROOT.glob("*/robots/*.urdf"))
TOLERANCE = 1e-9


def _mimics(path):
    """joint name -> (followed joint, offset) for every `<mimic>` of the file."""
    out = {}
    for joint in ET.parse(path).getroot().iter("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            out[joint.get("name")] = (mimic.get("joint"), float(mimic.get("offset", "0")))
    return out


def _chain(model, j):
    chain = []
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    return chain[::-1]


def _deepest_chain(model, mimics):
    """The tip body name of the deepest joint (first in Pinocchio's order on
    a tie) whose chain neither holds a mimic joint nor is followed by one
    (adjconf rejects both, naming the joints: a tip beyond them is the
    user's choice to make), and the joint ids on its chain."""
    followed = {f for f, _ in mimics.values()}

    def allowed(j):
        names = {model.names[i] for i in _chain(model, j)}
        return not (names & set(mimics)) and not (names & followed)

    depth = [0] * model.njoints
    for j in range(1, model.njoints):
        depth[j] = depth[model.parents[j]] + 1
    candidates = [j for j in range(1, model.njoints) if allowed(j)]
    tip_joint = max(candidates, key=lambda j: (depth[j], -j))
    body = next(
        f.name
        for f in model.frames
        if f.type == pin.FrameType.BODY and f.parentJoint == tip_joint
    )
    return body, _chain(model, tip_joint)


def _reference(path):
    """(tip, full model, chain joint ids) or None when Pinocchio rejects the file."""
    try:
        full = pin.buildModelFromUrdf(str(path))
    except Exception:
        return None
    if full.njoints <= 1:
        return None
    mimics = _mimics(path)
    tip, chain = _deepest_chain(full, mimics)
    return tip, full, chain, mimics


def _full_state(model, chain, mimics, theta, v, a):
    """The full model's q, v, a: the chain's joints at theta (a continuous
    joint as (cos, sin)), v, a; every other joint at its neutral value at
    rest, which is the chain with them locked (rigid) at 0 (a mimic joint at
    its offset, as adjconf locks it: it follows a joint at 0)."""
    q = pin.neutral(model)
    for name, (followed, offset) in mimics.items():
        # A mimic of a joint the file does not define is ignored (warned).
        if model.existJointName(name) and model.existJointName(followed):
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 1:
                q[joint.idx_q] = offset
    vf, af = np.zeros(model.nv), np.zeros(model.nv)
    for j, t, vj, aj in zip(chain, theta, v, a):
        joint = model.joints[j]
        if joint.nq == 2:
            q[joint.idx_q : joint.idx_q + 2] = [math.cos(t), math.sin(t)]
        else:
            q[joint.idx_q] = t
        vf[joint.idx_v], af[joint.idx_v] = vj, aj
    return q, vf, af


CASES = [p for p in URDFS if _reference(p) is not None]


def test_the_collection_is_there():
    assert len(URDFS) >= 60, len(URDFS)
    assert len(CASES) >= 50, len(CASES)


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.name)
def test_loads_with_pinocchio_dynamics(path):
    tip, ref, chain, mimics = _reference(path)
    robot = adjconf.Robot.from_urdf(
        path, tip=tip, package_dirs=[ROOT.parent.parent], ignore_missing_meshes=True
    )
    n = robot.dof
    assert n == len(chain), (robot.names, [ref.names[j] for j in chain])
    assert all(ref.joints[j].nv == 1 for j in chain)
    cols = [ref.joints[j].idx_v for j in chain]
    data = ref.createData()
    rng = np.random.default_rng(7)
    limits = np.asarray(robot.joint_limits)
    worst = 0.0
    for _ in range(5):
        lo = np.maximum(limits[:, 0], -math.pi)
        hi = np.minimum(limits[:, 1], math.pi)
        theta = lo + (hi - lo) * rng.random(n)
        v = rng.uniform(-1.0, 1.0, n)
        a = rng.uniform(-1.0, 1.0, n)
        q, vf, af = _full_state(ref, chain, mimics, theta, v, a)
        tau_ref = pin.rnea(ref, data, q, vf, af)[cols]
        tau = np.asarray(robot.rnea(theta, v, a))
        m_ref = pin.crba(ref, data, q)
        m_ref = (np.triu(m_ref) + np.triu(m_ref, 1).T)[np.ix_(cols, cols)]
        m = np.asarray(robot.mass_matrix(theta))
        g_ref = pin.computeGeneralizedGravity(ref, data, q)[cols]
        g = np.asarray(robot.gravity(theta))
        for ours, theirs in ((tau, tau_ref), (m, m_ref), (g, g_ref)):
            err = np.abs(ours - theirs).max() / (1.0 + np.abs(theirs).max())
            worst = max(worst, err)
            assert err <= TOLERANCE, (path.name, ours, theirs)
    print(f"{path.name}: {n} joints to {tip}, largest relative difference {worst:.1e}")
