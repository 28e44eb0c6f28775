"""Mission metrics: ONE function over a :class:`~glider_ros.model.track.MissionTrack`, the
same for the headless loop, the mission runner and the bag analysis (all SI, NED positions in
m, times in s from the mission start).

Names and definitions:

``closest_approach_m``, ``closest_approach_point_ned``, ``closest_approach_time_s``
    Smallest distance to the target along the path while it was the target (a waypoint
    mission: to its last waypoint, on its last leg), refined on the straight segment between
    samples. 2D: distance in the vertical plane (the target has a depth); 3D: horizontal
    distance (the target is on the surface, the proximity test is a vertical cylinder).
``surfacing_point_ned``, ``surfacing_distance_m``
    Where the path crosses ``surface_depth`` after the target (linear interpolation
    between samples), and its horizontal distance to the target; not the "surfaced"
    event's ``sample_position_ned`` / ``sample_distance_m``, the first guidance sample at
    the surface (docs/MODEL.md "Guidance": 26.02 m against 25.89 m on aligned_3d).
``mission_time_s``
    Time of that surface crossing (interpolated; without a target: of the "surfaced" event;
    None if the mission did not complete).
``max_depth_m``
    Largest depth z.
``depth_overshoot_m``
    Largest excursion outside [d_min, d_max] while in transit (after first passing d_min
    on the way down, and after each dive from a surfacing for a fix, and before the final
    ascent or a climb to the surface for a fix): ``max(z − d_max, d_min − z, 0)``; also
    ``depth_overshoot_bottom_m`` and ``depth_overshoot_top_m``.
``turn_time_s``, ``initial_heading_error_deg``
    3D: first time the heading error to the line of sight is below 5°, and that error at
    the start; ``turn_complete_time_s`` is the guidance's "turn complete" event (error below
    its tolerance and turn rate small). A waypoint mission has a turn at each corner: its
    rows (:func:`leg_turns`, the per-waypoint figures) give each leg's, from the leg's start
    to the waypoint of the leg; the top-level keys sum them up over every corner (each
    leg's start after the first; a one-leg mission: its start): ``turn_time_s`` the slowest
    turn, ``turn_time_mean_s`` their mean (of the turns that completed),
    ``initial_heading_error_deg`` still the error at the start, to the first waypoint.
``cylinder_entry_time_s`` (3D), ``target_reached_time_s`` (2D)
    The end of the transit: entering the proximity cylinder, reaching the target (None if it
    did not happen).
``switches``
    Glide schedules: for each switch the pitch settling time (within 2 % of the pitch change
    until the next switch) and the movable-mass travel ``r_p1_change_m``.
``outcome``, ``outcome_reason``, ``miss_distance_m``
    How the mission ended (:class:`~glider_ros.model.outcome.Outcome` and
    :class:`~glider_ros.model.outcome.OutcomeReason` names, lower case) and the guidance's
    closest sampled approach of a reached or missed pass (None otherwise).
``sim_time_s``
    Simulated time.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.guidance import GlideMode

if TYPE_CHECKING:
    from glider_ros.model.simulate import MissionResult
    from glider_ros.model.track import MissionTrack

__all__ = ["TURN_ERROR_DEG", "closest_approach", "euler_series", "leg_rows", "leg_turns",
           "mission_metrics"]

TURN_ERROR_DEG = 5.0  # issue 4: turn time = first heading error below 5°
_TRANSIT_MODES = (GlideMode.DOWN, GlideMode.UP, GlideMode.TURN)


def euler_series(res: MissionResult) -> tuple[NDArray[np.float64], ...]:
    """(ψ, θ, φ) time series in rad (thesis eq. 2.11) of a headless result; planar: ψ = φ = 0."""
    from glider_ros.model.track import track_from_result

    euler = track_from_result(res).euler
    return euler[:, 0], euler[:, 1], euler[:, 2]


def closest_approach(pos: NDArray[np.float64], tgt: NDArray[np.float64],
                     t: NDArray[np.float64], horizontal: bool
                     ) -> tuple[float, list[float], float]:
    """Smallest distance (m) from the path ``pos`` (N, 3, NED m) at times ``t`` (s) to
    ``tgt`` ((3,), or (N, 3) for a target that moves), with the point and the time where
    it occurs, refined on the two segments around the closest sample; ``horizontal``
    ignores depth."""
    d = pos - tgt
    if horizontal:
        d[:, 2] = 0.0
    dist = np.linalg.norm(d, axis=1)
    i = int(np.argmin(np.where(np.isfinite(dist), dist, np.inf)))  # NaN: no target yet
    best = (float(dist[i]), pos[i].tolist(), float(t[i]))
    for j in (i - 1, i):  # the two segments around the best sample
        if j < 0 or j + 1 >= len(pos):
            continue
        a, b = d[j], d[j + 1]
        ab = b - a
        den = float(ab @ ab)
        s = 0.0 if den == 0.0 else min(1.0, max(0.0, -float(a @ ab) / den))
        dd = float(np.linalg.norm(a + s * ab))
        if dd < best[0]:
            p = pos[j] + s * (pos[j + 1] - pos[j])
            best = (dd, p.tolist(), float(t[j] + s * (t[j + 1] - t[j])))
    return best


def _switches(tr: MissionTrack) -> list[dict[str, Any]]:
    theta, t, r1 = tr.euler[:, 1], tr.t, tr.r_p[:, 0]
    sw = [e for e in tr.events if e.kind == "switch"]
    out = []
    for n, e in enumerate(sw[1:], start=1):
        i0 = int(np.searchsorted(t, e.t - 1e-9))
        i1 = int(np.searchsorted(t, sw[n + 1].t - 1e-9)) if n + 1 < len(sw) else len(t)
        seg = theta[i0:i1]
        change = float(seg[-1] - seg[0])
        outside = np.nonzero(np.abs(seg - seg[-1]) > 0.02 * abs(change))[0]
        settle = float(t[i0 + outside[-1] + 1] - t[i0]) if outside.size else 0.0
        out.append({
            "t_s": e.t,
            "xi_from_deg": sw[n - 1].data["xi_deg"],
            "xi_to_deg": e.data["xi_deg"],
            "settling_time_s": settle,
            "pitch_change_deg": math.degrees(change),
            "r_p1_change_m": float(r1[i1 - 1] - r1[i0]),
        })
    return out


def _first(tr: MissionTrack, kind: str) -> float | None:
    """Time (s from the mission start) of the first event ``kind``, or None."""
    ev = [e for e in tr.events if e.kind == kind]
    return ev[0].t - float(tr.t[0]) if ev else None


def _depth_overshoot(tr: MissionTrack, d_min: float, d_max: float) -> dict[str, float]:
    """Excursions (m) outside [d_min, d_max]: below d_max at any time; above d_min in transit
    (DOWN, UP, TURN) after first reaching d_min."""
    z = tr.pos_ned[:, 2]
    transit = np.isin(tr.mode, _TRANSIT_MODES)
    below = np.nonzero(z >= d_min)[0]
    top = 0.0
    if below.size:
        transit[: below[0]] = False
        # a dive after a surfacing for a fix starts at the surface, as the mission does
        for e in tr.events:
            if e.kind == "dive":
                i = int(np.searchsorted(tr.t, e.t - 1e-9))
                deeper = np.nonzero(z[i:] >= d_min)[0]
                transit[i: i + (deeper[0] if deeper.size else len(z))] = False
        if transit.any():
            top = max(0.0, float((d_min - z[transit]).max()))
    bottom = max(0.0, float((z - d_max).max()))
    return {"depth_overshoot_bottom_m": bottom, "depth_overshoot_top_m": top,
            "depth_overshoot_m": max(top, bottom)}


def leg_rows(tr: MissionTrack) -> list[tuple[int, int]]:
    """[first, end) sample rows of each run of one target in the track (a waypoint
    mission's legs)."""
    tgt = tr.target_ned
    ok = np.isfinite(tgt[:, 0])
    runs: list[tuple[int, int]] = []
    start = None
    for i in range(len(tgt)):
        if not ok[i]:
            continue
        if start is None:
            start = i
        elif not np.array_equal(tgt[i], tgt[start]):
            runs.append((start, i))
            start = i
    if start is not None:
        runs.append((start, len(tgt)))
    return runs


def leg_turns(tr: MissionTrack, runs: list[tuple[int, int]]
              ) -> list[tuple[float | None, float]]:
    """Per run of rows [a, b) of one target (3D): the turn time (s from the run's first
    sample until the heading error to that target first falls below ``TURN_ERROR_DEG``;
    None if it does not in the run) and the heading error at its first sample (deg)."""
    out: list[tuple[float | None, float]] = []
    psi = tr.euler[:, 0]
    for a, b in runs:
        tgt, pos = tr.target_ned[a], tr.pos_ned[a:b]
        los = np.arctan2(tgt[1] - pos[:, 1], tgt[0] - pos[:, 0])
        err = np.abs((los - psi[a:b] + math.pi) % (2.0 * math.pi) - math.pi)
        ok = np.nonzero(err < math.radians(TURN_ERROR_DEG))[0]
        out.append((float(tr.t[a + ok[0]] - tr.t[a]) if ok.size else None,
                    math.degrees(float(err[0]))))
    return out


def _final_target_rows(tr: MissionTrack, final: NDArray[np.float64]) -> slice:
    """The rows of the last run of the target ``final`` (a waypoint mission: its last leg; a
    mission to one target: from the first row with a target)."""
    same = np.all(tr.target_ned == final, axis=1)
    last = int(np.nonzero(same)[0][-1])
    other = np.nonzero(~same[:last])[0]
    return slice(int(other[-1]) + 1 if other.size else 0, last + 1)


def mission_metrics(tr: MissionTrack, bounds: tuple[float, float] | None,
                    surface_depth: float = 0.0) -> dict[str, Any]:
    """The metrics of the module docstring for one track; ``bounds`` (d_min, d_max in m)
    gives the depth-overshoot metrics, ``surface_depth`` (m) the surfacing crossing."""
    pos, t = tr.pos_ned, tr.t
    z = pos[:, 2]
    finite = math.isfinite(tr.miss_distance)
    m: dict[str, Any] = {
        "outcome": tr.outcome.name.lower(),
        "outcome_reason": tr.outcome_reason.name.lower(),
        "miss_distance_m": tr.miss_distance if finite else None,
        "sim_time_s": float(t[-1] - t[0]) if len(t) else 0.0,
        "max_depth_m": float(z.max()) if len(t) else None,
    }
    if not len(t):
        return m
    if bounds is not None:
        m.update(_depth_overshoot(tr, *bounds))
    m["mission_time_s"] = _first(tr, "surfaced")
    tgt = tr.target
    if tgt is not None:
        horizontal = tr.model == "3d"
        at = tr.target_ned if tr.target_moves else tgt  # where it is at each sample
        rows = slice(None) if tr.target_moves else _final_target_rows(tr, tgt)
        d, p, tc = closest_approach(pos[rows], at[rows] if tr.target_moves else at,
                                    t[rows], horizontal)
        m["closest_approach_m"] = d
        m["closest_approach_point_ned"] = p
        m["closest_approach_time_s"] = tc
        m["surfacing_point_ned"] = None
        m["surfacing_distance_m"] = None
        surf = [e for e in tr.events if e.kind == "surfaced"]
        if surf:
            i = min(int(np.searchsorted(t, surf[0].t - 1e-9)), len(t) - 1)
            # the guidance samples slower than the state: step back to the crossing
            while i > 0 and z[i - 1] <= surface_depth:
                i -= 1
            j = max(i - 1, 0)
            dz = z[i] - z[j]
            s = 1.0 if dz == 0.0 else min(1.0, max(0.0, (surface_depth - z[j]) / dz))
            ps = pos[j] + s * (pos[i] - pos[j])
            m["surfacing_point_ned"] = ps.tolist()
            m["mission_time_s"] = float(t[j] + s * (t[i] - t[j]) - t[0])
            ts = at[i] if tr.target_moves else tgt
            m["surfacing_distance_m"] = float(math.hypot(ps[0] - ts[0], ps[1] - ts[1]))
        if tr.model == "3d":
            # a waypoint mission (a leg before the last): a turn at each corner
            if rows.start is not None and np.isfinite(tr.target_ned[:rows.start, 0]).any():
                turns = leg_turns(tr, leg_rows(tr))
                # the corners: every leg's start but the mission's (its heading at the start
                # is initial_heading_error_deg); a one-leg mission has that one only
                corners = turns[1:] or turns
                done = [turn for turn, _ in corners if turn is not None]
                m["turn_time_s"] = max(done) if done else None
                m["turn_time_mean_s"] = float(np.mean(done)) if done else None
                m["initial_heading_error_deg"] = turns[0][1]
            else:
                psi = tr.euler[:, 0]
                los = np.arctan2(at[..., 1] - pos[:, 1], at[..., 0] - pos[:, 0])
                err = np.abs((los - psi + math.pi) % (2.0 * math.pi) - math.pi)
                ok = np.nonzero(err < math.radians(TURN_ERROR_DEG))[0]
                m["turn_time_s"] = float(t[ok[0]] - t[0]) if ok.size else None
                m["initial_heading_error_deg"] = math.degrees(float(err[0]))
            m["turn_complete_time_s"] = _first(tr, "turn_complete")
            m["cylinder_entry_time_s"] = _first(tr, "cylinder_entered")
        else:
            m["target_reached_time_s"] = _first(tr, "target_reached")
    if any(e.kind == "switch" for e in tr.events):
        m["switches"] = _switches(tr)
    return m
