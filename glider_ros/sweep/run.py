"""One sweep run on a worker: draws → scenario → mission → one results row.

A row (docs/SWEEPS.md "Results") holds the run number, the drawn values, the outcome, the
metrics of :mod:`glider_ros.model.metrics` flattened to numbers, the energy of
:mod:`glider_ros.model.energy` (``ENERGY_COLUMNS``), and the track decimated to
``TRACK_PERIOD_S``, and which loop flew it (``loop``): with ``loop: fast`` a run the compiled
twin does not model (onboard navigation, a battery limit, a CTD, a current that is not
uniform and steady) is flown by the scalar loop. A run that raises is a row with outcome
``failed`` and its error; the sweep goes on.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from glider_ros.model.energy import CONSUMERS
from glider_ros.model.guidance import GuidanceConfig
from glider_ros.model.simulate import MissionResult, build_mission
from glider_ros.model.track import positions_ned
from glider_ros.sweep.spec import Sweep

__all__ = ["ENERGY_COLUMNS", "FAILED", "METRIC_COLUMNS", "NAVIGATION_COLUMNS", "TRACK_PERIOD_S",
           "mission_outcome", "run_chunk", "run_one"]

TRACK_PERIOD_S = 10.0  # s between the track points kept per run
FAILED = "failed"  # the outcome of a run that raised
#: energy of each run from the energy model (Wh by consumer, total, per km made good)
ENERGY_COLUMNS = (*(f"energy_{c}_wh" for c in CONSUMERS), "energy_total_wh", "wh_per_km")
#: onboard navigation (None on the true state): surfacings for a GPS fix, the largest dead
#: reckoning error found at one (m)
NAVIGATION_COLUMNS = ("surfacings_for_fix", "dr_error_max_m")
#: metric columns of the results table (float, None when the metric does not apply)
METRIC_COLUMNS = (
    "closest_approach_m", "closest_approach_time_s", "surfacing_north_m", "surfacing_east_m",
    "surfacing_distance_m", "mission_time_s", "sim_time_s", "max_depth_m",
    "depth_overshoot_m", "turn_time_s", "cylinder_entry_time_s",
    *ENERGY_COLUMNS, *NAVIGATION_COLUMNS,
)


def mission_outcome(res: MissionResult, cfg: GuidanceConfig) -> str:
    """reached / missed / timeout of a finished run: 3D reached = the proximity cylinder was
    entered; 2D reached = the closest approach came within ``cfg.reach_radius``, missed =
    farther; timeout = the time limit came first; finished = a glide schedule ran out."""
    if not res.complete:
        return "timeout"
    kinds = {e.kind for e in res.events}
    if "cylinder_entered" in kinds:
        return "reached"
    if "target_reached" in kinds:
        miss = res.metrics.get("closest_approach_m")
        return "reached" if miss is not None and miss <= cfg.reach_radius else "missed"
    return "finished"


def _metric_values(m: dict[str, Any]) -> dict[str, float | None]:
    sp = m.get("surfacing_point_ned")
    flat = {
        **{k: m.get(k) for k in METRIC_COLUMNS if k in m},
        **{k: m.get("energy", {}).get(k) for k in ENERGY_COLUMNS},
        "dr_error_max_m": max(m.get("dr_error_at_surfacing_m") or [None],
                              key=lambda v: -math.inf if v is None else v),
        "surfacing_north_m": None if sp is None else sp[0],
        "surfacing_east_m": None if sp is None else sp[1],
    }
    return {k: None if flat.get(k) is None else float(flat[k]) for k in METRIC_COLUMNS}


def _track(res: MissionResult) -> tuple[list[float], list[float], list[float]]:
    pos = positions_ned(res.model, res.x)
    if len(res.t) < 2:
        return pos[:, 0].tolist(), pos[:, 1].tolist(), pos[:, 2].tolist()
    every = max(1, round(TRACK_PERIOD_S / float(res.t[1] - res.t[0])))
    idx = np.unique(np.append(np.arange(0, len(pos), every), len(pos) - 1))
    sel = pos[idx]
    return sel[:, 0].tolist(), sel[:, 1].tolist(), sel[:, 2].tolist()


def run_one(sweep: Sweep, run: int, values: tuple[tuple[float, ...], ...]) -> dict[str, Any]:
    """The results row of run ``run`` with the drawn ``values`` (never raises)."""
    row: dict[str, Any] = {"run": run}
    for col, v in zip(sweep.columns, (v for vs in values for v in vs), strict=True):
        row[col] = v
    loop = sweep.loop
    try:
        sc = sweep.scenario_for(values)
        mission = build_mission(sc)
        res = None
        if loop == "fast":
            from glider_ros.model.fast import FastLoopUnsupportedError, run_fast  # numba

            try:
                res = run_fast(mission)
            except FastLoopUnsupportedError:  # navigation, battery, CTD, a moving field
                loop, mission = "scalar", build_mission(sc)
        if res is None:
            res = mission.run()
        row.update(outcome=mission_outcome(res, mission.guidance_cfg), error=None,
                   **_metric_values(res.metrics))
        n, e, d = _track(res)
    except Exception as exc:
        row.update(outcome=FAILED, error=f"{type(exc).__name__}: {exc}",
                   **dict.fromkeys(METRIC_COLUMNS))
        n, e, d = [], [], []
    row.update(loop=loop, track_north=n, track_east=e, track_depth=d)
    for k, v in row.items():
        if isinstance(v, float) and not math.isfinite(v):
            row[k] = None
    return row


def run_chunk(sweep: Sweep, chunk: list[tuple[int, tuple[tuple[float, ...], ...]]]
              ) -> tuple[list[dict[str, Any]], float]:
    """(rows, CPU s the worker spent on them) of a list of (run, values): one Dask task."""
    cpu0 = time.process_time()
    rows = [run_one(sweep, run, values) for run, values in chunk]
    return rows, time.process_time() - cpu0
