"""Energy of a glider mission by consumer: buoyancy pump, mass shifter, hotel load, surface
communications (docs/MODEL.md "Energy"; figures and their sources there).

- **Pump.** Pumping ballast water out (ṁ_b < 0, the glider gets lighter) works against the
  sea pressure: the hydraulic power p Q with the gauge pressure p = ρ g z and the volume
  rate Q = |ṁ_b| / ρ, i.e. g z |ṁ_b|, over the pump's efficiency η; taking water in
  (ṁ_b > 0) is done by the sea pressure through a valve and costs nothing here. Each start
  of the pump (the rate out rising above ``pump_on_rate``) adds ``pump_activation_energy``
  (motor start, valve).
- **Shifter.** ``shifter_energy_per_m`` per metre of travel of the movable mass r_P.
- **Hotel.** ``hotel_power_diving`` under water, ``hotel_power_surface`` at the surface
  (z ≤ ``surface_depth``).
- **Communications.** ``comms_power`` for ``comms_time`` at each surfacing (a crossing of
  ``surface_depth`` from below after the glider has been below ``d_min``), charged at once.

One formula per interval (:func:`interval_energy`) serves both the batch over a whole mission
(:func:`mission_energy`) and the running meter of the simulator node (:class:`EnergyMeter`),
so the graph's battery and the headless figures agree.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, param

__all__ = [
    "CONSUMERS",
    "EnergyConfig",
    "EnergyMeter",
    "EnergyUse",
    "endurance",
    "energy_metrics",
    "interval_energy",
    "made_good_m",
    "mission_energy",
]

WH = 3600.0  # J per Wh
#: consumers in the order the summaries list them
CONSUMERS = ("pump", "shifter", "hotel", "comms")


@dataclass(frozen=True)
class EnergyConfig:
    """The ``energy:`` section of a vehicle file (defaults: the Slocum-class figures of
    docs/MODEL.md "Energy")."""

    pump_efficiency: float = param("-", "hydraulic work / electrical energy of the pump",
                                   check=POSITIVE, default=0.22)
    pump_activation_energy: float = param("J", "energy per start of the pump",
                                          check=NON_NEGATIVE, default=5.0)
    pump_on_rate: float = param("kg/s", "ballast rate out above which the pump runs",
                                check=POSITIVE, default=1e-6)
    shifter_energy_per_m: float = param("J/m", "energy per metre of movable-mass travel",
                                        check=NON_NEGATIVE, default=440.0)
    hotel_power_diving: float = param("W", "hotel load under water", check=NON_NEGATIVE,
                                      default=0.5)
    hotel_power_surface: float = param("W", "hotel load at the surface",
                                       check=NON_NEGATIVE, default=0.5)
    comms_power: float = param("W", "power of the satellite modem in a call",
                               check=NON_NEGATIVE, default=1.0)
    comms_time: float = param("s", "call time per surfacing", check=NON_NEGATIVE,
                              default=600.0)
    battery_capacity_wh: float = param("Wh", "energy of the full battery", check=POSITIVE,
                                       default=12167.0)
    battery_voltage: float = param("V", "nominal battery voltage", check=POSITIVE,
                                   default=15.0)
    initial_charge: float = param("-", "state of charge at the mission start (0-1]",
                                  check=POSITIVE, default=1.0)
    end_below: float = param("-", "surface and end the mission below this state of charge "
                             "(0: never)", check=NON_NEGATIVE, default=0.0)

    def __post_init__(self) -> None:
        if self.pump_efficiency > 1.0:
            raise GliderConfigError(f"energy.pump_efficiency must be <= 1 "
                                    f"(got {self.pump_efficiency})")
        if self.initial_charge > 1.0:
            raise GliderConfigError(f"energy.initial_charge must be <= 1 "
                                    f"(got {self.initial_charge})")
        if self.end_below >= self.initial_charge:
            raise GliderConfigError(f"energy.end_below ({self.end_below}) must be below "
                                    f"energy.initial_charge ({self.initial_charge})")

    @property
    def battery_capacity(self) -> float:
        """Energy of the full battery (J)."""
        return self.battery_capacity_wh * WH

    @property
    def comms_energy(self) -> float:
        """Energy of one call at a surfacing (J)."""
        return self.comms_power * self.comms_time


def interval_energy(cfg: EnergyConfig, gravity: float, dt: ArrayLike, depth: ArrayLike,
                    delta_m_b: ArrayLike, travel: ArrayLike,
                    surface_depth: float = 0.0) -> tuple[Any, Any, Any]:
    """Pump, shifter and hotel energy (J) of intervals of ``dt`` s starting at ``depth`` m
    over which the ballast changed by ``delta_m_b`` kg and the movable mass travelled
    ``travel`` m (scalars or arrays of the same shape; module docstring); ``gravity`` m/s².
    Pump starts and calls are counted by the callers (they need the previous interval).

    The hydraulic work is p ΔV = (ρ g z)(|Δm_b| / ρ) = g z |Δm_b|: the water's density
    cancels. The ballast rate is held over a control period (ṁ_b = u4, eq. 2.9), so Δm_b is
    the rate times the period, and afloat between dives (no pumping) it is zero.
    """
    # written with operators that serve floats (the meter, every control period: no numpy
    # call) and arrays alike
    dt, z, dm, travel = (_values(v) for v in (dt, depth, delta_m_b, travel))
    out = -dm * (dm < 0.0)  # kg pumped out
    pump = gravity * (z * (z > 0.0)) * out / cfg.pump_efficiency
    shifter = cfg.shifter_energy_per_m * travel
    surface = z <= surface_depth
    hotel = (cfg.hotel_power_diving
             + (cfg.hotel_power_surface - cfg.hotel_power_diving) * surface) * dt
    return pump, shifter, hotel


def _values(v: ArrayLike) -> Any:
    """A float as it is, anything else as a float array."""
    return v if isinstance(v, float) else np.asarray(v, dtype=float)


@dataclass
class EnergyUse:
    """Energy spent by consumer (J), pump starts and surfacings counted, over ``time_s``."""

    pump: float = 0.0
    shifter: float = 0.0
    hotel: float = 0.0
    comms: float = 0.0
    pump_starts: int = 0
    surfacings: int = 0
    time_s: float = 0.0

    @property
    def total(self) -> float:
        """All consumers (J)."""
        return self.pump + self.shifter + self.hotel + self.comms

    def by_consumer(self) -> dict[str, float]:
        """Consumer name -> J, in :data:`CONSUMERS` order."""
        return {name: getattr(self, name) for name in CONSUMERS}


def _starts(out_rate: NDArray[np.float64], on_rate: float) -> int:
    """Rises of the rate pumped out (kg/s) above ``on_rate``."""
    on = out_rate > on_rate
    return int(np.count_nonzero(on & ~np.concatenate(([False], on[:-1]))))


def _surfacings(depth: NDArray[np.float64], surface_depth: float, d_min: float) -> int:
    """Crossings of ``surface_depth`` from below after having been below ``d_min``: a
    sample at ``d_min`` or deeper arms the count, the first one at ``surface_depth`` or
    shallower after it counts one surfacing and disarms it."""
    z = np.asarray(depth, dtype=float)
    deep = z >= d_min
    top = ~deep & (z <= surface_depth)
    seq = deep[deep | top]  # the arming (True) and surface (False) samples in order
    return int(np.count_nonzero(seq[:-1] & ~seq[1:]))


def mission_energy(cfg: EnergyConfig, gravity: float, t: ArrayLike, depth: ArrayLike,
                   m_b: ArrayLike, r_p: ArrayLike, surface_depth: float = 0.0,
                   d_min: float = 1.0) -> EnergyUse:
    """The :class:`EnergyUse` of a mission sampled at ``t`` (s): ``depth`` (m), ballast
    ``m_b`` (kg) and ``r_p`` ((N, 3) m) at each sample; ``gravity`` m/s²; ``d_min`` (m) arms
    the surfacing count (the guidance's top of the band)."""
    t = np.asarray(t, dtype=float)
    z = np.asarray(depth, dtype=float)
    dm = np.diff(np.asarray(m_b, dtype=float))
    r = np.asarray(r_p, dtype=float).reshape(len(t), 3)
    if len(t) < 2:
        return EnergyUse()
    dt = np.diff(t)
    travel = np.nan_to_num(np.linalg.norm(np.diff(r, axis=0), axis=1))
    pump, shifter, hotel = interval_energy(cfg, gravity, dt, z[:-1], np.nan_to_num(dm),
                                           travel, surface_depth)
    surf = _surfacings(z, surface_depth, d_min)
    rate_out = np.divide(-dm, dt, out=np.zeros_like(dm), where=dt > 0.0)
    return EnergyUse(pump=float(pump.sum()), shifter=float(shifter.sum()),
                     hotel=float(hotel.sum()), comms=surf * cfg.comms_energy,
                     pump_starts=_starts(rate_out, cfg.pump_on_rate),
                     surfacings=surf, time_s=float(t[-1] - t[0]))


class EnergyMeter:
    """The running account of :func:`mission_energy`, one interval at a time (the simulator
    node's battery).

    Parameters
    ----------
    cfg : EnergyConfig
    gravity : float
        m/s².
    surface_depth, d_min : float
        m, as :func:`mission_energy`.
    """

    def __init__(self, cfg: EnergyConfig, gravity: float, surface_depth: float = 0.0,
                 d_min: float = 1.0) -> None:
        self.cfg = cfg
        self.gravity = gravity
        self.surface_depth, self.d_min = surface_depth, d_min
        self.use = EnergyUse()
        self._pumping = False
        self._armed = False
        #: W, mean over the last interval of the running consumers (a call at a surfacing
        #: is charged at once, not as power)
        self.power = 0.0

    def step(self, dt: float, depth: float, delta_m_b: float, travel: float,
             next_depth: float) -> None:
        """Account one interval of ``dt`` s from a sample at ``depth`` m, over which the
        ballast changed by ``delta_m_b`` kg and r_P travelled ``travel`` m, ending at
        ``next_depth`` m."""
        cfg, use = self.cfg, self.use
        pump, shifter, hotel = (float(e) for e in interval_energy(
            cfg, self.gravity, float(dt), float(depth), float(delta_m_b), float(travel),
            self.surface_depth))
        pumping = dt > 0.0 and -delta_m_b / dt > cfg.pump_on_rate
        starts = int(pumping and not self._pumping)
        self._pumping = pumping
        if depth >= self.d_min:
            self._armed = True
        comms = 0.0
        if self._armed and next_depth <= self.surface_depth:
            self._armed = False
            use.surfacings += 1
            comms = cfg.comms_energy
        use.pump += pump
        use.shifter += shifter
        use.hotel += hotel
        use.comms += comms
        use.pump_starts += starts
        use.time_s += dt
        self.power = (pump + shifter + hotel) / dt if dt > 0.0 else 0.0

    @property
    def remaining(self) -> float:
        """Energy left in the battery (J), never below 0."""
        cap = self.cfg.battery_capacity
        return max(cap * self.cfg.initial_charge - self.use.total, 0.0)

    @property
    def fraction(self) -> float:
        """State of charge (0-1)."""
        return self.remaining / self.cfg.battery_capacity

    @property
    def empty(self) -> bool:
        """Nothing left: the battery cannot power the actuators any more (docs/MODEL.md
        "Energy", the empty battery)."""
        return self.cfg.battery_capacity * self.cfg.initial_charge <= self.use.total

    @property
    def below_limit(self) -> bool:
        """The state of charge is below ``end_below`` (the mission limit)."""
        return self.fraction < self.cfg.end_below


def endurance(cfg: EnergyConfig, use: EnergyUse, made_good_m: float) -> dict[str, Any]:
    """Figures of a mission's :class:`EnergyUse` and its distance made good (m over ground,
    :func:`made_good_m`): energy by consumer (Wh), Wh per km made good, and the endurance projected
    at this duty cycle from a full battery (days and km); None where undefined."""
    wh = {f"energy_{k}_wh": v / WH for k, v in use.by_consumer().items()}
    total = use.total
    out: dict[str, Any] = {**wh, "energy_total_wh": total / WH, "pump_starts": use.pump_starts,
                           "surfacings": use.surfacings,
                           "made_good_km": made_good_m / 1000.0}
    out["wh_per_km"] = total / WH / (made_good_m / 1000.0) if made_good_m > 0.0 else None
    if total > 0.0 and use.time_s > 0.0:
        runs = cfg.battery_capacity / total  # missions like this one on a full battery
        out["mean_power_w"] = total / use.time_s
        out["endurance_days"] = runs * use.time_s / 86400.0
        out["endurance_km"] = runs * made_good_m / 1000.0 if made_good_m > 0.0 else None
    else:
        out.update(mean_power_w=None, endurance_days=None, endurance_km=None)
    return out


def made_good_m(pos_ned: ArrayLike, via: ArrayLike = ()) -> float:
    """Distance made good (m): horizontal, from the first of the positions ``pos_ned``
    ((N, 3) m NED) through the points ``via`` ((K, 3) m NED: where a waypoint mission's
    legs ended, in order) to the last; 0 without positions."""
    pos = np.asarray(pos_ned, dtype=float).reshape(-1, 3)
    if not len(pos):
        return 0.0
    mid = np.asarray(via, dtype=float).reshape(-1, 3)[:, :2]
    points = np.vstack([pos[:1, :2], mid, pos[-1:, :2]])
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def energy_metrics(cfg: EnergyConfig, gravity: float, t: ArrayLike, pos_ned: ArrayLike,
                   m_b: ArrayLike, r_p: ArrayLike, surface_depth: float = 0.0,
                   d_min: float = 1.0, via: ArrayLike = ()) -> dict[str, Any]:
    """:func:`endurance` of :func:`mission_energy` for a track: positions ``pos_ned``
    ((N, 3) m NED) at ``t`` (s), the rest as :func:`mission_energy`; the distance made good
    is :func:`made_good_m` (first sample, the legs' ends ``via`` of a waypoint mission, last
    sample). The metric names of headless runs and bags."""
    pos = np.asarray(pos_ned, dtype=float).reshape(-1, 3)
    use = mission_energy(cfg, gravity, t, pos[:, 2], m_b, r_p, surface_depth, d_min)
    return endurance(cfg, use, made_good_m(pos, via))
