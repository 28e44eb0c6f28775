"""Per-waypoint figures of a mission track (headless, mission runner, bag analysis alike).

The track's ``target_ned`` series says which waypoint was active at each sample (the
guidance's target after it saw the sample): each run of one target is a leg. Per leg:

``closest_approach_m``, ``closest_approach_time_s``, ``closest_approach_point_ned``
    Smallest horizontal distance to the waypoint while it was active, up to and including
    the sample at which the guidance moved on (refined between samples,
    :func:`glider_ros.model.metrics.closest_approach`).
``reached_time_s``
    When the guidance moved on to the next waypoint (the last: when it entered the
    proximity cylinder, its first SURFACING sample); None if it did not.
``within_radius``
    ``closest_approach_m <= arrival_radius_m``.
``turn_time_s``, ``initial_heading_error_deg``
    The turn at the leg's corner: s from the leg's first sample until the heading error to
    its waypoint is below 5° (None if not within the leg), and that error at its first
    sample (:func:`glider_ros.model.metrics.leg_turns`).
``surfacings``, ``surfacing_distances_m``
    The surfacings for a fix while the waypoint was active (the glider came afloat: the
    first sample of a run at depth exactly 0, the surface phase's) and at each the horizontal
    distance to the waypoint (true, from the track). The final climb of a mission that
    ends in the spiral is not one (``surfacing_distance_m`` of the mission metrics).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.guidance import MissionState
from glider_ros.model.metrics import closest_approach, leg_rows, leg_turns
from glider_ros.model.mission import Leg
from glider_ros.model.outcome import Outcome
from glider_ros.model.track import MissionTrack

__all__ = ["leg_ends", "leg_rows", "legs_from_text", "legs_to_text", "waypoint_metrics"]


def leg_ends(tr: MissionTrack) -> NDArray[np.float64]:
    """(K, 3) m NED: where the glider was when the guidance moved on from each leg but the
    last (the points the distance made good of a waypoint mission runs through,
    :func:`glider_ros.model.energy.made_good_m`)."""
    return tr.pos_ned[[b for _, b in leg_rows(tr)[:-1]]].reshape(-1, 3)


def waypoint_metrics(tr: MissionTrack, legs: Sequence[Leg]) -> list[dict[str, Any]]:
    """The figures of the module docstring for each leg the track began; ``legs`` are the
    mission's legs in flight order (arrival radii, names), at least as many as the track
    began."""
    out = []
    runs = leg_rows(tr)
    t0 = float(tr.t[0]) if len(tr.t) else 0.0
    surfacing = np.nonzero(tr.mission_state == MissionState.SURFACING)[0]
    turns = leg_turns(tr, runs)
    for k, (a, b) in enumerate(runs):
        leg = legs[k] if k < len(legs) else None
        tgt = tr.target_ned[a]
        last = k == len(runs) - 1
        end = b if last else b + 1
        d, p, tc = closest_approach(tr.pos_ned[a:end], tgt, tr.t[a:end], horizontal=True)
        if not last:
            reached = float(tr.t[b]) - t0
        else:
            after = surfacing[surfacing >= a]
            done = after.size and tr.outcome == Outcome.REACHED
            reached = float(tr.t[after[0]]) - t0 if done else None
        afloat = tr.pos_ned[a:end, 2] == 0.0
        broach = a + 1 + np.nonzero(afloat[1:] & ~afloat[:-1])[0]
        surfaced = [float(np.hypot(*(tr.pos_ned[i, :2] - tgt[:2]))) for i in broach]
        radius = leg.arrival_radius if leg is not None else None
        out.append({
            "leg": k, "index": leg.index if leg is not None else None,
            "name": leg.name if leg is not None else None,
            "waypoint_ned": [float(tgt[0]), float(tgt[1]), 0.0],
            "arrival_radius_m": radius,
            "closest_approach_m": d, "closest_approach_time_s": tc - t0,
            "closest_approach_point_ned": p,
            "reached_time_s": reached,
            "within_radius": None if radius is None else bool(d <= radius),
            "turn_time_s": turns[k][0], "initial_heading_error_deg": turns[k][1],
            "surfacings": len(surfaced), "surfacing_distances_m": surfaced,
        })
    return out


def legs_to_text(legs: Sequence[Leg]) -> str:
    """One pass of a mission's legs as a JSON line (the bag's ``custom_data`` ``waypoints``:
    index, name, north m, east m, arrival radius m per leg)."""
    return json.dumps([[leg.index, leg.name, leg.north, leg.east, leg.arrival_radius]
                       for leg in legs], separators=(",", ":"))


def legs_from_text(text: str, count: int) -> list[Leg]:
    """``count`` legs from :func:`legs_to_text`'s line, the pass repeated (a looped mission).

    Raises
    ------
    ValueError
        Not such a line.
    """
    try:
        rows = json.loads(text)
        one = [Leg(int(i), float(n), float(e), float(r), str(name), False)
               for i, name, n, e, r in rows]
    except (ValueError, TypeError) as exc:
        raise ValueError(f"custom_data waypoints: not a list of legs ({exc})") from None
    if not one:
        raise ValueError("custom_data waypoints: no legs")
    return [one[k % len(one)] for k in range(count)]
