"""Plots of adjconf results (matplotlib is imported inside each function).

Centre-of-mass space (seed 000 figures): ``cm_maps`` (figs. 5–6),
``cm_paths`` (figs. 7, 8, 11), ``cm_joints`` (figs. 9–10),
``cm_accelerations`` (fig. 12), ``cm_torques`` (figs. 13–14).
"""

from __future__ import annotations

import numpy as np

__all__ = ["cm_maps", "cm_paths", "cm_joints", "cm_accelerations", "cm_torques"]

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
