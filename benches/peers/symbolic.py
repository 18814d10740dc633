"""The PUMA 560 written symbolically in casadi: DH kinematics, RNEA, capsule clearances.

Pinocchio's casadi bindings are not available, so the inverse dynamics is the
recursive Newton–Euler algorithm of Luh, Walker and Paul in standard-DH
frames, written here from the DH table (as in Corke's ``rne_dh``), and
checked against Pinocchio at random states (:func:`verify_against_pinocchio`)
before the collocation uses it. The clearances are the closed-form distances
between a link capsule's core segment and an obstacle's core (SPEC §2):
point–segment for spheres, segment–segment for cylinders and capsules (the
cylinder is a capsule, as adjconf and the seed treat it), segment against
the rectangle of a plate (its four edges and both end points' projections).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .puma import dh_table

GRAVITY = np.array([0.0, 0.0, -9.81])


def _dh_rotation(q, alpha):
    c, s = ca.cos(q), ca.sin(q)
    cal, sal = float(np.cos(alpha)), float(np.sin(alpha))
    return ca.vertcat(
        ca.horzcat(c, -s * cal, s * sal),
        ca.horzcat(s, c * cal, -c * sal),
        ca.horzcat(0, sal, cal),
    )


def frames(q):
    """World rotations and origins of the base and DH frames {1}…{6} (casadi)."""
    rotation, origin = ca.SX.eye(3), ca.SX.zeros(3)
    out = [(rotation, origin)]
    for i, link in enumerate(dh_table()):
        r = _dh_rotation(q[i], link["alpha"])
        c, s = ca.cos(q[i]), ca.sin(q[i])
        p = ca.vertcat(link["a"] * c, link["a"] * s, link["d"])
        origin = origin + ca.mtimes(rotation, p)
        rotation = ca.mtimes(rotation, r)
        out.append((rotation, origin))
    return out


def rnea(q, qd, qdd):
    """Joint torques τ = M(q)q̈ + C(q, q̇)q̇ + g(q), standard-DH Newton–Euler."""
    links = dh_table()
    n = len(links)
    z0 = ca.DM([0.0, 0.0, 1.0])
    w, wd, vd = ca.SX.zeros(3), ca.SX.zeros(3), ca.DM(-GRAVITY)
    rotations, pstars, forces, moments = [], [], [], []
    for i, link in enumerate(links):
        r = _dh_rotation(q[i], link["alpha"])
        rt = r.T
        pstar = ca.DM([link["a"], link["d"] * np.sin(link["alpha"]), link["d"] * np.cos(link["alpha"])])
        wd = ca.mtimes(rt, wd + z0 * qdd[i] + ca.cross(w, z0 * qd[i]))
        w = ca.mtimes(rt, w + z0 * qd[i])
        vd = ca.cross(wd, pstar) + ca.cross(w, ca.cross(w, pstar)) + ca.mtimes(rt, vd)
        com = ca.DM(link["r"])
        inertia = ca.DM(np.array(link["I"], float))
        vcd = ca.cross(wd, com) + ca.cross(w, ca.cross(w, com)) + vd
        forces.append(link["m"] * vcd)
        moments.append(ca.mtimes(inertia, wd) + ca.cross(w, ca.mtimes(inertia, w)))
        rotations.append(r)
        pstars.append(pstar)
    f, nn = ca.SX.zeros(3), ca.SX.zeros(3)
    tau = []
    for i in reversed(range(n)):
        r = rotations[i + 1] if i + 1 < n else ca.SX.eye(3)
        pstar, com = pstars[i], ca.DM(links[i]["r"])
        nn = ca.mtimes(r, nn + ca.cross(ca.mtimes(r.T, pstar), f)) + ca.cross(pstar + com, forces[i]) + moments[i]
        f = ca.mtimes(r, f) + forces[i]
        tau.append(ca.dot(nn, ca.mtimes(rotations[i].T, z0)))
    return ca.vertcat(*reversed(tau))


def rnea_function() -> ca.Function:
    q, qd, qdd = ca.SX.sym("q", 6), ca.SX.sym("qd", 6), ca.SX.sym("qdd", 6)
    return ca.Function("rnea", [q, qd, qdd], [rnea(q, qd, qdd)])


def verify_against_pinocchio(states=200, seed=0, tolerance=1e-9) -> float:
    """Largest |τ_casadi − τ_pinocchio| (N·m) at random states; raises above `tolerance`."""
    import pinocchio as pin

    from .puma import pinocchio_model

    model = pinocchio_model()
    data = model.createData()
    f = rnea_function()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(states):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-5, 5, 6), rng.uniform(-50, 50, 6)
        a = np.asarray(f(q, qd, qdd)).ravel()
        b = pin.rnea(model, data, q, qd, qdd)
        worst = max(worst, float(np.abs(a - b).max()))
    if worst > tolerance:
        raise AssertionError(f"casadi RNEA differs from Pinocchio by {worst:.3g} N·m > {tolerance}")
    return worst


def verify_frames_against_pinocchio(states=50, seed=1, tolerance=1e-12) -> float:
    """Largest frame origin difference (m) between the casadi DH chain and Pinocchio."""
    from .puma import Kinematics

    kin = Kinematics()
    q_sym = ca.SX.sym("q", 6)
    f = ca.Function("origins", [q_sym], [ca.horzcat(*[o for _, o in frames(q_sym)])])
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(states):
        q = rng.uniform(-np.pi, np.pi, 6)
        a = np.asarray(f(q))
        b = np.column_stack([fr.translation for fr in kin.frames(q)])
        worst = max(worst, float(np.abs(a - b).max()))
    if worst > tolerance:
        raise AssertionError(f"casadi frames differ from Pinocchio by {worst:.3g} m")
    return worst


def _clamp01(x):
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def point_segment_sq(p, a, b):
    """Squared distance from point p to segment ab (b ≠ a)."""
    d = b - a
    t = _clamp01(ca.dot(p - a, d) / ca.dot(d, d))
    e = a + t * d - p
    return ca.dot(e, e)


def segment_segment_sq(p1, q1, p2, q2):
    """Squared distance between segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection §5.1.9)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = ca.dot(d1, d1), ca.dot(d2, d2), ca.dot(d2, r)
    c, b = ca.dot(d1, r), ca.dot(d1, d2)
    denom = a * e - b * b
    s = ca.if_else(denom > 1e-12 * a * e, _clamp01((b * f - c * e) / ca.fmax(denom, 1e-300)), 0.0)
    t = (b * s + f) / e
    s = ca.if_else(t < 0, _clamp01(-c / a), ca.if_else(t > 1, _clamp01((b - c) / a), s))
    t = _clamp01(t)
    g = p1 + d1 * s - (p2 + d2 * t)
    return ca.dot(g, g)


def point_rectangle_sq(p, corner, e1, e2):
    """Squared distance from p to the rectangle corner + u·e1 + v·e2, u, v ∈ [0, 1] (e1 ⟂ e2)."""
    u = _clamp01(ca.dot(p - corner, e1) / float(e1 @ e1))
    v = _clamp01(ca.dot(p - corner, e2) / float(e2 @ e2))
    g = corner + u * e1 + v * e2 - p
    return ca.dot(g, g)


def clearance_terms(a, b, radius, obstacle) -> list:
    """Lower bounds of the clearance between capsule (a, b, radius) and `obstacle`.

    Returns (squared core distance, required core distance) pairs; the
    clearance is ≥ x exactly when every squared distance is ≥ (required + x − …)².
    Each pair says: squared distance ≥ (radius + obstacle radius + margin)².
    For a plate the minimum over its edges and the end points' projections
    is the distance to the rectangle unless the segment pierces it, which a
    continuous motion can reach only through one of these terms being zero.
    """
    kind = obstacle["kind"]
    if kind == "sphere":
        c = ca.DM(obstacle["center"])
        return [(point_segment_sq(c, a, b), radius + obstacle["radius"])]
    if kind in ("cylinder", "capsule"):
        p, q = ca.DM(obstacle["from"]), ca.DM(obstacle["to"])
        return [(segment_segment_sq(a, b, p, q), radius + obstacle["radius"])]
    if kind == "plate":
        p1, p2, p3 = (np.asarray(v, float) for v in obstacle["vertices"])
        e1, e2 = p2 - p1, p3 - p1
        if abs(e1 @ e2) > 1e-9 * np.linalg.norm(e1) * np.linalg.norm(e2):
            raise ValueError("the collocation handles rectangular plates only")
        corners = [p1, p1 + e1, p1 + e1 + e2, p1 + e2]
        need = radius + obstacle["half_thickness"]
        terms = [(point_rectangle_sq(a, ca.DM(p1), e1, e2), need), (point_rectangle_sq(b, ca.DM(p1), e1, e2), need)]
        for k in range(4):
            terms.append((segment_segment_sq(a, b, ca.DM(corners[k]), ca.DM(corners[(k + 1) % 4])), need))
        return terms
    raise ValueError(f"obstacle kind '{kind}' is not handled by the collocation")


def clearance_function(capsules, obstacles, margin) -> tuple[ca.Function, list[str]]:
    """g(q) ≥ 0 ⇔ every moving capsule keeps `margin` from every obstacle.

    Each row is (d² − need²) / need with `need = r_capsule + r_obstacle + margin`,
    a smooth, well-scaled stand-in for the clearance (same sign, same zero).
    Capsules on the base (body 0) do not move and are left out (the caller
    checks them once).
    """
    q = ca.SX.sym("q", 6)
    fr = frames(q)
    rows, names = [], []
    for c in capsules:
        if int(c["link"]) == 0:
            continue
        rotation, origin = fr[int(c["link"])]
        a = origin + ca.mtimes(rotation, ca.DM(c["from"]))
        b = origin + ca.mtimes(rotation, ca.DM(c["to"]))
        for j, o in enumerate(obstacles):
            for sq, need in clearance_terms(a, b, c["radius"], o):
                need = need + margin
                rows.append((sq - need * need) / need)
                names.append(f"{c['name']} vs obstacle {j}")
    return ca.Function("clearance", [q], [ca.vertcat(*rows) if rows else ca.SX.zeros(0)]), names
