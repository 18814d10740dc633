"""Plots of adjconf results (matplotlib is imported inside each function).

Adjacent-configuration plans (seed 001 figures 10–12): ``plan_joints``
(positions, velocities, accelerations, torques against time, of the
rest-to-rest chain or the smoothed trajectory), ``plan_grid`` (the grid in 3D
with reached nodes, obstacles and the path) and ``plan_figures`` (all,
optionally saved).

Centre-of-mass space (seed 000 figures): ``cm_maps`` (figs. 5–6),
``cm_paths`` (figs. 7, 8, 11), ``cm_joints`` (figs. 9–10),
``cm_accelerations`` (fig. 12), ``cm_torques`` (figs. 13–14).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "plan_joints",
    "plan_grid",
    "plan_figures",
    "cm_maps",
    "cm_paths",
    "cm_joints",
    "cm_accelerations",
    "cm_torques",
]

_UP = "tab:blue"
_DOWN = "tab:red"
_STRATEGY_STYLE = {
    "inner": dict(color="tab:green", ls="--"),
    "outer": dict(color="tab:purple", ls="-"),
    "elbow-up": dict(color="tab:olive", ls="-."),
    "elbow-down": dict(color="tab:brown", ls=":"),
}


def _pyplot():
    import matplotlib.pyplot as plt

    return plt


def _feasible(result):
    return [s for s in result.strategies if s.feasible and len(s.t)]


def cm_maps(result, ax=None):
    """The CM annulus with its inner and outer boundary circles and the
    elbow-up and elbow-down images of the obstacles, the start CM ``A`` and
    the goal CM points. Returns the axes."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 6.5))
    from matplotlib.patches import Patch

    x, y = result.maps["x"], result.maps["y"]
    for name, color in (("elbow-down", _DOWN), ("elbow-up", _UP)):
        field = np.asarray(result.maps[name])
        inside = np.where(np.isnan(field), np.nan, (field < 0).astype(float))
        ax.contourf(x, y, inside, levels=[0.5, 1.5], colors=[color], alpha=0.35)
        ax.contour(x, y, np.nan_to_num(field, nan=1.0), levels=[0.0], colors=[color], linewidths=0.8)
    phi = np.linspace(0, 2 * np.pi, 400)
    for r, label in ((result.space["inner_radius"], "inner"), (result.space["outer_radius"], "outer")):
        ax.plot(r * np.cos(phi), r * np.sin(phi), "k-", lw=1.2)
        ax.annotate(f"{label} boundary", (r * np.cos(2.4), r * np.sin(2.4)), fontsize=8,
                    xytext=(4, 4), textcoords="offset points")
    a = result.start_cm
    ax.plot(*a, "ko", ms=7)
    ax.annotate("A (start)", a, xytext=(6, -10), textcoords="offset points", fontsize=9)
    for name, marker in (("elbow-up", "s"), ("elbow-down", "v")):
        g = result.goal[name]["cm"]
        free = result.goal[name]["clearance"] >= -1e-9
        ax.plot(*g, marker, mec="k", mfc=(_UP if name == "elbow-up" else _DOWN) if free else "none", ms=8)
        ax.annotate(f"E {name}" + ("" if free else " (collides)"), g, xytext=(6, 4),
                    textcoords="offset points", fontsize=8)
    ax.legend(handles=[Patch(color=_UP, alpha=0.35, label="elbow-up image"),
                       Patch(color=_DOWN, alpha=0.35, label="elbow-down image")],
              loc="lower left", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("CM x [m]")
    ax.set_ylabel("CM y [m]")
    ax.set_title("CM space and obstacle images")
    ax.grid(alpha=0.3)
    return ax


def cm_paths(result, ax=None, zoom=True):
    """The feasible strategies' CM paths over both maps; elbow-up sections
    solid, elbow-down sections dotted, boundary points ``C`` and via points
    ``B`` marked. Returns the axes."""
    plt = _pyplot()
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 7))
    cm_maps(result, ax=ax)
    pts = [np.asarray(result.start_cm)]
    for s in _feasible(result):
        style = _STRATEGY_STYLE.get(s.name, {})
        color = style.get("color", "k")
        for up, ls in ((True, "-"), (False, ":")):
            xy = np.where(s.elbow_up[:, None] == up, s.cm, np.nan)
            ax.plot(xy[:, 0], xy[:, 1], ls=ls, color=color, lw=2,
                    label=f"{s.name}: {s.peak_force:.1f} N ({'elbow-up' if up else 'elbow-down'})")
        if s.switch_point is not None:
            ax.plot(*s.switch_point, "D", color=color, mec="k", ms=7)
            ax.annotate(f"C ({s.name})", s.switch_point, xytext=(6, -12), textcoords="offset points",
                        fontsize=8, color=color)
        for v in s.via_points:
            ax.plot(*v["position"], "x", color=color, ms=7, mew=2)
        pts.append(s.cm)
    if zoom and len(pts) > 1:
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = 0.4
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.legend(loc="best", fontsize=7)
    ax.set_title("CM paths (solid: elbow-up, dotted: elbow-down)")
    return ax


def _time_figure(result, rows, what, units, title):
    plt = _pyplot()
    strategies = _feasible(result)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 2.8 * rows), sharex=True, squeeze=False)
    for j in range(rows):
        ax = axes[j, 0]
        for s in strategies:
            style = _STRATEGY_STYLE.get(s.name, {})
            ax.plot(s.t, what(s)[:, j], label=s.name, color=style.get("color"), ls=style.get("ls", "-"))
            if s.switch is not None:
                ax.axvline(s.switch["time"], color=style.get("color"), lw=0.8, alpha=0.6)
        ax.set_ylabel(units[j])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def cm_joints(result):
    """Joint positions and velocities over time (seed figs. 9–10); the
    vertical lines mark the boundary crossing. Returns the figure."""
    plt = _pyplot()
    strategies = _feasible(result)
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for s in strategies:
        style = _STRATEGY_STYLE.get(s.name, {})
        for j in range(2):
            axes[0, j].plot(s.t, s.q[:, j], label=s.name, color=style.get("color"), ls=style.get("ls", "-"))
            axes[1, j].plot(s.t, s.qd[:, j], label=s.name, color=style.get("color"), ls=style.get("ls", "-"))
            if s.switch is not None:
                for i in range(2):
                    axes[i, j].axvline(s.switch["time"], color=style.get("color"), lw=0.8, alpha=0.6)
    for j in range(2):
        axes[0, j].set_title(f"joint {j + 1}")
        axes[0, j].set_ylabel("angle [rad]")
        axes[1, j].set_ylabel("velocity [rad/s]")
        axes[1, j].set_xlabel("time [s]")
        for i in range(2):
            axes[i, j].grid(alpha=0.3)
            axes[i, j].legend(fontsize=8)
    fig.suptitle("Joint positions and velocities (vertical line: boundary crossing)")
    fig.tight_layout()
    return fig


def cm_accelerations(result):
    """CM accelerations (x, y) and their magnitude over time (seed fig.
    12). Returns the figure."""
    plt = _pyplot()
    strategies = _feasible(result)
    fig, axes = plt.subplots(len(strategies) or 1, 1, figsize=(8, 3 * max(1, len(strategies))),
                             sharex=True, squeeze=False)
    for ax, s in zip(axes[:, 0], strategies):
        ax.step(s.t, s.cm_acceleration[:, 0], where="post", label="CM x acc")
        ax.step(s.t, s.cm_acceleration[:, 1], where="post", label="CM y acc", ls="--")
        ax.plot(s.t, np.hypot(s.cm_acceleration[:, 0], s.cm_acceleration[:, 1]), "k:", label="|acc|")
        ax.axhline(s.peak_acceleration, color="0.5", lw=0.8)
        ax.set_ylabel("[m/s²]")
        ax.set_title(f"{s.name}: peak {s.peak_acceleration:.1f} m/s², base force {s.peak_force:.1f} N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def cm_torques(result):
    """Joint torques by inverse dynamics for each strategy (seed figs.
    13–14). Returns the figure."""
    return _time_figure(result, 2, lambda s: s.tau, ["joint 1 torque [N·m]", "joint 2 torque [N·m]"],
                        "Joint torques")


# ── Adjacent-configuration plans ──────────────────────────────────────────


def plan_joints(plan, dt=0.002, robot=None, smoothed=False, kind=None):
    """Joint positions, velocities, accelerations and torques along the
    plan's path, one panel each, with the torque limits dashed when
    ``robot`` is given: ``kind="chain"`` (the default) the chain of
    rest-to-rest cubics, ``"smoothed"`` (or ``smoothed=True``) the smoothed
    trajectory (the spline when it is used), ``"fastest"`` the fastest
    trajectory (the smoothed one when it is not used). Thin vertical lines
    mark the path's configurations on the chain and the spline. Returns the
    figure."""
    plt = _pyplot()
    kind = kind or ("smoothed" if smoothed else "chain")
    smoothed = kind == "smoothed"
    traj = plan.trajectory(dt, kind=kind)
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    rows = [("q", "position (rad)"), ("qd", "velocity (rad/s)"), ("qdd", "acceleration (rad/s²)"), ("tau", "torque (N·m)")]
    t = traj["t"]
    for ax, (key, label) in zip(axes, rows):
        values = traj[key]
        for j in range(values.shape[1]):
            line, = ax.plot(t, values[:, j], lw=1.2, label=f"joint {j + 1}")
            if key == "tau" and robot is not None:
                lo, hi = robot.torque_limits[j]
                if np.isfinite(hi) and np.max(np.abs(values[:, j])) > 0.5 * hi:
                    ax.axhline(hi, color=line.get_color(), ls="--", lw=0.8)
                    ax.axhline(lo, color=line.get_color(), ls="--", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    # Mark where the trajectory passes the adjacent configurations.
    knots = {"smoothed": plan.smoothed_knot_times[1:-1], "chain": np.cumsum(plan.path_edge_times)[:-1]}
    for tk in knots.get(kind, ()):
        for ax in axes:
            ax.axvline(tk, color="0.8", lw=0.6, zorder=0)
    axes[0].legend(ncol=min(values.shape[1], 7), fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    r = plan.report
    edges = len(plan.path_edge_times)
    if kind == "fastest":
        title = (f"{plan.name}: fastest, {r['fastest_time']:.3f} s (smoothed {r['smoothed_path_time']:.3f} s, "
                 f"rest-to-rest {r['path_time']:.3f} s)" if r["fastest_used"]
                 else f"{plan.name}: fastest {r['fastest_status']}")
    elif not smoothed:
        title = f"{plan.name}: path time {r['path_time']:.3f} s over {edges} adjacent configurations"
    elif r["smoothing_used"]:
        title = (f"{plan.name}: smoothed, one C² spline through {edges + 1} configurations, "
                 f"{r['smoothed_path_time']:.3f} s (rest-to-rest {r['path_time']:.3f} s)")
    else:
        title = f"{plan.name}: spline {r['smoothing_status']}; rest-to-rest {r['path_time']:.3f} s"
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _rpy_matrix(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll), as in scenario files."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _draw_obstacle(ax, o):
    kind = o["kind"]
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
    if kind == "sphere":
        c, r = np.asarray(o["center"]), o["radius"]
        ax.plot_surface(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v), c[2] + r * np.cos(v),
                        color="tab:red", alpha=0.35, linewidth=0)
    elif kind in ("cylinder", "capsule"):
        a, b, r = np.asarray(o["from"]), np.asarray(o["to"]), o["radius"]
        axis = b - a
        length = np.linalg.norm(axis)
        w = axis / length
        helper = np.array([1.0, 0, 0]) if abs(w[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(w, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(w, e1)
        theta, s = np.mgrid[0 : 2 * np.pi : 16j, 0 : 1 : 2j]
        pts = a[:, None, None] + axis[:, None, None] * s + r * (e1[:, None, None] * np.cos(theta) + e2[:, None, None] * np.sin(theta))
        ax.plot_surface(pts[0], pts[1], pts[2], color="tab:red", alpha=0.35, linewidth=0)
    elif kind == "plate":
        p1, p2, p3 = (np.asarray(v) for v in o["vertices"])
        p4 = p2 + p3 - p1
        quad = np.array([p1, p2, p4, p3, p1])
        ax.plot(quad[:, 0], quad[:, 1], quad[:, 2], color="tab:red", lw=2)
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        ax.add_collection3d(Poly3DCollection([quad[:4]], color="tab:red", alpha=0.3))
    elif kind == "box":
        c, h = np.asarray(o["center"]), np.asarray(o["half_extents"])
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
        rot = _rpy_matrix(o.get("rotation", (0.0, 0.0, 0.0)))
        pts = corners @ rot.T + c
        for i in range(8):
            for j in range(i + 1, 8):
                if np.sum(np.abs(corners[i] - corners[j]) > 1e-12) == 1:
                    ax.plot(*zip(pts[i], pts[j]), color="tab:red", lw=1)


def plan_grid(plan, obstacles=(), ax=None):
    """The workspace grid in 3D: every lattice point, the reached nodes, the
    kept edges, the obstacles and the path of the tracked point."""
    plt = _pyplot()
    if ax is None:
        fig = plt.figure(figsize=(8, 7))
        ax = fig.add_subplot(projection="3d")
    grid = plan.grid_points
    ax.scatter(grid[:, 0], grid[:, 1], grid[:, 2], s=6, color="0.75", label="grid node")
    reached = plan.node_points
    ax.scatter(reached[:, 0], reached[:, 1], reached[:, 2], s=18, color="tab:blue", label="configured node")
    for a, b, _, kind in plan.edges:
        pa, pb = grid[a], grid[b]
        ax.plot(*zip(pa, pb), color="tab:blue" if kind == "attempt" else "0.6", lw=0.5, alpha=0.6)
    for o in obstacles:
        _draw_obstacle(ax, o)
    path = plan.path
    if path:
        pts = grid[path]
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="tab:green", lw=3, label="minimum-time path")
    ax.scatter(*grid[0], s=60, color="k", marker="o", label="start")
    ax.scatter(*grid[-1], s=80, color="k", marker="*", label="goal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    # Equal scales on the three axes, so spheres look round.
    limits = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    ax.set_box_aspect(limits[:, 1] - limits[:, 0])
    r = plan.report
    ax.set_title(f"{plan.name}: {r['nodes_configured']}/{r['nodes']} nodes configured, "
                 f"{r['converged']}/{r['attempts']} attempts converged")
    ax.legend(fontsize=8, loc="upper left")
    return ax.figure


def plan_figures(plan, obstacles=(), robot=None, out_dir=None, dt=0.002):
    """The plan figures: the joints of the rest-to-rest chain, of the
    smoothed trajectory and of the fastest one, and the grid; saved as
    ``joints.png``, ``joints_smoothed.png``, ``joints_fastest.png`` and
    ``grid.png`` in ``out_dir`` when given. Returns ``{name: figure}``."""
    figures = {
        "joints": plan_joints(plan, dt=dt, robot=robot),
        "joints_smoothed": plan_joints(plan, dt=dt, robot=robot, kind="smoothed"),
        "joints_fastest": plan_joints(plan, dt=min(dt, 0.001), robot=robot, kind="fastest"),
        "grid": plan_grid(plan, obstacles=obstacles),
    }
    if out_dir is not None:
        import os

        os.makedirs(out_dir, exist_ok=True)
        for name, fig in figures.items():
            fig.savefig(os.path.join(out_dir, f"{name}.png"), dpi=110)
    return figures
