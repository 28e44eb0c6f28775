"""PNG figures of a mission (matplotlib, Agg) and a one-page mission report.

What a glider engineer looks for first: the path to scale with the target, the proximity
cylinder (3D), the closest approach and the surfacing point; the mission-state and
glide-mode timeline with the events (turn, cylinder entry / target reached, closest
approach, surfaced) marked on every time axis; commanded values (ξ_d, r_Pd, m_bd, ψ_d,
dashed) over the measured ones; the depth band (d_min dashed, d_max dash-dotted). Angles
that are identically zero in a vertical-plane run (ψ, φ, r_P2) are not drawn; time axes
are in hours past three hours; a bag without a COMPLETE status says INCOMPLETE on every
figure. :func:`figures` builds them, :func:`plot_all` writes them (each through a
temporary file renamed into place).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from glider_ros.atomic import atomic_open
from glider_ros.bag.analysis import (
    MODE_NAMES,
    STATE_NAMES,
    MissionSeries,
    depth_bounds,
    energy_from_custom_data,
    is_planar,
    mission_metrics,
)

_MODE_COLORS = {0: '#bdbdbd', 1: '#9ecae1', 2: '#fdae6b', 3: '#a1d99b', 4: '#bcbddc',
                5: '#fee391'}
_STATE_COLORS = {0: '#d9d9d9', 1: '#c6dbef', 2: '#c7e9c0', 3: '#fcbba1'}
_MODE_TURN, _STATE_SURFACING = 4, 2
_HOURS_AFTER = 3 * 3600.0  # s: longer time axes are drawn in hours
_D_MIN_STYLE = {'color': 'tab:blue', 'ls': '--', 'lw': 1.0}
_D_MAX_STYLE = {'color': 'tab:red', 'ls': '-.', 'lw': 1.0}
_CMD = {'ls': '--', 'lw': 1.2, 'drawstyle': 'steps-post'}  # commanded values
_DPI = 110

Event = tuple[float, str]


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG through a temporary file renamed into place (never through a
    link at ``path``)."""
    with atomic_open(path, 'wb') as stream:
        fig.savefig(stream, format='png', dpi=_DPI)
    plt.close(fig)
    return path


def _time_unit(s: MissionSeries) -> tuple[float, str]:
    """Seconds per unit and the unit of the time axes: hours for a long mission."""
    span = float(s.t[-1] - s.t[0]) if len(s.t) else 0.0
    return (3600.0, 'h') if span > _HOURS_AFTER else (1.0, 's')


def _stopped_text(s: MissionSeries) -> str | None:
    """How the mission runner stopped the run before the guidance completed the mission
    (``custom_data`` ``stopped_by``): the outcome that made, e.g. ``aborted (cancelled):
    interrupted``; None if it did not."""
    stopped_by = s.custom_data.get('stopped_by')
    if stopped_by is None:
        return None
    return f'{s.outcome.name.lower()} ({s.outcome_reason.name.lower()}): {stopped_by}'


def _mark_incomplete(fig: Figure, s: MissionSeries) -> None:
    """Title a figure of a mission that did not complete: the outcome and what stopped the
    run, or INCOMPLETE for a bag that just ends before the guidance's COMPLETE status."""
    stopped = _stopped_text(s)
    if stopped is not None or s.t_complete is None:
        head = stopped or 'INCOMPLETE: no COMPLETE status in the bag'
        fig.suptitle(f'{head} (it ends at t = {s.t[-1]:.0f} s)', color='red',
                     fontweight='bold')


def _first(times: np.ndarray, where: np.ndarray) -> float | None:
    hits = np.flatnonzero(where)
    return float(times[hits[0]]) if hits.size else None


def events(s: MissionSeries, metrics: dict[str, Any]) -> list[Event]:
    """(time s, label) of the mission events, in time order: the turn, cylinder entry (3D)
    or target reached (2D), the closest approach and the surfacing. Times come from the
    metrics when they carry them, else from the set-point modes and the guidance states."""
    planar = is_planar(s)
    # a waypoint mission's turn_time_s is the slowest corner's duration, not a time: its
    # first "turn complete" event is marked instead (the mark stood at t = turn_time_s)
    turn = metrics.get('turn_complete_time_s' if 'waypoints' in metrics else 'turn_time_s')
    if turn is None:
        turn = _first(s.t_mode, s.mode == _MODE_TURN)
    surfacing = _first(s.t_state, s.state == _STATE_SURFACING)
    reached = metrics.get('target_reached_time_s' if planar else 'cylinder_entry_time_s')
    out: list[Event] = []
    if turn is not None:
        out.append((float(turn), 'turn'))
    if reached is not None or surfacing is not None:
        out.append((float(reached if reached is not None else surfacing),
                    'target reached' if planar else 'cylinder entry'))
    if metrics.get('closest_approach_time_s') is not None:
        out.append((float(metrics['closest_approach_time_s']), 'closest approach'))
    if metrics.get('mission_time_s') is not None:
        out.append((float(metrics['mission_time_s']), 'surfaced'))
    merged: list[Event] = []  # events closer than 1 % of the mission: one mark
    near = 0.01 * float(s.t[-1] - s.t[0]) if len(s.t) else 0.0
    for t, label in sorted(out):
        if merged and t - merged[-1][0] <= near:
            merged[-1] = (merged[-1][0], f'{merged[-1][1]} / {label}')
        else:
            merged.append((t, label))
    return merged


def _event_lines(ax: Axes, evts: Sequence[Event], scale: float, labels: bool = False) -> None:
    for t, label in evts:
        ax.axvline(t / scale, color='k', ls=':', lw=0.9)
        if labels:
            ax.annotate(label, (t / scale, 1.0), xycoords=('data', 'axes fraction'),
                        xytext=(2, 2), textcoords='offset points', rotation=90,
                        fontsize=7, va='bottom')


def _runs(t: np.ndarray, values: np.ndarray, t_end: float) -> list[tuple[float, float, int]]:
    """(start, length, value) of each run of equal consecutive values."""
    if not len(t):
        return []
    starts = np.flatnonzero(np.diff(values, prepend=values[0] - 1))
    ends = np.append(t[starts[1:]], max(t_end, float(t[-1])))
    return [(float(t[a]), float(b - t[a]), int(values[a]))
            for a, b in zip(starts, ends, strict=True)]


def _timeline(ax: Axes, s: MissionSeries, scale: float, evts: Sequence[Event]) -> None:
    """Two bars: the guidance's mission state and the set-points' glide mode; only what
    occurs is named."""
    t_end = float(s.t[-1])
    rows = ((1.0, _runs(s.t_state, s.state, t_end), STATE_NAMES, _STATE_COLORS),
            (0.0, _runs(s.t_mode, s.mode, t_end), MODE_NAMES, _MODE_COLORS))
    for y, runs, names, colors in rows:
        for start, length, value in runs:
            ax.broken_barh([(start / scale, length / scale)], (y + 0.1, 0.8),
                           color=colors.get(value, '#eeeeee'), edgecolor='white', lw=0.3)
            if length / max(t_end, 1e-9) > 0.06:
                ax.text((start + length / 2) / scale, y + 0.5,
                        names.get(value, str(value)), ha='center', va='center', fontsize=7)
    ax.set(ylim=(0, 2), yticks=[0.5, 1.5], yticklabels=['glide mode', 'mission state'],
           xlim=(0, t_end / scale))
    ax.tick_params(axis='y', length=0, labelsize=8)
    _event_lines(ax, evts, scale, labels=True)


def _bounds(ax: Axes, bounds: tuple[float, float] | None, vertical: bool = False) -> None:
    if bounds is None:
        return
    line = ax.axvline if vertical else ax.axhline
    line(bounds[0], label=f'd_min {bounds[0]:g} m', **_D_MIN_STYLE)
    line(bounds[1], label=f'd_max {bounds[1]:g} m', **_D_MAX_STYLE)


def _at(s: MissionSeries, t: float) -> np.ndarray:
    """NED position (m) at time ``t`` (s), interpolated."""
    return np.array([np.interp(t, s.t, s.pos_ned[:, k]) for k in range(3)])


def _cylinder_radius(s: MissionSeries) -> float | None:
    value = s.custom_data.get('cylinder_radius')
    return float(value) if value else None


def _points(ax: Axes, s: MissionSeries, metrics: dict[str, Any], evts: Sequence[Event],
            ix: int, iy: int) -> None:
    """Start, target, closest approach (with its distance), surfacing point and the path
    events, on a 2D view of NED axes ``ix`` (horizontal) and ``iy`` (vertical)."""
    p0 = s.pos_ned[0]
    ax.plot(p0[ix], p0[iy], 'o', color='tab:green', ms=7, label='start')
    if s.target_ned is not None:
        ax.plot(s.target_ned[ix], s.target_ned[iy], '*', color='tab:red', ms=14,
                label='target')
    ca = metrics.get('closest_approach_point_ned')
    if ca is not None:
        ax.plot(ca[ix], ca[iy], 'X', color='k', ms=8,
                label=f"closest approach {metrics['closest_approach_m']:.2f} m")
        if s.target_ned is not None:
            ax.plot([ca[ix], s.target_ned[ix]], [ca[iy], s.target_ned[iy]], 'k:', lw=1.0)
    sp = metrics.get('surfacing_point_ned')
    if sp is not None:
        ax.plot(sp[ix], sp[iy], '^', color='tab:orange', ms=9,
                label=f"surfaced {metrics['surfacing_distance_m']:.1f} m from target")
    for t, label in evts:
        if label.split(' / ')[0] in ('turn', 'cylinder entry', 'target reached'):
            p = _at(s, t)
            ax.plot(p[ix], p[iy], 'D', color='tab:purple', ms=5)
            ax.annotate(label, (p[ix], p[iy]), xytext=(4, 4), textcoords='offset points',
                        fontsize=8, color='tab:purple')


def _run_name(s: MissionSeries) -> str | None:
    """What flew: ``mission M over S`` for a waypoint mission (custom_data ``mission``, its
    base scenario second), else the scenario's name (None if the bag does not say)."""
    scenario, mission = s.custom_data.get('scenario'), s.custom_data.get('mission')
    if mission is not None:
        return f'mission {mission}' + (f' over {scenario}' if scenario else '')
    return scenario


def _title(s: MissionSeries, what: str) -> str:
    name = _run_name(s)
    return f'{what} ({name})' if name else what


def _side_view(ax: Axes, s: MissionSeries, metrics: dict[str, Any], evts: Sequence[Event],
               bounds: tuple[float, float] | None) -> None:
    ax.plot(s.pos_ned[:, 0], s.pos_ned[:, 2], lw=1.2, color='tab:blue')
    _bounds(ax, bounds)
    _points(ax, s, metrics, evts, 0, 2)
    ax.invert_yaxis()
    ax.set(xlabel='north x (m)', ylabel='depth z (m)')
    ax.grid(True, alpha=0.3)


def _top_view(ax: Axes, s: MissionSeries, metrics: dict[str, Any], evts: Sequence[Event]
              ) -> None:
    ax.plot(s.pos_ned[:, 1], s.pos_ned[:, 0], lw=1.2, color='tab:blue')
    radius = _cylinder_radius(s)
    if radius is not None and s.target_ned is not None:
        ax.add_patch(plt.Circle((s.target_ned[1], s.target_ned[0]), radius, fill=False,
                                color='tab:red', ls='--', lw=1.0,
                                label=f'proximity cylinder r = {radius:g} m'))
    _points(ax, s, metrics, evts, 1, 0)
    ax.set(xlabel='east y (m)', ylabel='north x (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)


def _path_3d(ax: Any, s: MissionSeries, metrics: dict[str, Any]) -> None:
    """3D path to scale (equal metres on every axis) with the proximity cylinder."""
    x, y, z = s.pos_ned.T
    ax.plot(y, x, z, lw=1.0, color='tab:blue')
    ax.scatter([y[0]], [x[0]], [z[0]], c='tab:green', marker='o', s=30)
    lo = np.minimum(s.pos_ned.min(axis=0), 0.0)
    hi = s.pos_ned.max(axis=0)
    if s.target_ned is not None:
        tx, ty, _ = s.target_ned
        ax.scatter([ty], [tx], [0.0], c='tab:red', marker='*', s=120)
        radius = _cylinder_radius(s)
        if radius is not None:
            a = np.linspace(0.0, 2.0 * np.pi, 60)
            for depth in (0.0, float(hi[2])):
                ax.plot(ty + radius * np.sin(a), tx + radius * np.cos(a),
                        np.full_like(a, depth), color='tab:red', lw=0.8, ls='--')
            for ang in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False):
                ax.plot([ty + radius * np.sin(ang)] * 2, [tx + radius * np.cos(ang)] * 2,
                        [0.0, float(hi[2])], color='tab:red', lw=0.5, alpha=0.6)
        lo = np.minimum(lo, s.target_ned)
        hi = np.maximum(hi, s.target_ned)
    sp = metrics.get('surfacing_point_ned')
    if sp is not None:
        ax.scatter([sp[1]], [sp[0]], [sp[2]], c='tab:orange', marker='^', s=50)
    span = np.maximum(hi - lo, 1.0)
    ax.set_xlim(lo[1], lo[1] + span[1])
    ax.set_ylim(lo[0], lo[0] + span[0])
    ax.set_zlim(lo[2] + span[2], lo[2])  # depth down
    ax.set_box_aspect((span[1], span[0], span[2]))  # metres to scale on every axis
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.set(xlabel='east y (m)', ylabel='north x (m)', zlabel='depth z (m)')


def path_figure(s: MissionSeries, bounds: tuple[float, float] | None,
                metrics: dict[str, Any], evts: Sequence[Event]) -> Figure:
    """The path: a side view (north–depth) for a vertical-plane run; for 3D, the path to
    scale with the proximity cylinder, the top view and the side view."""
    if is_planar(s):
        fig, side = plt.subplots(figsize=(12, 5))
        _side_view(side, s, metrics, evts, bounds)
        side.set_title(_title(s, 'path, vertical plane'))
        side.legend(loc='best', fontsize=8)
    else:
        fig = plt.figure(figsize=(17, 6))
        ax3 = fig.add_subplot(1, 3, 1, projection='3d')
        _path_3d(ax3, s, metrics)
        ax3.set_title(_title(s, 'path (to scale)'))
        top = fig.add_subplot(1, 3, 2)
        _top_view(top, s, metrics, evts)
        top.set_title('top view')
        top.legend(loc='best', fontsize=8)
        side = fig.add_subplot(1, 3, 3)
        _side_view(side, s, metrics, evts, bounds)
        side.set_title('side view')
    _mark_incomplete(fig, s)
    fig.tight_layout()
    return fig


def _glide_angle(s: MissionSeries) -> np.ndarray:
    """Measured glide path angle ξ (rad, + up) from the path: atan2(−ż, horizontal speed)."""
    new = np.diff(s.t, prepend=-np.inf) > 0.0  # repeated stamps (a held state) dropped
    if new.sum() < 3:
        return np.zeros(len(s.t))
    d = np.gradient(s.pos_ned[new], s.t[new], axis=0)
    xi = np.arctan2(-d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    return np.interp(s.t, s.t[new], xi)


def depth_figure(s: MissionSeries, bounds: tuple[float, float] | None,
                 evts: Sequence[Event]) -> Figure:
    """Timeline (mission state, glide mode), depth with the band, glide angle ξ with ξ_d,
    and pitch θ, over a common time axis."""
    scale, unit = _time_unit(s)
    fig, (tl, a1, a2, a3) = plt.subplots(4, 1, figsize=(11, 9), sharex=True,
                                          gridspec_kw={'height_ratios': [0.8, 2, 1.5, 1.5]})
    _timeline(tl, s, scale, evts)
    tl.set_title(_title(s, 'mission timeline, depth and glide'), pad=40)
    a1.plot(s.t / scale, s.pos_ned[:, 2], 'k', lw=1.2, label='depth')
    _bounds(a1, bounds)
    a1.invert_yaxis()
    a1.set(ylabel='depth z (m)')
    a1.legend(loc='best', fontsize=8)
    a2.plot(s.t / scale, np.degrees(_glide_angle(s)), 'k', lw=1.0, label='ξ measured')
    if len(s.t_mode):
        a2.plot(np.append(s.t_mode, s.t[-1]) / scale,
                np.degrees(np.append(s.xi_d, s.xi_d[-1])), color='tab:red',
                label='ξ_d commanded', **_CMD)
    a2.set(ylabel='glide angle ξ (deg)')
    a2.legend(loc='best', fontsize=8)
    a3.plot(s.t / scale, np.degrees(s.euler[:, 1]), 'k', lw=1.0)
    a3.set(xlabel=f'time ({unit})', ylabel='pitch θ (deg)')
    for ax in (a1, a2, a3):
        _event_lines(ax, evts, scale)
        ax.grid(True, alpha=0.3)
    _mark_incomplete(fig, s)
    fig.tight_layout()
    return fig


def _commanded(ax: Axes, s: MissionSeries, values: np.ndarray, factor: float, color: str,
               label: str, scale: float) -> None:
    if len(s.t_mode):
        ax.plot(np.append(s.t_mode, s.t[-1]) / scale,
                np.append(values, values[-1]) * factor, color=color, label=label, **_CMD)


def masses_figure(s: MissionSeries, evts: Sequence[Event]) -> Figure:
    """Movable-mass position r_P (body FRD) and ballast m_b, measured (solid) and
    commanded (dashed); r_P2 left out in a vertical-plane run."""
    scale, unit = _time_unit(s)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    axes = (0, 2) if is_planar(s) else (0, 1, 2)
    colors = ('tab:blue', 'tab:green', 'tab:orange')
    for k in axes:
        a1.plot(s.t_internal / scale, s.r_p[:, k] * 100.0, lw=1.2, color=colors[k],
                label=f'r_P{k + 1}')
        _commanded(a1, s, s.r_pd[:, k], 100.0, colors[k], f'r_P{k + 1}d', scale)
    a1.set(ylabel='r_P (cm, body FRD)', title=_title(s, 'internal masses (dashed: commanded)'))
    a1.legend(loc='best', fontsize=8, ncol=2)
    a2.plot(s.t_internal / scale, s.m_b, lw=1.2, color='tab:blue', label='m_b')
    _commanded(a2, s, s.m_bd, 1.0, 'tab:red', 'm_bd', scale)
    a2.set(xlabel=f'time ({unit})', ylabel='ballast m_b (kg)')
    a2.legend(loc='best', fontsize=8)
    for ax in (a1, a2):
        ax.ticklabel_format(axis='y', useOffset=False)
        _event_lines(ax, evts, scale)
        ax.grid(True, alpha=0.3)
    _mark_incomplete(fig, s)
    fig.tight_layout()
    return fig


def euler_figure(s: MissionSeries, evts: Sequence[Event]) -> Figure:
    """Euler angles (deg, thesis eq. 2.11); yaw with ψ_d. A vertical-plane run has only
    the pitch (ψ and φ are zero by construction: their round-off is not drawn)."""
    scale, unit = _time_unit(s)
    rows = [(1, 'pitch θ')] if is_planar(s) else [(0, 'yaw ψ'), (1, 'pitch θ'), (2, 'roll φ')]
    fig, axes = plt.subplots(len(rows), 1, figsize=(11, 2.6 * len(rows) + 1.2), sharex=True,
                             squeeze=False)
    for ax, (k, name) in zip(axes[:, 0], rows, strict=True):
        angle = np.unwrap(s.euler[:, k]) if k == 0 else s.euler[:, k]
        ax.plot(s.t / scale, np.degrees(angle), 'k', lw=1.1, label=name)
        if k == 0 and len(s.t_mode):
            held = np.isfinite(s.psi_d)
            psi_d = np.full(len(s.psi_d), np.nan)
            if held.any():  # ψ_d on the branch of the measured ψ at the same time
                t_held = s.t_mode[held]
                near = np.interp(t_held, s.t, angle)
                psi_d[held] = near + np.angle(np.exp(1j * (s.psi_d[held] - near)))
            _commanded(ax, s, psi_d, math.degrees(1.0), 'tab:red',
                       'ψ_d commanded (heading held)', scale)
            ax.legend(loc='best', fontsize=8)
        ax.set(ylabel=f'{name} (deg)')
        ax.ticklabel_format(axis='y', useOffset=False)
        _event_lines(ax, evts, scale)
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_title(_title(s, 'Euler angles (NED/FRD)'))
    axes[-1, 0].set_xlabel(f'time ({unit})')
    _mark_incomplete(fig, s)
    fig.tight_layout()
    return fig


def _outcome_text(s: MissionSeries, metrics: dict[str, Any]) -> str:
    """The mission outcome (and its reason) of the metrics, with what stopped the run when
    the runner stopped it; INCOMPLETE for a bag that just ends before the guidance's COMPLETE
    status."""
    stopped = _stopped_text(s)
    if stopped is not None:
        return stopped
    if s.t_complete is None:
        return 'INCOMPLETE (no COMPLETE status in the bag)'
    outcome = str(metrics.get('outcome') or 'none')
    reason = metrics.get('outcome_reason')
    return outcome + (f' ({reason})' if reason and reason != 'none' else '')


def _summary_lines(s: MissionSeries, metrics: dict[str, Any]) -> list[str]:
    def num(key: str, unit: str, fmt: str = '.2f') -> str:
        v = metrics.get(key)
        return '—' if v is None else f'{v:{fmt}} {unit}'

    name = _run_name(s) if 'mission' in s.custom_data else \
        f"scenario {metrics.get('scenario', s.custom_data.get('scenario', '?'))}"
    lines = [f"{name}, model {'vertical plane' if is_planar(s) else '3D'}",
             'outcome: ' + _outcome_text(s, metrics)]
    if s.target_ned is not None:
        lines.append('target (NED): (' + ', '.join(f'{c:.1f}' for c in s.target_ned) + ') m')
    lines += [f"closest approach: {num('closest_approach_m', 'm')} at "
              f"{num('closest_approach_time_s', 's', '.0f')}",
              f"surfaced: {num('surfacing_distance_m', 'm', '.1f')} from the target at "
              f"{num('mission_time_s', 's', '.0f')}",
              f"max depth {num('max_depth_m', 'm', '.1f')}, depth overshoot "
              f"{num('depth_overshoot_m', 'm')}, dives {metrics.get('dives', '—')}",
              f"ballast pumped {num('ballast_pumped_kg', 'kg', '.3f')}, mass travel "
              f"{num('mass_travel_m', 'm', '.3f')}, simulated {num('sim_time_s', 's', '.0f')}"]
    return lines


def report_figure(s: MissionSeries, bounds: tuple[float, float] | None,
                  metrics: dict[str, Any], evts: Sequence[Event]) -> Figure:
    """One page (A4 portrait): the summary, the path, the timeline with depth, and the
    internal masses."""
    scale, unit = _time_unit(s)
    fig = plt.figure(figsize=(8.27, 11.69))
    grid = fig.add_gridspec(5, 1, height_ratios=[1.0, 2.6, 0.6, 1.8, 1.5], hspace=0.6,
                            top=0.95, bottom=0.05)
    head = fig.add_subplot(grid[0])
    head.axis('off')
    head.set_title(_title(s, 'mission report'), fontsize=14, fontweight='bold', loc='left')
    head.text(0.0, 1.0, '\n'.join(_summary_lines(s, metrics)), va='top', fontsize=9,
              family='monospace',
              color='k' if s.t_complete is not None and _stopped_text(s) is None else 'red')
    path = fig.add_subplot(grid[1])
    if is_planar(s):
        _side_view(path, s, metrics, evts, bounds)
    else:
        _top_view(path, s, metrics, evts)
    path.legend(loc='best', fontsize=7)
    tl = fig.add_subplot(grid[2])
    _timeline(tl, s, scale, evts)
    depth = fig.add_subplot(grid[3], sharex=tl)
    depth.plot(s.t / scale, s.pos_ned[:, 2], 'k', lw=1.0)
    _bounds(depth, bounds)
    depth.invert_yaxis()
    depth.set(ylabel='depth z (m)')
    masses = fig.add_subplot(grid[4], sharex=tl)
    masses.plot(s.t_internal / scale, s.m_b, lw=1.0, color='tab:blue', label='m_b')
    _commanded(masses, s, s.m_bd, 1.0, 'tab:red', 'm_bd', scale)
    masses.set(xlabel=f'time ({unit})', ylabel='ballast (kg)')
    masses.legend(loc='best', fontsize=7)
    for ax in (depth, masses):
        _event_lines(ax, evts, scale)
        ax.grid(True, alpha=0.3)
    _mark_incomplete(fig, s)
    return fig


def figures(s: MissionSeries, bounds: tuple[float, float] | None,
            metrics: dict[str, Any] | None = None) -> dict[str, Figure]:
    """Every figure by file name; ``metrics`` default to :func:`mission_metrics`."""
    metrics = mission_metrics(s, bounds=bounds) if metrics is None else metrics
    evts = events(s, metrics)
    out = {'path.png': path_figure(s, bounds, metrics, evts),
           'depth_pitch.png': depth_figure(s, bounds, evts),
           'masses.png': masses_figure(s, evts),
           'euler.png': euler_figure(s, evts),
           'report.png': report_figure(s, bounds, metrics, evts)}
    if len(s.t_current) > 1:
        out['current.png'] = current_figure(s, metrics)
    if metrics.get('energy') is not None:
        out['energy.png'] = energy_figure(s, metrics, evts)
    if len(s.t_nav) > 1:
        out['navigation.png'] = navigation_figure(s, metrics)
    if metrics.get('waypoints'):
        out['waypoints.png'] = waypoints_figure(s, metrics)
    return out


_CONSUMER_COLORS = {'pump': 'tab:red', 'shifter': 'tab:orange', 'hotel': 'tab:blue',
                    'comms': 'tab:green'}


def energy_figure(s: MissionSeries, metrics: dict[str, Any], evts: Sequence[Event]) -> Figure:
    """What the mission cost: energy by consumer (Wh) with Wh per km made good and the
    projected endurance; the battery's state of charge over time (topic ``battery``) with the
    mission's limit (``energy.end_below``) and the power drawn."""
    e = metrics['energy']
    fig = Figure(figsize=(11, 4.5))
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={'width_ratios': [2, 3]})
    names = list(_CONSUMER_COLORS)
    wh = [e[f'energy_{n}_wh'] for n in names]
    ax.bar(names, wh, color=[_CONSUMER_COLORS[n] for n in names])
    for i, v in enumerate(wh):
        ax.text(i, v, f'{v:.3g}', ha='center', va='bottom', fontsize=8)
    ax.set_ylabel('energy (Wh)')
    per_km = e.get('wh_per_km')
    days, km = e.get('endurance_days'), e.get('endurance_km')
    lines = [f"total {e['energy_total_wh']:.3g} Wh"
             + (f', {per_km:.3g} Wh/km made good' if per_km is not None else '')]
    if days is not None:
        lines.append(f'endurance at this duty cycle: {days:.3g} days'
                     + (f', {km:.4g} km' if km is not None else ''))
    ax.set_title('\n'.join(lines), fontsize=9)
    scale, unit = _time_unit(s)
    if len(s.t_battery):
        ax2.plot(s.t_battery / scale, 100.0 * s.battery_fraction, color='k',
                 label='state of charge')
        limit = _end_below(s)
        if limit:
            ax2.axhline(100.0 * limit, color='tab:red', ls='--', lw=1.0,
                        label=f'mission limit {100.0 * limit:g} %')
        ax2.set_ylabel('state of charge (%)')
        ax2.ticklabel_format(axis='y', useOffset=False)  # 99.98 %, not 1e-2 + 99.97
        ax2.legend(fontsize=8, loc='lower left')
        power = ax2.twinx()
        power.plot(s.t_battery / scale, s.battery_power, color='tab:grey', lw=0.6)
        power.set_ylabel('power drawn (W)', color='tab:grey')
        _event_lines(ax2, evts, scale)
    else:
        ax2.text(0.5, 0.5, 'no battery topic in this bag', ha='center', va='center',
                 transform=ax2.transAxes)
    ax2.set_xlabel(f'time ({unit})')
    ax2.set_title(_title(s, 'battery'))
    _mark_incomplete(fig, s)
    return fig



def waypoints_figure(s: MissionSeries, metrics: dict[str, Any]) -> Figure:
    """A waypoint mission from above, to scale: the track, each waypoint with its arrival
    circle and name, the closest approach of each leg; beside it the per-waypoint figures
    (``metrics['waypoints']``, glider_ros.model.waypoint_metrics) and, with the action's
    feedback recorded, the distance to the active waypoint and the ETA it announced over
    time."""
    rows = metrics['waypoints']
    fig = plt.figure(figsize=(13, 6.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.5, 1))
    feedback = len(s.t_feedback) > 0
    ax = fig.add_subplot(grid[:, 0])
    tab = fig.add_subplot(grid[0, 1] if feedback else grid[:, 1])
    if feedback:
        _feedback_panel(fig.add_subplot(grid[1, 1]), s)
    ax.plot(s.pos_ned[:, 1], s.pos_ned[:, 0], lw=1.0, color='tab:blue', label='track')
    ax.plot(s.pos_ned[0, 1], s.pos_ned[0, 0], 'o', color='tab:green', label='start')
    drawn: set[tuple[float, float]] = set()
    for r in rows:
        n, e = r['waypoint_ned'][:2]
        ok = r['within_radius']
        color = 'tab:red' if ok is False else 'tab:orange'
        if (n, e) not in drawn:
            drawn.add((n, e))
            ax.plot(e, n, '^', color=color, ms=8)
            if r['arrival_radius_m'] is not None:
                ax.add_patch(plt.Circle((e, n), r['arrival_radius_m'], fill=False, color=color,
                                        ls='--', lw=1.0))
            ax.annotate(str(r['name'] or r['index']), (e, n), textcoords='offset points',
                        xytext=(6, 6), fontsize=9)
        p = r['closest_approach_point_ned']
        ax.plot(p[1], p[0], 'x', color='k', ms=6)
    ax.plot([], [], '^', color='tab:orange', label='waypoint, arrival circle (dashed)')
    ax.plot([], [], 'x', color='k', label='closest approach of each leg')
    ax.set(xlabel='east y (m)', ylabel='north x (m)', title=_title(s, 'waypoints'))
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc='best')
    tab.axis('off')
    cells = [[str(r['leg']), str(r['name'] or r['index']),
              '-' if r['arrival_radius_m'] is None else f"{r['arrival_radius_m']:g}",
              f"{r['closest_approach_m']:.2f}",
              '-' if r['reached_time_s'] is None else f"{r['reached_time_s']:.0f}",
              {True: 'yes', False: 'NO', None: '-'}[r['within_radius']]] for r in rows]
    table = tab.table(cellText=cells, colLabels=['leg', 'waypoint', 'radius m', 'closest m',
                                                 'reached s', 'within'], loc='upper center')
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.auto_set_column_width(list(range(6)))
    table.scale(1.0, 1.4)
    _mark_incomplete(fig, s)
    return fig


def _feedback_panel(ax: Axes, s: MissionSeries) -> None:
    """Distance to the active waypoint (m) and the announced ETA (s, right axis) of the
    follow_waypoints feedback over time, legs shaded in turn."""
    scale, unit = _time_unit(s)
    t, fb = s.t_feedback / scale, s.feedback
    ax.plot(t, fb[:, 2], lw=1.0, color='tab:blue', label='distance to waypoint')
    ax.set(xlabel=f'time ({unit})', ylabel='distance (m)', title='action feedback')
    ax.grid(True, alpha=0.3)
    eta = ax.twinx()
    eta.plot(t, fb[:, 4] / scale, lw=1.0, ls='--', color='tab:orange', label='ETA')
    eta.set_ylabel(f'ETA ({unit})')
    for start, length, leg in _runs(t, fb[:, 0].astype(int), float(t[-1])):
        if leg % 2:
            ax.axvspan(start, start + length, color='0.9', zorder=0)
    ax.legend(handles=[*ax.get_lines(), *eta.get_lines()], fontsize=8, loc='upper right')


def _end_below(s: MissionSeries) -> float:
    """The mission's battery limit the bag carries (0: none)."""
    try:
        return energy_from_custom_data(s.custom_data)[0].end_below
    except ValueError:
        return 0.0


def current_figure(s: MissionSeries, metrics: dict[str, Any]) -> Figure:
    """Moving water: top view of the ground track, the water track (ground track minus
    the drift ∫ v_c dt) and current arrows along the track; the current over time."""
    fig = Figure(figsize=(11, 5))
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={'width_ratios': [3, 2]})
    t, c = s.t_current, s.current_ne
    ground = np.column_stack([np.interp(t, s.t, s.pos_ned[:, i]) for i in range(2)])
    drift = np.zeros_like(c)
    drift[1:] = np.cumsum(0.5 * (c[1:] + c[:-1]) * np.diff(t)[:, None], axis=0)
    water = ground - drift
    ax.plot(ground[:, 1], ground[:, 0], label='ground track')
    ax.plot(water[:, 1], water[:, 0], '--', label='water track (ground − drift)')
    step = max(1, len(t) // 25)
    ax.quiver(ground[::step, 1], ground[::step, 0], c[::step, 1], c[::step, 0], color='C2',
              width=0.003, label='current')
    if s.target_ned is not None:
        ax.plot([s.pos_ned[0, 1], s.target_ned[1]], [s.pos_ned[0, 0], s.target_ned[0]], ':',
                color='grey', label='line of sight')
        ax.plot(s.target_ned[1], s.target_ned[0], 'r*', ms=12)
    ax.set_xlabel('east (m)')
    ax.set_ylabel('north (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.legend(fontsize=8)
    drift_m = metrics.get('drift_m')
    ax.set_title(_title(s, 'ground and water tracks') + (
        f' — drift {drift_m:.0f} m' if drift_m is not None else ''))
    scale, unit = _time_unit(s)
    ax2.plot(t / scale, c[:, 0], label='north')
    ax2.plot(t / scale, c[:, 1], label='east')
    ax2.plot(t / scale, np.hypot(c[:, 0], c[:, 1]), 'k', lw=0.8, label='speed')
    ax2.set_xlabel(f'time ({unit})')
    ax2.set_ylabel('water velocity at the glider (m/s)')
    ax2.legend(fontsize=8)
    _mark_incomplete(fig, s)
    return fig


def plot_all(s: MissionSeries, out_dir: Path, bounds: tuple[float, float] | None = None,
             metrics: dict[str, Any] | None = None) -> list[Path]:
    """Write every figure of :func:`figures` into ``out_dir``; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    bounds = bounds if bounds is not None else depth_bounds(s)
    return [_save(fig, out_dir / name) for name, fig in figures(s, bounds, metrics).items()]


def navigation_figure(s: MissionSeries, metrics: dict[str, Any]) -> Figure:
    """Onboard navigation: the true and the estimated track (top view, GPS fixes marked);
    the estimate's horizontal error and its 1-σ over time with the dead-reckoning error at
    each surfacing; the depth-averaged current estimates beside the true current averaged
    over each dive."""
    fig = Figure(figsize=(14, 5))
    ax, ax2, ax3 = fig.subplots(1, 3, gridspec_kw={'width_ratios': [3, 3, 2]})
    ax.plot(s.pos_ned[:, 1], s.pos_ned[:, 0], label='true track')
    ax.plot(s.nav_pos_ned[:, 1], s.nav_pos_ned[:, 0], '--', label='estimated track')
    if len(s.t_fix):
        fix = np.column_stack([np.interp(s.t_fix, s.t, s.pos_ned[:, i]) for i in range(2)])
        ax.plot(fix[:, 1], fix[:, 0], 'k^', ms=6, label='GPS fixes')
    if s.target_ned is not None:
        ax.plot(s.target_ned[1], s.target_ned[0], 'r*', ms=12, label='target')
    ax.set_xlabel('east (m)')
    ax.set_ylabel('north (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.legend(fontsize=8)
    ax.set_title(_title(s, 'true and estimated tracks'))
    scale, unit = _time_unit(s)
    true_ne = np.column_stack([np.interp(s.t_nav, s.t, s.pos_ned[:, i]) for i in range(2)])
    err = np.hypot(*(s.nav_pos_ned[:, 0:2] - true_ne).T)
    ax2.plot(s.t_nav / scale, err, label='|estimate − truth|')
    ax2.plot(s.t_nav / scale, s.nav_sigma, ':', label='1-σ (nav/odom covariance)')
    est = s.estimates
    dr = metrics.get('dr_error_at_surfacing_m') or []
    if len(est):
        ax2.plot(est[:, 0] / scale, dr, 'ro', label='DR error at surfacing')
        for t, e in zip(est[:, 0], dr, strict=True):
            ax2.annotate(f'{e:.1f} m', (t / scale, e), textcoords='offset points',
                         xytext=(4, 4), fontsize=8)
    ax2.set_xlabel(f'time ({unit})')
    ax2.set_ylabel('horizontal position error (m)')
    ax2.legend(fontsize=8)
    truth = metrics.get('current_truth_dive_mean_ned') or []
    k = np.arange(1, len(est) + 1)
    if len(est):
        ax3.plot(k, est[:, 1], 'o-', color='C0', label='estimate north')
        ax3.plot(k, est[:, 2], 's-', color='C1', label='estimate east')
    if truth:
        tr = np.asarray(truth, dtype=float)
        ax3.plot(k, tr[:, 0], 'o--', color='C0', mfc='none', label='true north (dive mean)')
        ax3.plot(k, tr[:, 1], 's--', color='C1', mfc='none', label='true east (dive mean)')
    ax3.set_xlabel('surfacing')
    ax3.set_ylabel('depth-averaged current (m/s)')
    ax3.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax3.legend(fontsize=8)
    _mark_incomplete(fig, s)
    return fig
