"""Waypoint missions: the mission object, its YAML file and its checks (no ROS).

A mission is what a glider pilot gives a glider: a list of waypoints (local NED about the
``odom`` origin, or latitude/longitude about a datum), an arrival radius per waypoint (or one
for all), a dive band (d_min, d_max), a surfacing rule, a loop count and limits. The YAML
file (``config/missions/*.yaml``, docs/MISSIONS.md) is plain YAML with one top key
``mission:``; :func:`load_mission` reads and validates it, naming the bad field in one line
(``<file>: mission.waypoints[2].north: must be finite``). A Slocum ``goto_l*.ma`` list is read
into the same object by :mod:`glider_ros.model.goto_list`.

A mission is flown over a base scenario (vehicle, start, timing, water): :func:`apply_mission`
returns the scenario with the mission's dive band, time limit and first waypoint, and
:meth:`MissionPlan.route` the legs in the order they are flown, in NED metres.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import typing
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from glider_ros.model.geo import DatumConfig, geodetic_to_ned
from glider_ros.model.params import (
    NON_NEGATIVE,
    POSITIVE,
    GliderConfigError,
    param,
    read_text_file,
    section_to_dataclass,
    yaml_error_text,
)

if typing.TYPE_CHECKING:
    from glider_ros.model.navigation import NavigationConfig
    from glider_ros.model.scenario import Scenario

__all__ = [
    "DEFAULT_BASE",
    "FRAMES",
    "SURFACING_RULES",
    "Leg",
    "Limits",
    "MissionPlan",
    "Surfacing",
    "Waypoint",
    "apply_mission",
    "load_mission",
    "mission_from_mapping",
    "plan_warnings",
    "route_problems",
]

#: the base scenario of a mission file that names none (vehicle, start, timing)
DEFAULT_BASE = "aligned_3d"
#: frames a waypoint may be given in: local NED about the odom origin, local ENU, WGS84
FRAMES = ("odom_ned", "odom", "wgs84")
#: when the glider surfaces between waypoints
SURFACING_RULES = ("never", "each_waypoint", "every")


def _fields_as_floats(cls: type, section: Mapping[str, Any]) -> dict[str, Any]:
    """``section`` with integers in the float fields of ``cls`` made floats (a mission file
    is written by people: ``north: 1000`` means 1000.0)."""
    hints = typing.get_type_hints(cls)
    out = dict(section)
    for key, value in out.items():
        typ = hints.get(key)
        floaty = typ is float or (typ is not None and float in typing.get_args(typ))
        if floaty and isinstance(value, int) and not isinstance(value, bool):
            out[key] = float(value)
    return out


def _section(cls: type, section: Any, source: str, name: str) -> Any:
    if isinstance(section, Mapping):
        section = _fields_as_floats(cls, section)
    return section_to_dataclass(cls, section, source, name)


@dataclasses.dataclass(frozen=True)
class Waypoint:
    """One waypoint as given: ``x``, ``y`` in its ``frame`` (odom_ned: north, east m; odom:
    east, north m; wgs84: latitude, longitude deg), on the surface."""

    x: float
    y: float
    frame: str = "odom_ned"
    arrival_radius: float | None = None  # m; None: the mission's
    name: str = ""

    def __post_init__(self) -> None:
        if self.frame not in FRAMES:
            raise GliderConfigError(f"frame {self.frame!r} is not one of {', '.join(FRAMES)}")
        for v, what in ((self.x, "x"), (self.y, "y")):
            if not math.isfinite(v):
                raise GliderConfigError(f"{what} must be finite (got {v})")
        if self.frame == "wgs84" and not (-90.0 < self.x < 90.0 and -180.0 <= self.y <= 360.0):
            raise GliderConfigError(f"latitude {self.x} / longitude {self.y} out of range")
        r = self.arrival_radius
        if r is not None and not (math.isfinite(r) and r > 0.0):
            raise GliderConfigError(f"arrival_radius must be > 0 m (got {r})")

    def ned(self, datum: DatumConfig | None) -> tuple[float, float]:
        """(north, east) m about the odom origin; a WGS84 waypoint needs ``datum``."""
        if self.frame == "odom_ned":
            return self.x, self.y
        if self.frame == "odom":
            return self.y, self.x
        if datum is None:
            raise GliderConfigError("a latitude/longitude waypoint needs a datum (the "
                                    "mission's datum: section or the scenario's)")
        n, e, _ = geodetic_to_ned(datum, self.x, self.y, datum.height)
        return n, e


@dataclasses.dataclass(frozen=True)
class _WaypointEntry:
    """A waypoint mapping of the mission file (north/east or latitude/longitude)."""

    north: float | None = param("m", "north of the odom origin", default=None)
    east: float | None = param("m", "east of the odom origin", default=None)
    latitude: float | None = param("deg", "WGS84 latitude (needs the datum)", default=None)
    longitude: float | None = param("deg", "WGS84 longitude (needs the datum)", default=None)
    arrival_radius: float | None = param("m", "reached within this horizontal distance",
                                         default=None)
    name: str = param("-", "a name for people", default="")


@dataclasses.dataclass(frozen=True)
class Surfacing:
    """The surfacing rule: ``never``, ``each_waypoint`` or ``every`` ``every_s`` seconds of
    diving (surfacing between legs is the navigation's: docs/MISSIONS.md)."""

    rule: str = param("-", "never | each_waypoint | every", default="never")
    every_s: float = param("s", "rule 'every': seconds of diving between surfacings",
                           check=NON_NEGATIVE, default=0.0)

    def navigation(self, nav: NavigationConfig) -> NavigationConfig:
        """The ``navigation:`` section ``nav`` of a base scenario flying this rule:
        ``each_waypoint`` surfaces at waypoints, ``every`` after ``every_s`` s of diving,
        ``never`` adds nothing (the scenario's own policy stays)."""
        if self.rule == "each_waypoint":
            return dataclasses.replace(nav, surface_at_waypoints=True)
        if self.rule == "every":
            return dataclasses.replace(nav, surface_every=self.every_s)
        return nav

    def __post_init__(self) -> None:
        if self.rule not in SURFACING_RULES:
            raise GliderConfigError(f"rule must be one of {', '.join(SURFACING_RULES)} (got "
                                    f"{self.rule!r})")
        if self.rule == "every" and not self.every_s > 0.0:
            raise GliderConfigError("rule 'every' needs every_s > 0")


@dataclasses.dataclass(frozen=True)
class Limits:
    """Limits of the mission: simulated ``mission_time`` (s; None: the scenario's)."""

    mission_time: float | None = param("s", "simulated time limit of the mission",
                                       default=None)
    min_energy: float | None = param("Wh", "minimum energy left (needs the energy model)",
                                     default=None)

    def __post_init__(self) -> None:
        t = self.mission_time
        if t is not None and not t > 0.0:
            raise GliderConfigError(f"mission_time must be > 0 s (got {t})")
        if self.min_energy is not None:
            raise GliderConfigError("min_energy: not supported in a mission file (the "
                                    "scenario's energy.end_below is the battery limit)")


@dataclasses.dataclass(frozen=True)
class _DiveBand:
    d_min: float = param("m", "upper depth boundary (eq. 4.1)", check=NON_NEGATIVE)
    d_max: float = param("m", "lower depth boundary (eq. 4.1)", check=POSITIVE)

    def __post_init__(self) -> None:
        if not self.d_min < self.d_max:
            raise GliderConfigError(f"need d_min < d_max, got {self.d_min}, {self.d_max}")


@dataclasses.dataclass(frozen=True)
class Leg:
    """One leg as flown: to waypoint ``index`` of the list at (north, east) m, reached within
    ``arrival_radius`` m (horizontal); ``last`` ends the mission (proximity cylinder, spiral
    up)."""

    index: int
    north: float
    east: float
    arrival_radius: float
    name: str
    last: bool


@dataclasses.dataclass(frozen=True)
class MissionPlan:
    """A validated waypoint mission (module docstring).

    Attributes
    ----------
    name : str
    waypoints : tuple of Waypoint
    arrival_radius : float
        m, for every waypoint that gives none.
    base : str
        Base scenario (name or file): vehicle, start, timing, water.
    datum : DatumConfig or None
        Geodetic position of the odom origin (None: the base scenario's).
    dive_band : (d_min, d_max) m or None (the scenario's)
    surfacing : Surfacing
    loops : int
        Times through the list; 0 = until the time limit (a Slocum list run forever).
    legs : int or None
        Exactly this many legs (a Slocum ``num_legs_to_run`` of 1..N), else loops × N.
    initial : int
        Index of the first waypoint flown; -2: the closest to the start.
    limits : Limits
    description : str
        One paragraph for people ('' if none).
    """

    name: str
    waypoints: tuple[Waypoint, ...]
    arrival_radius: float
    base: str = DEFAULT_BASE
    datum: DatumConfig | None = None
    dive_band: tuple[float, float] | None = None
    surfacing: Surfacing = Surfacing()
    loops: int = 1
    legs: int | None = None
    initial: int = 0
    limits: Limits = Limits()
    description: str = ""

    def __post_init__(self) -> None:
        n = len(self.waypoints)
        if n == 0:
            raise GliderConfigError("waypoints: the list is empty")
        if not (math.isfinite(self.arrival_radius) and self.arrival_radius > 0.0):
            raise GliderConfigError(f"arrival_radius must be > 0 m (got {self.arrival_radius})")
        if self.loops < 0:
            raise GliderConfigError(f"loops must be >= 0 (0: until the time limit), got "
                                    f"{self.loops}")
        if self.legs is not None and not self.legs >= 1:
            raise GliderConfigError(f"legs must be >= 1, got {self.legs}")
        if not (self.initial == -2 or 0 <= self.initial < n):
            raise GliderConfigError(f"initial waypoint {self.initial} is not in 0..{n - 1} "
                                    "(or -2: the closest)")

    @property
    def leg_count(self) -> int | None:
        """Legs flown (None: until the time limit)."""
        if self.legs is not None:
            return self.legs
        return None if self.loops == 0 else self.loops * len(self.waypoints)

    def positions(self, datum: DatumConfig | None) -> list[tuple[float, float]]:
        """(north, east) m of every waypoint of the list, in list order."""
        return [w.ned(datum or self.datum) for w in self.waypoints]

    def route(self, datum: DatumConfig | None = None,
              start: tuple[float, float] | None = None) -> Iterator[Leg]:
        """The legs in flight order (endless for ``loops`` 0); ``datum`` for WGS84
        waypoints when the mission has none, ``start`` (north, east m) for ``initial`` -2."""
        pos = self.positions(datum)
        n, first = len(pos), self.initial
        if first == -2:
            if start is None:
                raise GliderConfigError("initial -2 (the closest waypoint) needs the start")
            first = min(range(n), key=lambda i: math.hypot(pos[i][0] - start[0],
                                                           pos[i][1] - start[1]))
        total = self.leg_count
        k = 0
        while total is None or k < total:
            i = (first + k) % n
            w = self.waypoints[i]
            radius = w.arrival_radius if w.arrival_radius is not None else self.arrival_radius
            yield Leg(i, pos[i][0], pos[i][1], radius, w.name or f"wp{i}",
                      total is not None and k == total - 1)
            k += 1


def route_problems(legs: Sequence[Leg], start: tuple[float, float],
                   operating_radius: float, spiral_radius: float
                   ) -> tuple[str | None, list[str]]:
    """(why the route is refused or None, warnings) for the legs of one pass (and the start,
    north/east m): a waypoint farther than ``operating_radius`` (m) from the odom origin, or
    inside the arrival circle of the one before it, is refused; two consecutive waypoints
    closer than twice ``spiral_radius`` (m, the final spiral's helix radius) are a warning."""
    warnings: list[str] = []
    prev = start
    for k, leg in enumerate(legs):
        where = f"waypoint {leg.index} ({leg.name})"
        r = math.hypot(leg.north, leg.east)
        if not r <= operating_radius:
            return (f"{where} at ({leg.north:.1f}, {leg.east:.1f}) m NED is {r:.0f} m from "
                    f"the odom origin, outside operating_radius {operating_radius:g} m"), []
        gap = math.hypot(leg.north - prev[0], leg.east - prev[1])
        if k > 0 and gap <= leg.arrival_radius:
            return (f"{where} lies {gap:.1f} m from the waypoint before it, within its "
                    f"arrival radius {leg.arrival_radius:g} m"), []
        if k > 0 and gap < 2.0 * spiral_radius:
            warnings.append(f"{where} is {gap:.1f} m from the one before it, closer than "
                            f"twice the spiral radius ({2.0 * spiral_radius:.1f} m)")
        prev = (leg.north, leg.east)
    return None, warnings


def plan_warnings(sc: Scenario, plan: MissionPlan,
                  operating_radius: float | None = None) -> list[str]:
    """Check one pass of ``plan`` flown over ``sc`` (already :func:`apply_mission`-ed) with
    :func:`route_problems`; returns the warnings, raises on a refused waypoint.

    Raises
    ------
    GliderConfigError
        ``mission <name>: <why>``.
    """
    from glider_ros.model.scenario import OPERATING_RADIUS
    from glider_ros.model.simulate import build_glide_set

    glides = build_glide_set(sc.vehicle, sc.guidance, sc.info.model)
    assert glides.spiral is not None
    start = sc.initial.position_ned[:2]
    n = len(plan.waypoints)
    legs = list(itertools.islice(plan.route(sc.datum, start), n))
    why, warnings = route_problems(legs, start, operating_radius or OPERATING_RADIUS,
                                   glides.spiral.radius)
    if why is not None:
        raise GliderConfigError(f"mission {plan.name}: {why}")
    return warnings


def _waypoint(entry: Any, source: str, where: str) -> Waypoint:
    e = _section(_WaypointEntry, entry, source, where)
    local = e.north is not None or e.east is not None
    geo = e.latitude is not None or e.longitude is not None
    if local == geo:
        raise GliderConfigError(f"{source}: {where}: give north and east (m), or latitude and "
                                "longitude (deg)")
    a, b = (e.north, e.east) if local else (e.latitude, e.longitude)
    if a is None or b is None:
        missing = ("north" if e.north is None else "east") if local else (
            "latitude" if e.latitude is None else "longitude")
        raise GliderConfigError(f"{source}: {where}.{missing}: missing required key")
    try:
        return Waypoint(a, b, "odom_ned" if local else "wgs84", e.arrival_radius, e.name)
    except GliderConfigError as exc:
        raise GliderConfigError(f"{source}: {where}: {exc}") from None


@dataclasses.dataclass(frozen=True)
class _MissionSection:
    """The ``mission:`` mapping; the nested sections (``Any``) are validated on their own."""

    name: str = param("-", "mission name")
    arrival_radius: float = param("m", "default arrival radius", check=POSITIVE)
    waypoints: Any = dataclasses.field(metadata={"unit": "-", "description": "waypoints"})
    scenario: str = param("-", "base scenario (vehicle, start, timing)", default=DEFAULT_BASE)
    description: str = param("-", "one paragraph for people", default="")
    datum: Any = dataclasses.field(default=None, metadata={"unit": "-", "description":
                                   "latitude_deg, longitude_deg, height of the odom origin"})
    dive_band: Any = dataclasses.field(default=None, metadata={"unit": "m", "description":
                                                               "d_min, d_max"})
    surfacing: Any = dataclasses.field(default=None, metadata={"unit": "-", "description":
                                                               "rule, every_s"})
    loops: int = param("-", "times through the list (0: until the time limit)", default=1)
    initial: int = param("-", "index of the first waypoint (-2: the closest)", default=0)
    limits: Any = dataclasses.field(default=None, metadata={"unit": "-", "description":
                                                            "mission_time"})


def mission_from_mapping(doc: Any, source: str) -> MissionPlan:
    """Validate a parsed mission document (``{'mission': {...}}``) into a :class:`MissionPlan`.

    Raises
    ------
    GliderConfigError
        Naming ``<source>: mission.<field>`` and the problem.
    """
    if not isinstance(doc, Mapping) or set(doc) != {"mission"}:
        raise GliderConfigError(f"{source}: expected one top-level key 'mission'")
    s = _section(_MissionSection, doc["mission"], source, "mission")
    wps = s.waypoints
    if not isinstance(wps, list):
        raise GliderConfigError(f"{source}: mission.waypoints: expected a list")
    if not wps:
        raise GliderConfigError(f"{source}: mission.waypoints: the list is empty")
    waypoints = tuple(_waypoint(w, source, f"mission.waypoints[{i}]") for i, w in
                      enumerate(wps))
    datum = None if s.datum is None else _section(DatumConfig, s.datum, source, "mission.datum")
    band = None
    if s.dive_band is not None:
        b = _section(_DiveBand, s.dive_band, source, "mission.dive_band")
        band = (b.d_min, b.d_max)
    surfacing = Surfacing() if s.surfacing is None else _section(
        Surfacing, s.surfacing, source, "mission.surfacing")
    limits = Limits() if s.limits is None else _section(Limits, s.limits, source,
                                                          "mission.limits")
    try:
        return MissionPlan(s.name, waypoints, s.arrival_radius, s.scenario, datum, band, surfacing,
                       s.loops, None, s.initial, limits, s.description)
    except GliderConfigError as exc:
        raise GliderConfigError(f"{source}: mission: {exc}") from None


def load_mission(path: str | Path) -> MissionPlan:
    """Read a mission file: YAML (``*.yaml``, ``*.yml``) or a Slocum goto list (``*.ma``)."""
    path = Path(path)
    text = read_text_file(path)
    if path.suffix.lower() == ".ma":
        from glider_ros.model.goto_list import parse_goto_list

        return parse_goto_list(text, str(path))
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise GliderConfigError(f"{path}: {yaml_error_text(exc)}") from None
    return mission_from_mapping(doc, str(path))


def apply_mission(sc: Scenario, mission: MissionPlan) -> Scenario:
    """The base scenario ``sc`` flying ``mission``: its dive band, its time limit, its datum,
    its description and the first waypoint as the scenario's target (the start heading
    faces it).

    Raises
    ------
    GliderConfigError
        A planar scenario, a datum other than the scenario's, a waypoint that cannot be
        placed, or a surfacing rule the guidance does not fly yet.
    """
    from glider_ros.model.scenario import TargetConfig

    where = f"mission {mission.name}"
    if sc.info.model != "3d":
        raise GliderConfigError(f"{where}: waypoint missions need a 3d scenario, "
                                f"{sc.name} is {sc.info.model}")
    datum = sc.datum
    if mission.datum is not None:
        if datum is not None and datum != mission.datum:
            raise GliderConfigError(f"{where}: datum {mission.datum} differs from the "
                                    f"scenario's {datum}")
        datum = mission.datum
    start = sc.initial.position_ned
    try:
        first = next(mission.route(datum, (start[0], start[1])))
    except GliderConfigError as exc:
        raise GliderConfigError(f"{where}: {exc}") from None
    guidance = sc.guidance
    if mission.dive_band is not None:
        d_min, d_max = mission.dive_band
        guidance = dataclasses.replace(guidance, d_min=d_min, d_max=d_max)
    n = len(mission.waypoints)  # what the summaries describe: the mission, not its base
    info = dataclasses.replace(sc.info, description=mission.description or (
        f"{n} waypoint{'s' if n != 1 else ''} over {sc.name}"))
    if mission.limits.mission_time is not None:
        info = dataclasses.replace(info, time_limit=mission.limits.mission_time)
    return dataclasses.replace(sc, info=info, guidance=guidance, datum=datum,
                               navigation=mission.surfacing.navigation(sc.navigation),
                               target=TargetConfig((first.north, first.east, 0.0)),
                               schedule=None)
