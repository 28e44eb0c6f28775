"""What an export takes from a bag (no ROS running): the CTD samples placed in time and on
WGS84, and their split into profiles (docs/EXPORT.md).

A profile is each half of a dive: a maximal run of CTD samples under water (pressure above
``MIN_PRESSURE``) whose set-point mode in effect glides the same way — down (DOWN, TURN) or
up (UP, SURFACE, SPIRAL_UP); runs of fewer than ``MIN_SAMPLES`` samples are left out (an
inflection, a sample at the surface). Times are seconds since 1970: the sim time of a sample
plus the epoch of the bag, the receive (wall) time of its first message, whole seconds,
since a simulated mission has no calendar of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from glider_ros.bag import reader
from glider_ros.bag.analysis import MissionSeries, _at_samples, load_series
from glider_ros.model.geo import DatumConfig, ned_to_geodetic
from glider_ros.model.guidance import GlideMode

__all__ = ["ExportError", "MissionData", "Profile", "load_mission_data"]

MIN_PRESSURE = 0.5  # dbar: shallower samples are at the surface
MIN_SAMPLES = 10
_DOWN = (int(GlideMode.DOWN), int(GlideMode.TURN))
_UP = (int(GlideMode.UP), int(GlideMode.SURFACE), int(GlideMode.SPIRAL_UP))

Array = NDArray[np.float64]


class ExportError(ValueError):
    """A bag the export cannot use; the message (one line) says why."""


@dataclass(frozen=True)
class Profile:
    """Samples ``start`` .. ``stop`` − 1 of the mission's CTD, gliding ``direction``."""

    index: int  # 1-based, in time order
    direction: str  # 'descending' or 'ascending'
    start: int
    stop: int


@dataclass
class MissionData:
    """The CTD samples of a mission on WGS84 with their profiles."""

    scenario: str
    datum: DatumConfig
    time: Array  # s since 1970
    lat: Array  # deg
    lon: Array  # deg
    depth: Array  # m
    ctd: Array  # (M, 5): pressure dbar, temperature degC, conductivity S/m, PSU, kg/m^3
    profiles: list[Profile]
    series: MissionSeries
    epoch: float  # s since 1970 of sim time 0
    custom: dict[str, Any]
    #: NCEI sea name of the operating area (DAC ``sea_name``; glider-export --sea-name)
    sea_name: str = "World-Wide Distribution"

    def current_uv(self, prof: Profile) -> tuple[float, float, float, float, float]:
        """(time, lat, lon, u east, v north) of the depth-averaged water velocity over the
        profile, from the bag's ``water_current`` (the simulation's truth); NaN without it."""
        s = self.series
        i0, i1 = prof.start, prof.stop
        t0, t1 = self.time[i0] - self.epoch, self.time[i1 - 1] - self.epoch
        mid = (i0 + i1 - 1) // 2
        if not len(s.t_current):
            return self.time[mid], self.lat[mid], self.lon[mid], math.nan, math.nan
        sel = (s.t_current >= t0) & (s.t_current <= t1)
        cur = s.current_ne[sel] if sel.any() else s.current_ne
        return self.time[mid], self.lat[mid], self.lon[mid], float(cur[:, 1].mean()), \
            float(cur[:, 0].mean())


def _datum(custom: dict[str, str], bag: str) -> DatumConfig:
    if 'datum_latitude_deg' not in custom or 'datum_longitude_deg' not in custom:
        raise ExportError(f'{bag}: no datum: the mission was flown without a datum: section, '
                          'so its positions have no latitude and longitude')
    try:
        return DatumConfig(float(custom['datum_latitude_deg']),
                           float(custom['datum_longitude_deg']),
                           float(custom.get('datum_height', 0.0)))
    except ValueError as exc:
        raise ExportError(f'{bag}: bad datum in custom_data: {exc}') from None


def split_profiles(t: Array, pressure: Array, s: MissionSeries) -> list[Profile]:
    """The profiles (module docstring) of CTD samples at sim times ``t`` (s)."""
    mode = _at_samples(t, s.t_mode, s.mode, int(GlideMode.HOLD)).astype(int)
    way = np.where(np.isin(mode, _DOWN), 1, np.where(np.isin(mode, _UP), 2, 0))
    way[pressure <= MIN_PRESSURE] = 0
    out: list[Profile] = []
    i, n = 0, len(t)
    while i < n:
        j = i
        while j < n and way[j] == way[i]:
            j += 1
        if way[i] and j - i >= MIN_SAMPLES:
            out.append(Profile(len(out) + 1, 'descending' if way[i] == 1 else 'ascending',
                               i, j))
        i = j
    return out


def load_mission_data(bag: str) -> MissionData:
    """The CTD samples and profiles of ``bag`` (refused with :class:`ExportError`: not a
    complete bag, no odometry, no datum, no CTD topic, no profile)."""
    try:
        reader.check_bag(bag)
        s = load_series(bag)
    except ValueError as exc:
        raise ExportError(str(exc)) from None
    custom = s.custom_data
    datum = _datum(custom, bag)
    if not len(s.t_ctd):
        raise ExportError(f'{bag}: no CTD: the bag has no glider_msgs/msg/Ctd topic (the '
                          'scenario has no ctd: section); nothing to export')
    order = np.argsort(s.t_ctd, kind='stable')
    t, ctd = s.t_ctd[order], s.ctd[order]
    profiles = split_profiles(t, ctd[:, 0], s)
    if not profiles:
        raise ExportError(f'{bag}: no profile: the glider never dived (no run of '
                          f'{MIN_SAMPLES} CTD samples below {MIN_PRESSURE} dbar gliding one '
                          'way)')
    pos = np.column_stack([np.interp(t, s.t, s.pos_ned[:, i]) for i in range(3)])
    lat, lon, _ = np.vectorize(lambda n, e: ned_to_geodetic(datum, n, e, 0.0))(
        pos[:, 0], pos[:, 1])
    epoch = float(reader.summary(bag).starting_time_ns // 1_000_000_000)
    return MissionData(scenario=custom.get('scenario', 'unknown'), datum=datum,
                       time=epoch + t, lat=np.asarray(lat, float), lon=np.asarray(lon, float),
                       depth=pos[:, 2], ctd=ctd, profiles=profiles, series=s, epoch=epoch,
                       custom=dict(custom))
