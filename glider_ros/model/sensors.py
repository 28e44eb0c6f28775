"""What a glider measures: pressure, attitude, compass heading, GPS at the surface.

Pure, seeded and deterministic: :class:`Sensors` draws every noise sample from its own
numpy ``Generator`` (PCG64), one stream per sensor spawned from ``sensors.seed``, so the same
seed gives the same samples whatever else is sampled, in the headless loop and in the graph.
``sensors.noise: false`` switches every noise, bias and quantisation off (exact tests).

* **Pressure** (Pa, absolute): p = p_atm + ρ g z + bias + n, n ~ N(0, σ_p²), rounded to the
  resolution. :func:`depth_from_pressure` inverts the same hydrostatic law (constant density,
  no compressibility: below 1 cm error over the 0–200 m of these gliders' depth range for the
  density figure used both ways).
* **Attitude** (rad): roll and pitch with white noise σ_att; **heading** (NED yaw) with white
  noise σ_ψ and a constant bias b_ψ (an uncompensated compass deviation).
* **GPS** (m, NED about the ``odom`` origin; the graph converts to WGS84 with the
  ``datum:``): no fix under water; at the surface the receiver needs
  ``gps_acquisition_time`` of continuous sky view, then gives one fix every ``gps_period``,
  horizontal noise N(0, σ_gps²) per axis.

Rates: pressure, attitude and heading every ``sample_period``, GPS every ``gps_period``
(both integer multiples of the control period). The defaults and their sources are listed
in docs/MODEL.md "Sensors".
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numpy as np

from glider_ros.model.frames import euler_from_quat, wrap_angle
from glider_ros.model.params import NON_NEGATIVE, POSITIVE, GliderConfigError, param

__all__ = [
    "AttitudeSample",
    "GpsFix",
    "GpsReceiver",
    "SensorConfig",
    "SensorSample",
    "Sensors",
    "depth_from_pressure",
    "periods_per",
    "surface_reading",
]

_STREAMS = ("pressure", "attitude", "heading", "gps")  # one noise stream each, in this order


@dataclasses.dataclass(frozen=True)
class SensorConfig:
    """The ``sensors:`` section (module docstring; defaults: docs/MODEL.md "Sensors")."""

    noise: bool = param("-", "false: every noise, bias and quantisation off", default=True)
    seed: int = param("-", "seed of the noise streams", default=1)
    sample_period: float = param("s", "pressure, attitude and compass sample period",
                                 check=POSITIVE, default=0.1)
    pressure_noise: float = param("Pa", "pressure noise, standard deviation",
                                  check=NON_NEGATIVE, default=100.0)
    pressure_bias: float = param("Pa", "constant pressure offset", default=500.0)
    pressure_resolution: float = param("Pa", "pressure quantisation step (0: none)",
                                       check=NON_NEGATIVE, default=400.0)
    attitude_noise_deg: float = param("deg", "roll and pitch noise, standard deviation",
                                      check=NON_NEGATIVE, default=0.2)
    heading_noise_deg: float = param("deg", "compass noise, standard deviation",
                                     check=NON_NEGATIVE, default=1.0)
    heading_bias_deg: float = param("deg", "constant compass bias", default=1.0)
    gps_noise: float = param("m", "GPS horizontal noise per axis, standard deviation",
                             check=NON_NEGATIVE, default=3.0)
    gps_acquisition_time: float = param("s", "surface time before the first fix",
                                        check=NON_NEGATIVE, default=30.0)
    gps_period: float = param("s", "period of the fixes once acquired", check=POSITIVE,
                              default=1.0)
    water_density: float = param("kg/m^3", "density of the hydrostatic law", check=POSITIVE,
                                 default=1025.0)
    atmospheric_pressure: float = param("Pa", "pressure at the surface", check=POSITIVE,
                                        default=101325.0)
    gravity: float = param("m/s^2", "gravity of the hydrostatic law", check=POSITIVE,
                           default=9.81)

    def __post_init__(self) -> None:
        if self.seed < 0:
            raise GliderConfigError(f"sensors.seed must be >= 0 (got {self.seed})")

    @property
    def pressure_per_metre(self) -> float:
        """ρ g (Pa/m)."""
        return self.water_density * self.gravity


def periods_per(period: float, control_period: float, what: str) -> int:
    """``period`` as a whole number of control periods (refused otherwise)."""
    ratio = period / control_period
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
        raise GliderConfigError(f"{what} ({period} s) must be an integer multiple of "
                                f"timing.control_period ({control_period} s)")
    return round(ratio)


def depth_from_pressure(p: float, cfg: SensorConfig) -> float:
    """Depth z (m, down) of an absolute pressure p (Pa) by the hydrostatic law."""
    return (p - cfg.atmospheric_pressure) / cfg.pressure_per_metre


def surface_reading(cfg: SensorConfig) -> float:
    """Deepest depth (m) the pressure sensor reads for a glider at the surface (z = 0): its
    bias, three standard deviations of its noise and half its resolution step, through the
    hydrostatic law (0 with ``noise`` off). A glider flying measured depth is at the surface
    once it reads no deeper than this (docs/MODEL.md "Surface phase")."""
    if not cfg.noise:
        return 0.0
    worst = abs(cfg.pressure_bias) + 3.0 * cfg.pressure_noise + 0.5 * cfg.pressure_resolution
    return worst / cfg.pressure_per_metre


class AttitudeSample(NamedTuple):
    """Measured attitude (rad): roll φ, pitch θ, heading ψ (NED yaw, thesis eq. 2.11)."""

    roll: float
    pitch: float
    heading: float


class GpsFix(NamedTuple):
    """A GPS fix: time (s) and horizontal position (m, NED about the odom origin)."""

    t: float
    north: float
    east: float


class SensorSample(NamedTuple):
    """What the sensors give at one control period; None where nothing is due."""

    t: float
    pressure: float | None  # Pa, absolute
    attitude: AttitudeSample | None
    fix: GpsFix | None


class GpsReceiver:
    """Fixes only at the surface, after ``gps_acquisition_time`` of continuous sky view."""

    def __init__(self, cfg: SensorConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self._rng = rng
        self._surfaced_at: float | None = None

    def update(self, t: float, north: float, east: float, at_surface: bool, due: bool
               ) -> GpsFix | None:
        """The fix at time t (s) of the true position (m) if one is ``due``, or None (under
        water, still acquiring, or not due). Called every control period: the acquisition
        clock restarts whenever the glider is under water."""
        if not at_surface:
            self._surfaced_at = None
            return None
        if self._surfaced_at is None:
            self._surfaced_at = t
        if not due or t - self._surfaced_at < self.cfg.gps_acquisition_time - 1e-9:
            return None
        if not self.cfg.noise:
            return GpsFix(t, north, east)
        dn, de = self._rng.normal(0.0, self.cfg.gps_noise, 2)
        return GpsFix(t, north + float(dn), east + float(de))


class Sensors:
    """The glider's sensor suite, sampled once per control period (module docstring).

    Parameters
    ----------
    cfg : SensorConfig
    control_period : float
        s; the sample and GPS periods are whole multiples of it.
    """

    def __init__(self, cfg: SensorConfig, control_period: float) -> None:
        self.cfg = cfg
        self.sample_every = periods_per(cfg.sample_period, control_period,
                                        "sensors.sample_period")
        self.gps_every = periods_per(cfg.gps_period, control_period, "sensors.gps_period")
        rngs = [np.random.Generator(np.random.PCG64(s))
                for s in np.random.SeedSequence(cfg.seed).spawn(len(_STREAMS))]
        self._rng = dict(zip(_STREAMS, rngs, strict=True))
        self.gps = GpsReceiver(cfg, self._rng["gps"])

    def pressure(self, depth: float) -> float:
        """Absolute pressure (Pa) measured at depth z (m)."""
        cfg = self.cfg
        p = cfg.atmospheric_pressure + cfg.pressure_per_metre * depth
        if not cfg.noise:
            return p
        p += cfg.pressure_bias + float(self._rng["pressure"].normal(0.0, cfg.pressure_noise))
        if cfg.pressure_resolution > 0.0:
            p = round(p / cfg.pressure_resolution) * cfg.pressure_resolution
        return p

    def attitude(self, quaternion: tuple[float, float, float, float]) -> AttitudeSample:
        """Measured roll, pitch (IMU) and heading (compass) of the true attitude (rad)."""
        psi, theta, phi = euler_from_quat(quaternion)
        cfg = self.cfg
        if not cfg.noise:
            return AttitudeSample(phi, theta, psi)
        s_att = math.radians(cfg.attitude_noise_deg)
        d_phi, d_theta = self._rng["attitude"].normal(0.0, s_att, 2)
        d_psi = float(self._rng["heading"].normal(0.0, math.radians(cfg.heading_noise_deg)))
        return AttitudeSample(phi + float(d_phi), theta + float(d_theta),
                              wrap_angle(psi + math.radians(cfg.heading_bias_deg) + d_psi))

    def sample(self, k: int, t: float, position_ned: tuple[float, float, float],
               quaternion: tuple[float, float, float, float], at_surface: bool
               ) -> SensorSample:
        """Everything due at control period k (time t, s) for the true position (NED, m)
        and attitude (unit quaternion body → NED); GPS only ``at_surface``."""
        due = k % self.sample_every == 0
        p = self.pressure(position_ned[2]) if due else None
        att = self.attitude(quaternion) if due else None
        fix = self.gps.update(t, position_ned[0], position_ned[1], at_surface,
                              k % self.gps_every == 0)
        return SensorSample(t, p, att, fix)
