"""Run a :class:`~glider_ros.model.simulate.Mission` with the compiled loop.

:func:`run_fast` takes the mission :func:`~glider_ros.model.simulate.build_mission` built (the
same vehicle, controller, guidance objects, initial state and timing as the scalar loop),
starts it with the guidance's own ``set_target``, packs the objects into arrays
(:mod:`glider_ros.model.fast.kernels` docstring), runs the compiled loop and returns the same
:class:`~glider_ros.model.simulate.MissionResult`, metrics included. The scalar loop stays the
reference (the nodes run it); this one is for sweeps.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.fast import kernels as kn
from glider_ros.model.guidance import (
    GlideMode,
    Guidance2D,
    Guidance3D,
    GuidanceEvent,
    MissionState,
    ScheduleGuidance,
    Setpoint,
)
from glider_ros.model.simulate import Mission, MissionResult

__all__ = ["FastLoopUnsupportedError", "event_from_row", "run_fast", "setpoint_array"]


class FastLoopUnsupportedError(ValueError):
    """The mission uses something the compiled loop does not model (say which)."""


def setpoint_array(sp: Setpoint) -> NDArray[np.float64]:
    """A :class:`Setpoint` packed as ``kernels.SP_*``."""
    return np.array([int(sp.mode), sp.xi_d, *sp.r_p_d, sp.m_b_d, sp.psi_d,
                     1.0 if sp.hold_heading else 0.0, sp.heading_gain])


def _table(rows: tuple) -> NDArray[np.float64]:
    out = np.zeros((3, 5))
    for i, row in enumerate(rows):
        if row is not None:
            xi, r_p, m_b = row
            out[i] = (xi, *r_p, m_b)
    return out


def event_from_row(row: NDArray[np.float64], t: float, planar: bool) -> GuidanceEvent:
    """The :class:`GuidanceEvent` of one ``events`` row (``kernels.EV_*``) at time ``t``."""
    kind = int(row[1])
    a, b, c, d, e = (float(v) for v in row[2:7])
    name = kn.EVENT_KINDS[kind]
    if kind == kn.EV_MODE:
        data = {"mode": GlideMode(int(a)).name, "previous": GlideMode(int(b)).name}
    elif kind == kn.EV_BOUNDARY:
        data = {"which": "d_max" if a == 0.0 else "d_min", "depth_m": b}
    elif kind == kn.EV_REACHED:
        data = {"range_m": a, "position_xz": (b, c),
                "criterion": "passed" if d == 0.0 else "closest"}
    elif kind == kn.EV_CYLINDER:
        data = {"position_ned": (a, b, c), "distance_m": d}
    elif kind == kn.EV_TURN:
        data = {"heading_error_deg": a, "turn_rate_deg_s": b}
    elif kind == kn.EV_SURFACED:
        data = ({"sample_position_xz": (a, b), "sample_range_m": c} if planar
                else {"sample_position_ned": (a, b, c), "sample_distance_m": d})
    elif kind == kn.EV_UNREACHABLE:
        data = {"made_good_m_s": a, "current_along_m_s": b, "current_cross_m_s": c,
                "water_speed_m_s": d, "distance_m": e}
    elif kind == kn.EV_SWITCH:
        data = {"xi_deg": a, "r_p_d": (b, c, d), "m_b_d": e}
    else:
        data = {}
    return GuidanceEvent(t, name, data)


def _guidance_memory(g: Guidance2D | Guidance3D | ScheduleGuidance
                     ) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:
    """(kind, gst, sp_mem) of a started guidance object."""
    gst = np.zeros(kn.N_GST)
    gst[kn.S_STATE] = int(g.mission_state)
    gst[kn.S_MODE] = int(g.mode)
    sp = g._setpoint
    gst[kn.S_HAS_SP] = 0.0 if sp is None else 1.0
    sp_mem = np.zeros(kn.N_SP) if sp is None else setpoint_array(sp)
    if isinstance(g, Guidance3D):
        gst[kn.S_U0] = int(g._u0)
        gst[kn.S_TURNING] = 1.0 if g._turning else 0.0
        prev = g._prev_psi
        if prev is not None:
            gst[kn.S_PREV_VALID], gst[kn.S_PREV_T], gst[kn.S_PREV_PSI] = 1.0, *prev
        return kn.KIND_3D, gst, sp_mem
    if isinstance(g, Guidance2D):
        gst[kn.S_U0] = int(g._u0)
        gst[kn.S_ALONG] = g._along_sign
        gst[kn.S_PREV_RANGE] = g._prev_range
        return kn.KIND_2D, gst, sp_mem
    if isinstance(g, ScheduleGuidance):
        gst[kn.S_SCHED_I] = g._i
        return kn.KIND_SCHEDULE, gst, sp_mem
    raise FastLoopUnsupportedError(f"fast loop: no compiled twin of {type(g).__name__}")


def run_fast(mission: Mission) -> MissionResult:
    """Run ``mission`` (fresh from ``build_mission``, RK4) with the compiled loop.

    Returns the :class:`MissionResult` the scalar ``mission.run()`` returns, to rounding.

    Raises
    ------
    FastLoopUnsupportedError
        The DOP853 integrator, a current that is not uniform and steady, a guidance
        without a compiled twin, a battery limit, or a battery that ran out.
    """
    loop = mission.loop
    if loop.integrator != "rk4":
        raise FastLoopUnsupportedError("fast loop: RK4 only (the dop853 reference is scalar)")
    if getattr(loop, "onboard", None) is not None or getattr(loop, "surface", None) is not None:
        raise FastLoopUnsupportedError("fast loop: the true state only (no onboard navigation "
                                       "or surface phase); use loop: scalar")
    meter = getattr(loop, "meter", None)
    if meter is not None and meter.cfg.end_below > 0.0:
        raise FastLoopUnsupportedError("fast loop: no battery limit (energy.end_below); use "
                                       "loop: scalar")
    if getattr(loop, "ctd", None) is not None:
        raise FastLoopUnsupportedError("fast loop: no CTD (ctd:); use loop: scalar")
    cn = ce = 0.0
    if loop.current is not None:
        if not loop.current.steady_uniform:
            raise FastLoopUnsupportedError(
                f"fast loop: still water or a uniform steady current only (this mission has "
                f"{type(loop.current).__name__}); use loop: scalar")
        cn, ce = loop.current.sample(loop.t0, 0.0, 0.0, 0.0).v  # the same everywhere
    mission.start()
    g = loop.guidance
    kind, gst, sp_mem = _guidance_memory(g)
    planar = loop.model == "planar"
    veh = np.array(loop.veh.coeffs + loop.veh.accel_gain_consts)
    c = loop.controller.cfg
    ctl = np.array([c.K_p1, c.K_d1, c.K_p2, c.K_d2, c.K_p3, c.K_d3, c.K_pm, c.heading_r_p2_max,
                    1.0 if c.limit_actuators else 0.0, c.r_p1_max, c.r_p2_max, c.m_b_min,
                    c.m_b_max, c.pump_rate_max])
    gc = g.cfg
    gcf = np.array([gc.d_min, gc.d_max, gc.cylinder_radius, gc.turn_tolerance,
                    gc.turn_rate_tolerance, gc.surface_depth, gc.heading_gain, gc.reach_radius,
                    gc.theta_v1, gc.theta_v2, getattr(g, "t_end", math.inf)])
    table = _table((g.table.down, g.table.up, g.table.spiral))
    target = np.array(g.target_ned if g.target_ned is not None else (0.0, 0.0, 0.0), float)
    if isinstance(g, ScheduleGuidance):
        steps_t = np.array([s[0] for s in g.steps], float)
        steps_sp = np.array([setpoint_array(s[1]) for s in g.steps])
    else:
        steps_t, steps_sp = np.zeros(0), np.zeros((0, kn.N_SP))
    water = np.zeros(kn.N_WATER)
    if g.estimate is not None:  # a forecast of the uniform truth: uniform too
        water[:] = (1.0, *g.estimate.velocity(loop.t0, 0.0, 0.0, 0.0), g.water_speed,
                    g.min_made_good)
    tm = loop.timing
    h = tm.control_period
    n_max = math.floor(mission.time_limit / h + 1e-9)
    nx = len(loop.x)
    rec_t = np.empty(n_max)
    rec_x = np.empty((n_max, nx))
    rec_cmd = np.empty((n_max, 10))
    rec_mode = np.empty(n_max, np.int64)
    rec_psi = np.empty(n_max)
    n_updates = n_max // tm.guidance_every + 1
    events = np.zeros((kn.EVENTS_PER_UPDATE * n_updates + 8, kn.N_EV_COLS))
    n_ev = np.zeros(1, np.int64)
    x = np.array(loop.x, float)
    rows, complete = kn.run_loop(
        kind, planar, x, float(loop.t0), h, tm.substeps,
        tm.guidance_every, n_max, veh, ctl, gcf, table, target, steps_t, steps_sp, water, gst,
        setpoint_array(loop.setpoint), sp_mem, cn, 0.0 if planar else ce,
        rec_t, rec_x, rec_cmd, rec_mode, rec_psi, events, n_ev)
    new_events = [event_from_row(r, loop.t0 + int(r[0]) * h, planar)
                  for r in events[: int(n_ev[0])]]
    g.events.extend(new_events)
    loop.x, loop.k = tuple(x.tolist()), rows
    g.mission_state, g.mode = MissionState(int(gst[kn.S_STATE])), GlideMode(int(gst[kn.S_MODE]))
    cmd = rec_cmd[:rows]  # views of this run's own records (no copy of megabytes)
    res = MissionResult(
        name=mission.name, model=loop.model, t=rec_t[:rows], x=rec_x[:rows],
        u=cmd[:, 0:3], u4=cmd[:, 3], r_p_d=cmd[:, 4:7],
        omega=cmd[:, 7:10], mode=rec_mode[:rows], psi_d=rec_psi[:rows],
        events=list(g.events), target_ned=mission.target_ned, complete=bool(complete),
    )
    reached = [e for e in new_events if e.kind == "unreachable_against_current"]
    if reached:
        g.unreachable = dict(reached[0].data)
    res = mission.finish(res)
    spent = res.metrics.get("energy", {}).get("energy_total_wh")
    if meter is not None and spent is not None and \
            spent >= meter.cfg.battery_capacity_wh * meter.cfg.initial_charge:
        raise FastLoopUnsupportedError(f"fast loop: the battery ran out ({spent:.4g} Wh "
                                       "spent), which only the scalar loop stops at; use "
                                       "loop: scalar")
    return res
