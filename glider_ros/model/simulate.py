"""Headless closed loop: model + controller + guidance at the rates the nodes use.

One control period k (t_k = t0 + k·T, docs/CONTRACT.md "Timing") is, in this order:

1. sample the state at t_k; with onboard navigation (``navigation:`` estimate, or a
   surfacing policy) the sensors sample it and the navigator updates its estimate, which
   is the state guidance and controller see when ``navigation.source`` is ``estimate``;
2. if k is a multiple of ``timing.guidance_every``, the guidance computes a new set-point
   from that state;
3. the controller computes (u, u4) from the same state and the current set-point;
4. the model is integrated over [t_k, t_k + T] with (u, u4) held (RK4 with
   ``timing.substeps`` substeps, or ``solve_ivp`` DOP853 for accuracy checks), unless the
   glider is afloat between dives (:mod:`glider_ros.model.surface`).

:class:`ClosedLoop` is that period as a reusable object (:meth:`ClosedLoop.step`); the ROS nodes
run the same guidance and controller objects and the simulator node the same integration.
:class:`Mission` adds the recording and the stop conditions, :func:`build_mission` builds one
from a :class:`~glider_ros.model.scenario.Scenario`.

The stops the simulator node applies live here too (:func:`halt_reason`), so a headless run
halts where the graph would: a state that is not finite or whose speed or body rate exceeds
``MAX_SPEED`` / ``MAX_RATE`` (diverged: the state is refused), and a glider risen
``SURFACE_BREACH`` above the surface without the guidance ending the mission (the model has
no free surface). Either ends the mission ``ABORTED`` (reason ``HALTED``); an empty battery
(the actuators can do nothing more: :func:`battery_empty_halt`) ends it ``ABORTED`` (reason
``BATTERY_EMPTY``); the time limit ends it ``TIMEOUT``; otherwise the guidance's outcome
stands (:mod:`glider_ros.model.outcome`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.model.control import (
    Command,
    Controller,
    state3d_from_parts,
    state_planar_from_parts,
)
from glider_ros.model.ctd import CTD, CTDSample
from glider_ros.model.current import Current, TidalCurrent, build_current, forecast_of
from glider_ros.model.current_metrics import current_metrics
from glider_ros.model.description import ModelDescription, describe
from glider_ros.model.dynamics import ivp_fun
from glider_ros.model.energy import EnergyConfig, EnergyMeter, energy_metrics
from glider_ros.model.equilibria import (
    Equilibrium,
    opposite_ballast,
    spiral_glide,
    straight_glide,
)
from glider_ros.model.frames import quat_from_euler
from glider_ros.model.gridded_current import GriddedCurrent
from glider_ros.model.gridded_water import GriddedWater
from glider_ros.model.guidance import (
    GlideMode,
    GlideTable,
    Guidance2D,
    Guidance3D,
    GuidanceConfig,
    GuidanceEvent,
    MissionState,
    ScheduleGuidance,
    Setpoint,
)
from glider_ros.model.metrics import mission_metrics
from glider_ros.model.mission import Leg, MissionPlan
from glider_ros.model.navigation import Onboard
from glider_ros.model.outcome import Outcome, OutcomeReason, final_outcome
from glider_ros.model.params import GliderConfigError, Vehicle
from glider_ros.model.scenario import Scenario, TimingConfig, config_dir
from glider_ros.model.sensors import surface_reading
from glider_ros.model.surface import SurfacePhase, dive_state
from glider_ros.model.track import MissionTrack, track_from_result
from glider_ros.model.water_frame import WaterFrameGuidance
from glider_ros.model.waypoint_guidance import WaypointGuidance
from glider_ros.model.waypoint_metrics import leg_ends, waypoint_metrics

__all__ = [
    "BATTERY_EMPTY",
    "MAX_RATE",
    "MAX_SPEED",
    "SURFACE_BREACH",
    "ClosedLoop",
    "GlideSet",
    "Mission",
    "MissionResult",
    "battery_empty_halt",
    "battery_meter",
    "build_ctd",
    "build_glide_set",
    "build_mission",
    "diverged",
    "equilibrium_setpoints",
    "halt_reason",
    "halt_stop",
    "initial_state",
]

IVP_RTOL = 1e-12  # solve_ivp tolerances of the accuracy mode
IVP_ATOL = 1e-12
MAX_SPEED = 5.0  # m/s: a faster state counts as diverged
MAX_RATE = 5.0  # rad/s: a body rate above this counts as diverged
#: m: the model has no free surface; a glider this far above it (z < -SURFACE_BREACH) has left
#: the water without guidance ending the mission (guidance lost: the controller's abort glide)
SURFACE_BREACH = 1.0
BATTERY_EMPTY = "battery empty"  # how the halt of an empty battery starts


def diverged(x: Sequence[float], model: ModelDescription, max_speed: float = MAX_SPEED,
             max_rate: float = MAX_RATE) -> str:
    """Why the state of ``model`` (X3 or X2) counts as diverged ('' if it does not): not
    finite, speed above ``max_speed`` (m/s) or body rate above ``max_rate`` (rad/s)."""
    if not all(math.isfinite(c) for c in x):
        return "not finite"
    speed, rate = model.speed(x), model.rate(x)
    if speed > max_speed:
        return f"diverged (speed {speed:.3g} m/s > max_speed {max_speed:g})"
    if rate > max_rate:
        return f"diverged (body rate {rate:.3g} rad/s > max_rate {max_rate:g})"
    return ""


def battery_empty_halt(t: float) -> str:
    """The halt of a battery that ran out at ``t`` s (the simulator's words, which the
    mission runner reads: :func:`halt_stop`)."""
    return f"{BATTERY_EMPTY} at t = {t:.1f} s: the actuators stopped (pump off, shifter holding)"


def halt_stop(halt: str) -> OutcomeReason:
    """The outcome reason of a run halted for ``halt`` (:func:`battery_empty_halt` or any
    other halt)."""
    return OutcomeReason.BATTERY_EMPTY if halt.startswith(BATTERY_EMPTY) \
        else OutcomeReason.HALTED


def halt_reason(x: Sequence[float], model: ModelDescription, max_speed: float = MAX_SPEED,
                max_rate: float = MAX_RATE) -> str:
    """:func:`diverged`, or 'above the surface (depth z m)' when z < -``SURFACE_BREACH``;
    '' if the integration may go on."""
    why = diverged(x, model, max_speed, max_rate)
    if why:
        return why
    z = model.depth(x)
    if z < -SURFACE_BREACH:
        return f"above the surface (depth {z:.1f} m)"
    return ""


@dataclass(frozen=True)
class GlideSet:
    """Equilibria of the course indices and their :class:`GlideTable` of set-points."""

    down: Equilibrium
    up: Equilibrium
    spiral: Equilibrium | None
    table: GlideTable


def _entry(eq: Equilibrium) -> tuple[float, tuple[float, float, float], float]:
    return (eq.xi, eq.r_p, eq.m_b)


@functools.lru_cache(maxsize=64)
def build_glide_set(veh: Vehicle, cfg: GuidanceConfig, model: str) -> GlideSet:
    """Equilibria the guidance steers to (thesis §4.1.2, §4.2.2).

    Down glides: ξ_down at speed V_d (fixes m_bd); up glides: ξ_up with m_bu of the same
    |m_0| (``opposite_ballast``); 3D final spiral: ξ_up, roll ``spiral_roll_deg``, ballast m_bu.
    r_P3 = ``guidance.r_p3`` throughout. Cached (all three arguments and the result are
    immutable): a sweep over targets and currents solves them once per vehicle.
    """
    down = straight_glide(veh, cfg.xi_down, V=cfg.V_d, r_p3=cfg.r_p3)
    m_bu = opposite_ballast(veh, down.m_b)
    up = straight_glide(veh, cfg.xi_up, m_b=m_bu, r_p3=cfg.r_p3)
    spiral = None
    if model == "3d":
        spiral = spiral_glide(veh, cfg.xi_up, phi=cfg.spiral_roll, m_b=m_bu, r_p3=cfg.r_p3)
    table = GlideTable(_entry(down), _entry(up), None if spiral is None else _entry(spiral))
    return GlideSet(down, up, spiral, table)


def water_speed(glides: GlideSet) -> float:
    """Horizontal speed through the water of the slower straight leg, V cos ξ (m/s): what
    the guidance counts on against a current."""
    return min(g.V * math.cos(g.xi) for g in (glides.down, glides.up))


def equilibrium_setpoints(glides: GlideSet, model: str, heading_gain: float
                          ) -> list[tuple[GlideMode, Equilibrium, Setpoint]]:
    """(course index, equilibrium, set-point) for each glide of ``glides``, the set-point as
    :class:`~glider_ros.model.guidance.Guidance3D` holds it there with ψ_d = 0: heading hold
    with gain ``heading_gain`` (m/rad) on the 3D straight legs, off on the spiral and in 2D.
    The points of the stability analysis of thesis §3.3."""
    out = []
    for mode, eq in ((GlideMode.DOWN, glides.down), (GlideMode.UP, glides.up),
                     (GlideMode.SPIRAL_UP, glides.spiral)):
        if eq is None:
            continue
        hold = model == "3d" and mode != GlideMode.SPIRAL_UP
        out.append((mode, eq, Setpoint(mode, eq.xi, eq.r_p, eq.m_b, 0.0, hold,
                                       heading_gain if hold else 0.0)))
    return out


def initial_state(sc: Scenario, glides: GlideSet) -> tuple[float, ...]:
    """Initial state (X3 or X2) of a scenario (``initial:`` section, see ``InitialConfig``)."""
    ini = sc.initial
    veh = sc.vehicle
    m_b = glides.down.m_b if ini.m_b is None else ini.m_b
    pos = ini.position_ned
    psi = 0.0
    if sc.target is not None:
        tgt = sc.target.position_ned
        psi = math.atan2(tgt[1] - pos[1], tgt[0] - pos[0])
    psi += math.radians(ini.yaw_offset_deg)
    if ini.kind == "glide":
        eq = straight_glide(veh, math.radians(ini.xi_deg), m_b=m_b, r_p3=sc.guidance.r_p3)
        if sc.info.model == "planar":
            return eq.state_planar(pos[0], pos[2])
        return eq.state3d(pos, psi)
    theta, phi = math.radians(ini.theta_deg), math.radians(ini.phi_deg)
    if sc.info.model == "planar":
        return state_planar_from_parts(pos[0], pos[2], theta, ini.omega_frd[1], ini.v_frd[0],
                                       ini.v_frd[2], ini.r_p[0], ini.r_p[2], ini.r_p_dot[0],
                                       ini.r_p_dot[2], m_b, veh)
    q = quat_from_euler(psi, theta, phi)
    return state3d_from_parts(pos, q, ini.omega_frd, ini.v_frd, ini.r_p, ini.r_p_dot, m_b, veh)


class ClosedLoop:
    """One control period at a time (module docstring), shared by headless runs and nodes.

    Parameters
    ----------
    veh : Vehicle
    model : {'3d', 'planar'}
    controller : Controller
    guidance : Guidance2D, Guidance3D or ScheduleGuidance
    timing : TimingConfig
    x0 : sequence of float
        Initial state X3 or X2.
    t0 : float
        Initial time (s).
    integrator : {'rk4', 'dop853'}
        Fixed-step RK4 (the simulator's) or ``solve_ivp`` DOP853 at rtol = atol = 1e-12 over
        each held segment (accuracy reference; still water only).
    current : Current, optional
        The water the model flies through (the truth); None = still water, the thesis' path.
    onboard : Onboard, optional
        Sensors and navigator (step 1 of the module docstring); None = the truth, unsampled.
    surface : SurfacePhase, optional
        The surface phase between dives (3D with a surfacing policy); None = never afloat.
    dive : Equilibrium, optional
        The down glide a mission begun at the surface starts on (:meth:`mission_begins`);
        None = from the state as it is.
    ctd : CTD, optional
        The synthetic CTD, sampled every ``ctd_every`` periods at step 1 (its samples in
        :attr:`ctd_samples`); None = no CTD.
    meter : EnergyMeter, optional
        The battery, accounted every period (:meth:`account`); below its limit
        (``energy.end_below``) the guidance is told at each sample
        (:meth:`~glider_ros.model.guidance.Guidance3D.battery_low`); :class:`Mission`
        halts when it is empty. None = not accounted.
    """

    def __init__(self, veh: Vehicle, model: str, controller: Controller,
                 guidance: Guidance2D | Guidance3D | ScheduleGuidance | WaterFrameGuidance,
                 timing: TimingConfig, x0: Sequence[float], t0: float = 0.0,
                 integrator: str = "rk4",
                 current: Current | None = None, onboard: Onboard | None = None,
                 surface: SurfacePhase | None = None, meter: EnergyMeter | None = None,
                 ctd: CTD | None = None, ctd_every: int = 1,
                 dive: Equilibrium | None = None) -> None:
        if integrator not in ("rk4", "dop853"):
            raise ValueError(f"integrator must be 'rk4' or 'dop853', got {integrator!r}")
        if integrator == "dop853" and current is not None:
            raise ValueError("the dop853 reference integrates still water only")
        self.veh = veh
        self.model = model
        self.description = describe(model)
        self.current = current
        self.controller = controller
        self.guidance = guidance
        self.timing = timing
        self.integrator = integrator
        self.x: tuple[float, ...] = tuple(float(c) for c in x0)
        self.t0 = t0
        self.k = 0
        self.setpoint: Setpoint = guidance.hold_setpoint()
        self.command: Command | None = None
        self.onboard = onboard
        self.surface = surface
        self.dive = dive
        self._dive_next = False  # the next step inflects onto ``dive`` (mission_begins)
        self.meter = meter
        self.ctd, self.ctd_every = ctd, ctd_every
        self.ctd_samples: list[CTDSample] = []

    @property
    def t(self) -> float:
        """Time of the current sample (s)."""
        return self.t0 + self.k * self.timing.control_period

    def sample(self) -> Command:
        """Steps 1–3 of the module docstring at the current sample: guidance if due, then the
        command (not yet integrated)."""
        x, t = self.x, self.t
        seen = x
        if self.onboard is not None:
            afloat = self.surface is not None and self.surface.afloat
            seen = self.onboard.step(self.k, t, x, afloat)
            if isinstance(self.guidance, Guidance3D):
                self.onboard.brief(self.guidance)
        if self.ctd is not None and self.k % self.ctd_every == 0:
            north, east, down = self.description.ned(x)
            self.ctd_samples.append(self.ctd.sample(t, down, north, east))
        if self.meter is not None and self.meter.below_limit:
            self.guidance.battery_low(t, self.meter.fraction)
        if self.k % self.timing.guidance_every == 0:
            self.setpoint = self.guidance.update(t, seen)
        cmd = self.controller.command(seen, self.setpoint)
        self.command = cmd
        return cmd

    def mission_begins(self, k: int, x: Sequence[float]) -> None:
        """A mission begins at sample ``k`` of state ``x`` (the simulator node's, which flies
        one mission after another). A glider that ended the one before at the surface is
        still on its climb there, and held on it would fly out of the water (the model has
        no free surface): its next step inflects onto the down glide at the same point and
        heading, the state a mission starts from (as :class:`SurfacePhase` after a fix)."""
        afloat = self.surface is not None and self.surface.afloat
        self._dive_next = (k > 0 and self.dive is not None and not afloat
                           and self.guidance.at_surface(self.description.depth(x)))

    def advance(self, x: tuple[float, ...], cmd: Command) -> tuple[float, ...]:
        """The state one control period after ``x`` with ``cmd`` held: integrated, the
        surface phase's while afloat for a fix, or the dive of :meth:`mission_begins`."""
        if self._dive_next:
            self._dive_next = False
            assert self.dive is not None
            return dive_state(x, self.dive, self.description)
        nxt = None
        if self.surface is not None:
            nxt = self.surface.next_state(x, self.t, self.setpoint.mode,
                                          self.timing.control_period)
        return self.integrate(x, cmd) if nxt is None else nxt

    def step(self) -> Command:
        """Run one control period (steps 1–4 of the module docstring); returns the command
        that was held over it."""
        cmd = self.sample()
        x = self.x
        self.x = self.advance(x, cmd)
        self.account(x, self.x)
        self.k += 1
        return cmd

    def account(self, x: Sequence[float], x_next: Sequence[float]) -> None:
        """Charge the period from ``x`` to ``x_next`` to the battery (no meter: nothing)."""
        if self.meter is not None:
            d = self.description
            self.meter.step(self.timing.control_period, d.depth(x), x_next[d.m_b] - x[d.m_b],
                            math.dist(x_next[d.r_p], x[d.r_p]), d.depth(x_next))

    def integrate(self, x: tuple[float, ...], cmd: Command,
                  t: float | None = None) -> tuple[float, ...]:
        """The state one control period after ``x`` (at time ``t``, default the current
        sample's) with ``cmd`` held."""
        h, n = self.timing.control_period, self.timing.substeps
        if self.integrator == "dop853":
            from scipy.integrate import solve_ivp  # the accuracy mode only: a costly import

            sol = solve_ivp(ivp_fun(self.veh, cmd.u, cmd.u4,
                                    planar=self.description.planar),
                            (0.0, h), np.asarray(x), method="DOP853", rtol=IVP_RTOL,
                            atol=IVP_ATOL)
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed at t = {self.t}: {sol.message}")
            return tuple(sol.y[:, -1].tolist())
        return self.description.step(x, cmd.u, cmd.u4, self.t if t is None else t, h, n,
                                     self.veh, self.current)


@dataclass
class MissionResult:
    """Time series (one row per control period, the sampled state and the command held
    after it) and events of a mission; ``metrics`` from :mod:`glider_ros.model.metrics`.

    ``complete``: the guidance ended the mission (COMPLETE); ``outcome`` and
    ``outcome_reason`` as :mod:`glider_ros.model.outcome`; ``miss_distance`` (m) the
    guidance's closest sampled approach of a reached or missed pass; ``halt`` why the
    integration stopped ('' if it did not).
    """

    name: str
    model: str
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    u: NDArray[np.float64]
    u4: NDArray[np.float64]
    r_p_d: NDArray[np.float64]
    omega: NDArray[np.float64]
    mode: NDArray[np.int64]
    psi_d: NDArray[np.float64]
    events: list[GuidanceEvent]
    target_ned: tuple[float, float, float] | None
    complete: bool
    outcome: Outcome = Outcome.NONE
    outcome_reason: OutcomeReason = OutcomeReason.NONE
    miss_distance: float = math.nan
    halt: str = ""
    mission_state: NDArray[np.int64] | None = None  # after each sample (None: not recorded)
    xi_d: NDArray[np.float64] | None = None  # rad, set-point in effect (None: not recorded)
    metrics: dict[str, Any] = field(default_factory=dict)
    current_ne: NDArray[np.float64] | None = None  # m/s at each sample; None: still water
    #: (N, 3) m NED, the guidance's target after each sample (None: ``target_ned`` throughout)
    target_series: NDArray[np.float64] | None = None
    target_moves: bool = False  # a target fixed in the water (metrics: to where it is)


class Mission:
    """A :class:`ClosedLoop` run to completion with recording.

    The run ends when the guidance reports COMPLETE (after one last sample), when the state
    halts (:func:`halt_reason`) or at ``time_limit`` (s): a TIMEOUT, except for a glide
    schedule, whose end the time limit is (FINISHED). With a ``route`` (legs of a waypoint
    mission, :mod:`glider_ros.model.mission`) the guidance flies it instead of the target.
    """

    def __init__(self, name: str, loop: ClosedLoop, time_limit: float,
                 target_ned: tuple[float, float, float] | None,
                 guidance_cfg: GuidanceConfig, energy: EnergyConfig | None = None,
                 route: Iterable[Leg] | None = None) -> None:
        self.name = name
        self.route = route
        self.loop = loop
        self.time_limit = time_limit
        self.target_ned = target_ned
        self.guidance_cfg = guidance_cfg
        self.energy = energy  # None: no energy metrics
        self._rows: list[tuple[float, tuple[float, ...], Command, Setpoint, int,
                               tuple[float, float, float] | None]] = []

    def start(self) -> None:
        """Hand the target (or schedule) to the guidance from the initial state."""
        guidance = self.loop.guidance
        if self.route is not None and isinstance(guidance, WaypointGuidance):
            guidance.set_mission(self.loop.t, self.route, self.loop.x)
            return
        tgt = self.target_ned if self.target_ned is not None else (0.0, 0.0, 0.0)
        guidance.set_target(self.loop.t, tgt, self.loop.x)

    def run(self) -> MissionResult:
        """Start, step until COMPLETE, a halt or the time limit, and return the result."""
        self.start()
        loop = self.loop
        rows = self._rows
        guidance = loop.guidance
        desc = loop.description
        n_max = math.floor(self.time_limit / loop.timing.control_period + 1e-9)
        halt = ""
        for _ in range(n_max):
            t, x = loop.t, loop.x
            cmd = loop.sample()
            x_next = loop.advance(x, cmd)
            halt = diverged(x_next, desc)
            if not halt:  # a diverged state is refused, as the simulator node does
                loop.account(x, x_next)
                loop.x, loop.k = x_next, loop.k + 1
            rows.append((t, x, cmd, loop.setpoint, int(guidance.mission_state),
                         guidance.target_ned))
            if guidance.mission_state == MissionState.COMPLETE:
                break
            halt = halt or halt_reason(loop.x, desc)
            if halt:
                halt = f"state {halt} at t = {t + loop.timing.control_period:.1f} s"
                break
            if loop.meter is not None and loop.meter.empty:  # as the simulator node halts
                halt = battery_empty_halt(t + loop.timing.control_period)
                break
        return self.finish(self._result(guidance.mission_state == MissionState.COMPLETE, halt))

    def finish(self, res: MissionResult) -> MissionResult:
        """Add the metrics (and in moving water the current's) to ``res``, this mission's
        result (of :meth:`run` or of the compiled loop, ``glider_ros.model.fast``)."""
        loop, guidance = self.loop, self.loop.guidance
        schedule = isinstance(guidance, ScheduleGuidance) and not res.halt
        stop = halt_stop(res.halt) if res.halt else OutcomeReason.TIME_LIMIT
        res.outcome, res.outcome_reason = (Outcome.FINISHED, OutcomeReason.NONE) if schedule \
            else final_outcome(res.complete, guidance.outcome, guidance.outcome_reason, stop)
        res.miss_distance = guidance.miss_distance
        cfg = self.guidance_cfg
        track = track_from_result(res)
        res.metrics = mission_metrics(track, (cfg.d_min, cfg.d_max), cfg.surface_depth)
        current = loop.current
        if current is not None:
            res.current_ne = current_along(current, track, self.target_ned, res.metrics)
            if guidance.unreachable is not None:
                res.metrics["unreachable_against_current"] = dict(guidance.unreachable)
        via = ()  # a waypoint mission's distance made good runs through its legs' ends
        if self.route is not None and isinstance(guidance, WaypointGuidance):
            res.metrics["waypoints"] = waypoint_metrics(track, guidance.legs)
            via = leg_ends(track)
        if loop.onboard is not None:
            res.metrics.update(loop.onboard.metrics(res.t, res.current_ne))
        if self.energy is not None and len(res.t):
            res.metrics["energy"] = energy_metrics(
                self.energy, loop.veh.g, res.t, track.pos_ned, track.m_b, track.r_p,
                cfg.surface_depth, cfg.d_min, via)
        return res

    def _result(self, complete: bool, halt: str) -> MissionResult:
        rows = self._rows
        return MissionResult(
            name=self.name,
            model=self.loop.model,
            t=np.array([r[0] for r in rows]),
            x=np.array([r[1] for r in rows]),
            u=np.array([r[2].u for r in rows]),
            u4=np.array([r[2].u4 for r in rows]),
            r_p_d=np.array([r[2].r_p_d for r in rows]),
            omega=np.array([r[2].omega for r in rows]),
            mode=np.array([int(r[3].mode) for r in rows], dtype=np.int64),
            psi_d=np.array([r[3].psi_d for r in rows]),
            mission_state=np.array([r[4] for r in rows], dtype=np.int64),
            xi_d=np.array([r[3].xi_d for r in rows]),
            target_series=None if self.route is None and not isinstance(
                self.loop.guidance, WaterFrameGuidance) else np.array(
                [r[5] if r[5] is not None else (math.nan,) * 3 for r in rows],
                dtype=float).reshape(len(rows), 3),
            events=list(self.loop.guidance.events),
            target_ned=self.target_ned,
            target_moves=isinstance(self.loop.guidance, WaterFrameGuidance),
            complete=complete,
            halt=halt,
        )


def current_along(current: Current, track: MissionTrack,
                  target_ned: tuple[float, float, float] | None,
                  metrics: dict[str, Any]) -> NDArray[np.float64]:
    """The true water velocity (N, 2) m/s north, east at each sample of ``track``; adds
    the current's metrics (drift, cross-track error: :func:`current_metrics`, to
    ``target_ned``) to ``metrics``, the mission metrics of the track."""
    pos = track.pos_ned
    truth = current.velocities(track.t, pos)
    metrics.update(current_metrics(track.t, pos, truth, target_ned,
                                   metrics.get("closest_approach_time_s")))
    return truth


def water_metrics(sc: Scenario, track: MissionTrack,
                  metrics: dict[str, Any]) -> NDArray[np.float64] | None:
    """:func:`current_along` with the scenario's current (None in still water) and target:
    the mission runner's, on the track it received."""
    if sc.current is None:
        return None
    current = build_current(sc.current, sc.datum, config_dir())
    target = None if sc.target is None else sc.target.position_ned
    return current_along(current, track, target, metrics)


def _schedule_guidance(sc: Scenario, glides: GlideSet) -> ScheduleGuidance:
    assert sc.schedule is not None
    steps = []
    for t, xi_deg in zip(sc.schedule.t, sc.schedule.xi_deg, strict=True):
        xi = math.radians(xi_deg)
        m_b = glides.down.m_b if xi < 0.0 else glides.up.m_b
        eq = straight_glide(sc.vehicle, xi, m_b=m_b, r_p3=sc.guidance.r_p3)
        mode = GlideMode.DOWN if xi < 0.0 else GlideMode.UP
        steps.append((t, Setpoint(mode, eq.xi, eq.r_p, eq.m_b)))
    return ScheduleGuidance(sc.guidance, steps, sc.info.time_limit)


def battery_meter(sc: Scenario) -> EnergyMeter:
    """A full battery of the scenario's ``energy:`` figures (a fresh account)."""
    return EnergyMeter(sc.energy, sc.vehicle.g, sc.guidance.surface_depth, sc.guidance.d_min)


def build_ctd(sc: Scenario, timing: TimingConfig | None = None,
              current: Current | None = None) -> tuple[CTD | None, int]:
    """The scenario's synthetic CTD (None without a ``ctd:`` section) and its sample period
    in control periods: T and S from the gridded ``current`` when its file holds them
    (checked at the start), else from the ``ctd:`` profile."""
    if sc.ctd is None or sc.datum is None:
        return None, 1
    every = round(sc.ctd.period / (timing or sc.timing).control_period)
    gridded = None
    grid = current.base if isinstance(current, TidalCurrent) else current  # tides on top
    if isinstance(grid, GriddedCurrent):
        gridded = GriddedWater.open(grid)
        if gridded is not None:
            gridded.check_start(0.0, *sc.initial.position_ned)
    return CTD(sc.ctd, sc.datum.latitude_deg, sc.datum.longitude_deg, gridded), every


def build_mission(sc: Scenario, integrator: str = "rk4",
                  timing: TimingConfig | None = None,
                  plan: MissionPlan | None = None) -> Mission:
    """The :class:`Mission` of a scenario (optionally with another integrator or timing), or
    of the waypoint mission ``plan`` flown over it (``sc`` already
    :func:`~glider_ros.model.mission.apply_mission`-ed)."""
    glides = build_glide_set(sc.vehicle, sc.guidance, sc.info.model)
    nav = sc.navigation
    policy = nav.policy if nav.policy.active else None
    guidance: Guidance2D | Guidance3D | ScheduleGuidance | WaterFrameGuidance
    if sc.schedule is not None:
        guidance = _schedule_guidance(sc, glides)
    elif sc.info.model == "planar":
        guidance = Guidance2D(sc.guidance, glides.table)
    else:
        guidance = WaypointGuidance(sc.guidance, glides.table, policy)
    ctrl = Controller(sc.vehicle, sc.control, sc.info.model)
    x0 = initial_state(sc, glides)
    current = build_current(sc.current, sc.datum, config_dir())
    if current is not None:
        current.check_position(*sc.initial.position_ned, "start")
        if sc.target is not None:
            current.check_position(*sc.target.position_ned, "target")
        assert sc.current is not None
        if sc.current.target_drifts:
            if nav.estimate:
                raise GliderConfigError("current.target_drifts: not on the navigator's "
                                        "estimate (navigation.source truth)")
            guidance = WaterFrameGuidance(guidance, describe(sc.info.model),
                                          (sc.current.north, sc.current.east, 0.0))
        elif not nav.estimate:  # on the estimate the navigator's current is flown (Onboard)
            guidance.set_current_estimate(forecast_of(sc.current, current),
                                          water_speed(glides), sc.current.min_speed_made_good)
    timing = timing or sc.timing
    onboard = surface = None
    if nav.onboard:
        onboard = Onboard(nav, sc.sensors, sc.vehicle, timing.control_period,
                          sc.initial.position_ned, water_speed=water_speed(glides),
                          min_made_good=0.0 if sc.current is None
                          else sc.current.min_speed_made_good)
    if nav.onboard and sc.info.model == "3d":  # a mission may surface for fixes (action)
        surface = SurfacePhase(sc.vehicle, glides.down, current)
    if nav.estimate:  # the depth flown is the pressure's: the surface reads deeper than 0
        guidance.surface_tolerance = surface_reading(sc.sensors)
    # the battery is accounted as it flies (its limit, an empty battery), as the simulator's
    meter = battery_meter(sc)
    ctd, ctd_every = build_ctd(sc, timing, current)
    loop = ClosedLoop(sc.vehicle, sc.info.model, ctrl, guidance, timing, x0,
                      integrator=integrator, current=current, onboard=onboard, surface=surface,
                      meter=meter, ctd=ctd, ctd_every=ctd_every, dive=glides.down)
    target = None if sc.target is None else sc.target.position_ned
    route = None
    if plan is not None:
        start = sc.initial.position_ned
        route = plan.route(sc.datum, (start[0], start[1]))
    return Mission(plan.name if plan is not None else sc.name, loop, sc.info.time_limit,
                   target, sc.guidance, sc.energy, route)
