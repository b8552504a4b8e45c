"""The paper's Figures 3–7, joint velocity/acceleration profiles, arm drawings, GIFs.

Every function builds and returns a matplotlib figure made by
:func:`arm5dof.plot._style.figure` (through pyplot when it is imported, so ``plt.show()``
shows it; nothing is shown or saved unless asked); matplotlib is imported inside the functions so that
``import arm5dof`` stays fast. Revolute joints are drawn in degrees by default
(``degrees=False``: radians), prismatic joints and positions in ``arm.length_unit``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from arm5dof._errors import InputError
from arm5dof.plot._style import (
    FIGSIZE_ANIMATION,
    FIGSIZE_PATH,
    FIGSIZE_PATH_ERROR,
    FIGSIZE_POSE,
    figsize_rows,
    figure,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from arm5dof.arm import Arm
    from arm5dof.paths import PosePath
    from arm5dof.trajectories.trajectory import Trajectory

__all__ = [
    "desired_path",
    "joint_solutions",
    "ik_check",
    "interpolation",
    "tool_trajectory",
    "joint_profiles",
    "arm_pose",
    "animate",
]

_DESIRED = dict(color="0.55", lw=1.2, ls="--", label="desired path")


def _unit(arm: Arm | None, unit: str | None = None) -> str:
    if unit:
        return unit
    if arm is not None and arm.length_unit:
        return arm.length_unit
    return "length unit"


def _joint_scale_labels(
    arm: Arm, degrees: bool, *, suffix: str = "", what: str = ""
) -> tuple[np.ndarray, list[str]]:
    """Per-joint display scale and axis labels such as ``q1 [deg/s]``."""
    unit = _unit(arm)
    scale, labels = [], []
    for i, kind in enumerate(arm.kinds):
        if kind == "R":
            scale.append(180.0 / math.pi if degrees else 1.0)
            u = "deg" if degrees else "rad"
        else:
            scale.append(1.0)
            u = unit
        labels.append(f"{what}{i + 1} [{u}{suffix}]")
    return np.array(scale), labels


def _points3(p: npt.ArrayLike, name: str) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or a.shape[0] < 1:
        raise InputError(f"{name}: expected shape (N, 3) positions, got shape {a.shape}")
    return a


def _joints(arm: Arm, q: npt.ArrayLike, name: str) -> np.ndarray:
    a = np.asarray(q, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != arm.dof:
        raise InputError(
            f"{name}: expected shape (N, {arm.dof}) joint values, got shape {np.shape(q)}"
        )
    return a


def _top_legend(ax: Any) -> None:
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize=8, frameon=False)


def _fmt_q(arm: Arm, q: np.ndarray) -> str:
    unit = _unit(arm)
    parts = [
        f"{math.degrees(v):.3g}°" if k == "R" else f"{v:.3g} {unit}" for k, v in zip(arm.kinds, q)
    ]
    return "q = (" + ", ".join(parts) + ")"


def _axes3d(fig: Figure, pos: Any = 111) -> Any:
    return fig.add_subplot(pos, projection="3d")


def _label3d(ax: Any, unit: str) -> None:
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_zlabel(f"z [{unit}]")
    ax.tick_params(labelsize=8)
    # plain numbers on short paths, no "+1.234e2" offset above the axis
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)


def desired_path(
    path: npt.ArrayLike,
    *,
    unit: str = "mm",
    title: str = "Figure 3: desired spiral trajectory",
) -> Figure:
    """Figure 3: the desired Cartesian path (e.g. :func:`arm5dof.spiral`), in 3-D.

    Args:
        path: ``(N, 3)`` positions.
        unit: length unit for the axis labels.
        title: the axes' title.
    """
    p = _points3(path, "path")
    fig = figure(FIGSIZE_PATH)
    ax = _axes3d(fig)
    ax.plot(p[:, 0], p[:, 1], p[:, 2], "-", color="C0", lw=1.5, label=f"path ({len(p)} points)")
    ax.scatter(*p[0], color="C2", s=30, label="start", depthshade=False)
    ax.scatter(*p[-1], color="C3", s=30, label="end", depthshade=False)
    _label3d(ax, unit)
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8)
    return fig


def joint_solutions(
    arm: Arm,
    q: npt.ArrayLike,
    *,
    degrees: bool = True,
    title: str = "Figure 4: inverse kinematics solution for all joints",
) -> Figure:
    """Figure 4: the IK solution of every joint against the path point index.

    The joint limits are drawn as red lines.

    Args:
        arm: the arm (limits, joint kinds, length unit).
        q: ``(N, n)`` joint values, rad / length unit.
        degrees: show revolute joints in degrees (else radians).
        title: the figure's title.
    """
    qa = _joints(arm, q, "q")
    scale, labels = _joint_scale_labels(arm, degrees, what="q")
    n = arm.dof
    fig = figure(figsize_rows(n))
    axs = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    k = np.arange(1, qa.shape[0] + 1)
    for j, ax in enumerate(axs):
        ax.plot(k, qa[:, j] * scale[j], ".-", ms=3, lw=1, color="C0", label="IK solution")
        for lim, lab in ((arm.lower[j], "joint limits"), (arm.upper[j], None)):
            if np.isfinite(lim):
                ax.axhline(lim * scale[j], color="red", lw=1.2, label=lab)
    return _joint_rows_done(fig, axs, labels, "path point k [-]", title)


def _joint_rows_done(fig: Any, axs: Any, labels: Sequence[str], xlabel: str, title: str) -> Any:
    """Finishes a figure of one row per joint: labels, grids, the legend on top."""
    for ax, label in zip(axs, labels):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    _top_legend(axs[0])
    axs[-1].set_xlabel(xlabel)
    fig.suptitle(title)
    return fig


def ik_check(
    arm: Arm,
    q: npt.ArrayLike,
    desired: npt.ArrayLike,
    *,
    title: str = "Figure 5: inverse kinematics solution (FK) vs desired path",
) -> Figure:
    """Figure 5: FK of the IK solutions over the desired path, with the error per point.

    Args:
        arm: the arm.
        q: ``(N, n)`` IK solutions.
        desired: ``(N, 3)`` desired positions (the IK targets).
        title: the 3-D panel's title.
    """
    qa = _joints(arm, q, "q")
    d = _points3(desired, "desired")
    if d.shape[0] != qa.shape[0]:
        raise InputError(f"desired: expected {qa.shape[0]} points (one per q), got {d.shape[0]}")
    p = np.asarray(arm.position(qa))
    err = np.linalg.norm(p - d, axis=1)
    unit = _unit(arm)
    fig = figure(FIGSIZE_PATH_ERROR)
    gs = fig.add_gridspec(2, 1, height_ratios=[3, 1])
    ax = _axes3d(fig, gs[0])
    ax.plot(d[:, 0], d[:, 1], d[:, 2], **_DESIRED)
    ax.scatter(
        p[:, 0], p[:, 1], p[:, 2], s=8, color="C1", label="FK of IK solutions", depthshade=False
    )
    _label3d(ax, unit)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title)
    ax2 = fig.add_subplot(gs[1])
    ax2.semilogy(np.arange(1, len(err) + 1), np.maximum(err, 1e-16), ".", ms=3, color="C1")
    ax2.set_xlabel("path point k [-]")
    ax2.set_ylabel(f"position error [{unit}]")
    ax2.set_title(f"max {err.max():.2e} {unit}, mean {err.mean():.2e} {unit}", fontsize=9)
    ax2.grid(True, which="both", alpha=0.3)
    ax2.tick_params(labelsize=8)
    return fig


def interpolation(
    arm: Arm,
    trajectory: Trajectory,
    *,
    degrees: bool = True,
    title: str = "Figure 6: cubic spline interpolation in joint trajectories",
) -> Figure:
    """Figure 6: the knots (IK solutions) and the interpolated joint values over time.

    Args:
        arm: the arm.
        trajectory: from :func:`arm5dof.stop_and_go` or :func:`arm5dof.smooth_spline`.
        degrees: show revolute joints in degrees.
        title: the figure's title.
    """
    tr = trajectory
    scale, labels = _joint_scale_labels(arm, degrees, what="q")
    n = arm.dof
    if tr.q.shape[1] != n:
        raise InputError(f"trajectory: has {tr.q.shape[1]} joints, the arm {n}")
    fig = figure(figsize_rows(n))
    axs = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    inner = np.setdiff1d(np.arange(tr.t.size), tr.knot_index)
    for j, ax in enumerate(axs):
        ax.plot(tr.t, tr.q[:, j] * scale[j], "-", lw=0.8, color="C0", label=tr.kind)
        ax.plot(
            tr.t[inner],
            tr.q[inner, j] * scale[j],
            ".",
            ms=2.5,
            color="C0",
            label=f"interpolated ({tr.m - 2} per segment)",
        )
        ax.plot(
            tr.t_knots,
            tr.q_knots[:, j] * scale[j],
            "o",
            ms=3,
            mfc="none",
            color="C3",
            label="knots (IK solutions)",
        )
    return _joint_rows_done(fig, axs, labels, "time t [s]", title)


def _panel(ax: Any, x: np.ndarray, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.tick_params(labelsize=8)
    ax.ticklabel_format(axis="y", useOffset=False)


def _desired_points(desired: npt.ArrayLike | PosePath) -> np.ndarray:
    """``(K, 3)`` points, or the positions of ``(K, 4, 4)`` poses or a pose path."""
    poses = getattr(desired, "poses", None)
    a = np.asarray(poses if poses is not None else desired, dtype=float)
    if a.ndim == 3 and a.shape[1:] == (4, 4):
        a = a[:, :3, 3]
    return _points3(a, "desired")


def tool_trajectory(
    arm: Arm,
    trajectory: Trajectory,
    desired: npt.ArrayLike | PosePath,
    *,
    deviation: npt.ArrayLike | None = None,
    s: npt.ArrayLike | None = None,
    s_label: str = "path parameter s [-]",
    others: Sequence[tuple[str, npt.ArrayLike, npt.ArrayLike]] = (),
    tool_speed: bool = False,
    speed_limit: float | None = None,
    angle_deviation: npt.ArrayLike | None = None,
    title: str = "tool trajectory",
) -> Figure:
    """The tool's path (FK of the trajectory) against the desired one, and below it
    any of: its distance from the path, the tool speed over time with its limit, and
    the orientation error along the path (the paper's Figure 7 is the first two).

    Args:
        arm: the arm.
        trajectory: the interpolated trajectory.
        desired: ``(K, 3)`` points of the desired path (drawn as a line), or
            ``(K, 4, 4)`` poses or a :class:`arm5dof.PosePath` (their positions).
        deviation: ``(M,)`` Cartesian deviation per sample
            (:func:`arm5dof.cartesian_deviation`); if given, a panel shows it over
            time, or over ``s`` if given.
        s: ``(M,)`` path parameter of every sample (x axis of the deviation panels).
        s_label: axis label for ``s``.
        others: more deviation curves for that panel, ``(label, x, deviation)``
            (e.g. after inserting knots), with x in the same units as ``s``.
        tool_speed: a panel of the tool point's speed ``|J(q) qd|`` over time,
            length unit/s (also drawn when ``speed_limit`` is given).
        speed_limit: the tool-speed limit, drawn as a dashed line, length unit/s.
        angle_deviation: ``(M,)`` orientation error per sample, rad (drawn in
            degrees), e.g. the angle from the desired rotation.
        title: the 3-D panel's title.
    """
    tr = trajectory
    d = _desired_points(desired)
    p = np.asarray(arm.position(tr.q))
    unit = _unit(arm)
    dev = None if deviation is None else np.asarray(deviation, dtype=float)
    if dev is not None and dev.shape != (tr.t.size,):
        raise InputError(f"deviation: expected shape ({tr.t.size},), got shape {dev.shape}")
    ang = None if angle_deviation is None else np.asarray(angle_deviation, dtype=float)
    if ang is not None and ang.shape != (tr.t.size,):
        raise InputError(f"angle_deviation: expected shape ({tr.t.size},), got shape {ang.shape}")
    x = tr.t if s is None else np.asarray(s, dtype=float)
    if x.shape != (tr.t.size,):
        raise InputError(f"s: expected shape ({tr.t.size},), got shape {x.shape}")
    xlabel = "time t [s]" if s is None else s_label
    speed = tool_speed or speed_limit is not None
    panels = [
        k for k, on in (("dev", dev is not None), ("speed", speed), ("ang", ang is not None)) if on
    ]
    fig = figure((FIGSIZE_PATH[0], FIGSIZE_PATH[1] + 1.6 * len(panels)) if panels else FIGSIZE_PATH)
    gs = fig.add_gridspec(1 + len(panels), 1, height_ratios=[3] + [1] * len(panels))
    ax = _axes3d(fig, gs[0])
    ax.plot(d[:, 0], d[:, 1], d[:, 2], **_DESIRED)
    ax.plot(p[:, 0], p[:, 1], p[:, 2], "-", lw=0.9, color="C0", label="tool (interpolated)")
    kp = p[tr.knot_index]
    ax.scatter(kp[:, 0], kp[:, 1], kp[:, 2], s=6, color="C3", label="knots", depthshade=False)
    _label3d(ax, unit)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title)
    for row, kind in enumerate(panels, start=1):
        a2 = fig.add_subplot(gs[row])
        if kind == "dev" and dev is not None:
            label = f"{tr.n_segments + 1} knots: max {dev.max():.3g} {unit}"
            a2.plot(x, dev, "-", lw=0.8, color="C0", label=label)
            for k, (lab, xo, do) in enumerate(others):
                a2.plot(np.asarray(xo, float), np.asarray(do, float), "-", lw=0.8,
                        color=f"C{k + 1}", label=lab)  # fmt: skip
            _panel(
                a2, x, xlabel, f"deviation [{unit}]", "distance of the tool from the desired path"
            )
        elif kind == "speed":
            v = np.linalg.norm(
                np.einsum("mij,mj->mi", np.asarray(arm.jacobian(tr.q))[:, :3], tr.qd), axis=1
            )
            a2.plot(
                tr.t, v, "-", lw=0.8, color="C0", label=f"tool speed: max {v.max():.3g} {unit}/s"
            )
            if speed_limit is not None:
                a2.axhline(
                    speed_limit,
                    ls="--",
                    lw=0.8,
                    color="C3",
                    label=f"limit {speed_limit:g} {unit}/s",
                )
            _panel(a2, tr.t, "time t [s]", f"speed [{unit}/s]", "tool speed")
        elif ang is not None:
            a2.plot(x, np.degrees(ang), "-", lw=0.8, color="C0",
                    label=f"max {np.degrees(ang.max()):.3g} deg")  # fmt: skip
            _panel(a2, x, xlabel, "angle [deg]", "orientation error along the path")
        a2.legend(loc="upper right", fontsize=7)
    return fig


def _profile_curves(tr: Trajectory, per_segment: int) -> tuple[np.ndarray, ...]:
    tk = tr.t_knots
    u = np.linspace(0.0, 1.0, per_segment + 1)
    h = np.diff(tk)[:, None]
    t = tk[:-1, None] + h * u
    t = np.clip(t, tk[:-1, None] + 1e-9 * h, tk[1:, None] - 1e-9 * h)
    # One NaN between segments breaks the line at acceleration jumps.
    tt = np.concatenate([t, np.full((t.shape[0], 1), np.nan)], axis=1).ravel()
    ev = np.where(np.isnan(tt), tk[0], tt)
    out = [tr.poly.derivative(k)(ev) for k in (1, 2, 3)]
    for o in out:
        o[np.isnan(tt)] = np.nan
    return (tt - tk[0], *out)


#: Colours of overlaid trajectories: the default cycle without red, which marks limits.
_TRACE_COLORS = tuple(f"C{i}" for i in (0, 1, 2, 4, 5, 6, 7, 8, 9))

#: A trajectory that stops at every knot, with segments narrower than this on the page
#: (inches, ~1 mm), is drawn as its range within each segment: as lines, its velocity
#: rising and falling and its acceleration ramping from +a to -a in every segment fill a
#: solid band with no readable shape. Smooth curves stay lines at any density.
_NARROWEST_SEGMENT = 0.04


def _as_bands(trajectories: Sequence[Trajectory], panel_width: float) -> list[bool]:
    """Which trajectories :func:`joint_profiles` draws as per-segment ranges."""
    inch_per_s = panel_width / max(tr.duration for tr in trajectories)
    return [
        np.median(np.diff(tr.t_knots)) * inch_per_s < _NARROWEST_SEGMENT and _stops(tr)
        for tr in trajectories
    ]


def _stops(tr: Trajectory) -> bool:
    """Whether every joint is at rest at every knot (stop-and-go)."""
    qd = np.abs(tr.poly.derivative(1)(tr.t_knots))
    return bool(np.all(qd <= 1e-9 * (1.0 + np.abs(tr.peak_qd))))


def _draw_profile(
    ax: Any, tr: Trajectory, tt: np.ndarray, val: np.ndarray, band: bool, **style: Any
) -> None:
    """One joint's curve ``val`` (NaN between segments, as :func:`_profile_curves`):
    a line, or with ``band`` the range of every segment, a step band (exact peaks of
    the dense samples, so limits touched still show)."""
    if not band:
        ax.plot(tt, val, "-", lw=0.8, **style)
        return
    per = val.reshape(tr.n_segments, -1)[:, :-1]  # drop each segment's NaN separator
    x = np.repeat(tr.t_knots - tr.t_knots[0], 2)[1:-1]
    lo, hi = (np.repeat(f(per, axis=1), 2) for f in (np.min, np.max))
    ax.fill_between(x, lo, hi, lw=0, **style)


def joint_profiles(
    arm: Arm,
    *trajectories: Trajectory,
    degrees: bool = True,
    vmax: npt.ArrayLike | None = None,
    amax: npt.ArrayLike | None = None,
    per_segment: int = 24,
    title: str | None = None,
    jerk: bool = False,
    jmax: npt.ArrayLike | None = None,
) -> Figure:
    """Joint velocity (left) and acceleration (right) over time, one row per joint.

    With ``jerk=True`` (or ``jmax=`` given) a third column shows the jerk, with the
    limits ``jmax`` (per s^3); it is drawn inside the segments only, so the jumps of
    acceleration at stop-and-go knots or on a time-optimal grid do not show as spikes.

    Several trajectories (e.g. stop-and-go cubic and C² spline through the same knots)
    are overlaid in different colours, each starting at t = 0, with its execution time
    in the legend. The curves are evaluated densely from each trajectory's polynomial
    (``per_segment`` points per segment), so acceleration jumps at stop-and-go knots
    show. Limits, if given, are drawn red.

    Args:
        arm: the arm (joint kinds, length unit).
        *trajectories: one or more :class:`arm5dof.Trajectory` objects.
        degrees: show revolute joints in degrees (else radians).
        vmax: velocity limits, a number or ``(n,)`` (rad/s, length unit/s).
        amax: acceleration limits, a number or ``(n,)`` (per s^2).
        per_segment: evaluation points per segment.
        title: the figure's title; default names what is drawn.
        jerk: add the jerk column.
        jmax: jerk limits, a number or ``(n,)`` (per s^3); implies ``jerk``.
    """
    if not trajectories:
        raise InputError("joint_profiles: give at least one trajectory")
    n = arm.dof
    for tr in trajectories:
        if tr.q.shape[1] != n:
            raise InputError(f"trajectory: has {tr.q.shape[1]} joints, the arm {n}")
    sv, lv = _joint_scale_labels(arm, degrees, suffix="/s", what="q̇")
    sa, la = _joint_scale_labels(arm, degrees, suffix="/s²", what="q̈")
    curves = [_profile_curves(tr, per_segment) for tr in trajectories]
    lim_v = None if vmax is None else np.broadcast_to(np.asarray(vmax, float), (n,))
    lim_a = None if amax is None else np.broadcast_to(np.asarray(amax, float), (n,))
    columns = [(sv, lv, lim_v), (sa, la, lim_a)]
    if jerk or jmax is not None:
        sj, lj = _joint_scale_labels(arm, degrees, suffix="/s³", what="q⃛")
        lim_j = None if jmax is None else np.broadcast_to(np.asarray(jmax, float), (n,))
        columns.append((sj, lj, lim_j))
    fig = figure(figsize_rows(n, width=4.5 * len(columns), extra=1.2))
    axs = fig.subplots(n, len(columns), sharex=True, squeeze=False)
    bands = _as_bands(trajectories, 0.85 * 4.5)  # a panel: 85 % of its column
    for j in range(n):
        for col, (s, lab, lim) in enumerate(columns):
            ax = axs[j, col]
            for k, (tr, (tt, *values)) in enumerate(zip(trajectories, curves)):
                _draw_profile(
                    ax,
                    tr,
                    tt,
                    values[col][:, j] * s[j],
                    bands[k],
                    color=_TRACE_COLORS[k % len(_TRACE_COLORS)],
                    alpha=(0.9 if k else 0.7) if not bands[k] else 0.45,
                    label=f"{tr.kind} ({tr.duration:.3g} s)",
                )
            if lim is not None and np.isfinite(lim[j]):
                ax.axhline(lim[j] * s[j], color="red", lw=1, label="limit")
                ax.axhline(-lim[j] * s[j], color="red", lw=1)
            ax.set_ylabel(lab[j])
            ax.grid(True, alpha=0.3)
            ax.tick_params(labelsize=8)
    for ax in axs[-1]:
        ax.set_xlabel("time t [s]")
    if title is None:
        what = (
            "velocity, acceleration and jerk" if len(columns) == 3 else "velocity and acceleration"
        )
        title = f"Joint {what}" + (f": {trajectories[0].kind}" if len(trajectories) == 1 else "")
        if any(bands):
            title += "\n(shaded: the range within each segment, too short to draw)"
    handles, labels = axs[0, 0].get_legend_handles_labels()
    # the title heads the legend, above the axes (matplotlib >= 3.7: constrained layout
    # does not stack a suptitle and an outside legend); older: suptitle, legend top right
    try:
        fig.legend(
            handles, labels, loc="outside upper center", ncol=3, fontsize=8, frameon=False,
            title=title, title_fontsize=12,
        )  # fmt: skip
    except ValueError:
        fig.suptitle(title)
        axs[0, -1].legend(
            handles, labels, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=4, fontsize=8,
            frameon=False,
        )  # fmt: skip
    return fig


def _tool_key() -> Any:
    """The legend's key to the tool points, stars in each configuration's colour."""
    from matplotlib.lines import Line2D

    return Line2D([], [], ls="none", marker="*", ms=8, color="0.35")


def _draw_arm(ax: Any, frames: np.ndarray, color: Any, label: str | None) -> list[Any]:
    o = frames[:, :3, 3]
    (line,) = ax.plot(o[:, 0], o[:, 1], o[:, 2], "-o", color=color, lw=2, ms=3.5, label=label)
    tip = ax.scatter(*o[-1], color=color, marker="*", s=60, depthshade=False)
    return [line, tip]


def arm_pose(
    arm: Arm,
    q: npt.ArrayLike,
    *,
    path: npt.ArrayLike | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """A drawing of the arm: straight links between the frame origins of ``arm.fk_frames``.

    Args:
        arm: the arm.
        q: ``(n,)`` or ``(K, n)`` configurations, each drawn in its own colour.
        path: optional ``(N, 3)`` path drawn as a dashed line.
        labels: legend entry per configuration (default: the joint values).
        title: the axes' title; default the arm's name.
    """
    qa = _joints(arm, q, "q")
    frames = np.asarray(arm.fk_frames(qa))
    unit = _unit(arm)
    fig = figure(FIGSIZE_POSE)
    ax = _axes3d(fig)
    if path is not None:
        p = _points3(path, "path")
        ax.plot(p[:, 0], p[:, 1], p[:, 2], **_DESIRED)
    if labels is not None and len(labels) != qa.shape[0]:
        raise InputError(f"labels: expected {qa.shape[0]} labels, got {len(labels)}")
    b = frames[0, 0, :3, 3]
    ax.scatter(*b, color="k", marker="s", s=30, label="base (frame 0)", depthshade=False)
    for k in range(qa.shape[0]):
        lab = labels[k] if labels is not None else _fmt_q(arm, qa[k])
        _draw_arm(ax, frames[k], f"C{k % 10}", lab)
    allp = frames[:, :, :3, 3].reshape(-1, 3)
    if path is not None:
        allp = np.concatenate([allp, p])
    _equal_box(ax, allp)
    _label3d(ax, unit)
    handles, names = ax.get_legend_handles_labels()
    handles.append(_tool_key())
    names.append("tool point (last frame)")
    ax.legend(handles, names, loc="upper left", fontsize=7)
    ax.set_title(title or f"{arm.name or 'arm'}: links between frame origins")
    return fig


def _equal_box(ax: Any, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c = 0.5 * (lo + hi)
    r = 0.5 * max(float(np.max(hi - lo)), 1e-9) * 1.05
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1))


def animate(
    arm: Arm,
    q: npt.ArrayLike,
    out: str | os.PathLike[str] | None = None,
    *,
    path: npt.ArrayLike | None = None,
    fps: int = 20,
    max_frames: int = 60,
    dpi: int = 72,
) -> Figure:
    """Animates the arm along ``q``, optionally saving a GIF.

    At most ``max_frames`` configurations are drawn (evenly picked); the tool's trace
    grows as the arm moves. With ``out`` the animation is written with matplotlib's
    ``PillowWriter`` (Pillow ships with matplotlib).

    Args:
        arm: the arm.
        q: ``(K, n)`` configurations, in order.
        out: the GIF file to write; ``None``: write nothing.
        path: optional ``(N, 3)`` path drawn as a dashed line.
        fps: frames per second.
        max_frames: the most configurations drawn.
        dpi: resolution of the GIF.

    Returns:
        The figure; the animation object is kept as ``fig.animation``.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    qa = _joints(arm, q, "q")
    if qa.shape[0] > max_frames:
        qa = qa[np.linspace(0, qa.shape[0] - 1, max_frames).round().astype(int)]
    frames = np.asarray(arm.fk_frames(qa))
    o = frames[:, :, :3, 3]
    tool = o[:, -1]
    unit = _unit(arm)
    fig = figure(FIGSIZE_ANIMATION)
    ax = _axes3d(fig)
    allp = o.reshape(-1, 3)
    if path is not None:
        p = _points3(path, "path")
        ax.plot(p[:, 0], p[:, 1], p[:, 2], **_DESIRED)
        allp = np.concatenate([allp, p])
    _equal_box(ax, allp)
    _label3d(ax, unit)
    (links,) = ax.plot([], [], [], "-o", color="C0", lw=2, ms=3.5, label="arm")
    (trace,) = ax.plot([], [], [], "-", color="C3", lw=1, label="tool trace")
    ax.legend(loc="upper left", fontsize=7)
    ax.set_title(arm.name or "arm")

    def update(i: int) -> tuple[Any, ...]:
        links.set_data_3d(o[i, :, 0], o[i, :, 1], o[i, :, 2])
        trace.set_data_3d(tool[: i + 1, 0], tool[: i + 1, 1], tool[: i + 1, 2])
        return links, trace

    anim = FuncAnimation(fig, update, frames=qa.shape[0], interval=1000 / fps, blit=False)
    if out is not None:
        anim.save(os.fspath(out), writer=PillowWriter(fps=fps), dpi=dpi)
    fig.animation = anim
    return fig
