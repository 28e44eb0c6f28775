"""Slocum ``goto_l*.ma`` waypoint lists → a :class:`~glider_ros.model.mission.MissionPlan`.

A Slocum glider's ``goto_list`` behaviour reads its arguments from a ``.ma`` file::

    behavior_name=goto_list
    # comments
    <start:b_arg>
        b_arg: num_legs_to_run(nodim) -2     # traverse the list once
        b_arg: start_when(enum)        0     # BAW_IMMEDIATELY
        b_arg: list_stop_when(enum)    7     # BAW_WHEN_WPT_DIST
        b_arg: list_when_wpt_dist(m)   50    # arrival distance
        b_arg: initial_wpt(enum)       0
        b_arg: num_waypoints(nodim)    4
    <end:b_arg>
    <start:waypoints>
    # LON        LAT        (degrees and decimal minutes, NMEA style: -7032.064 = 70° 32.064' W)
    -7032.0640   4138.1060
    ...
    <end:waypoints>

The subset read here (docs/MISSIONS.md): ``num_legs_to_run`` (-2 the list once; -1 loop
until the time limit; 1..N exactly that many legs), ``start_when`` 0 only,
``list_stop_when`` 7 only (arrival within the distance), ``list_when_wpt_dist`` (m; default
10, the masterdata's), ``initial_wpt`` (0..N-1; -1 "one after the last achieved", which at
the start of a mission is the first; -2 the closest), ``num_waypoints`` (must equal the
table's rows). Any other argument is refused by name; a malformed line is refused with its
line number.
"""

from __future__ import annotations

import math
import re

from glider_ros.model.mission import DEFAULT_BASE, MissionPlan, Waypoint
from glider_ros.model.params import GliderConfigError

__all__ = ["SUPPORTED_ARGS", "ddmm_to_degrees", "parse_goto_list"]

#: argument -> units it may carry (the masterdata writes enums as enum or nodim)
SUPPORTED_ARGS = {
    "num_legs_to_run": ("nodim", "enum"),
    "start_when": ("enum", "nodim"),
    "list_stop_when": ("enum", "nodim"),
    "list_when_wpt_dist": ("m",),
    "initial_wpt": ("enum", "nodim"),
    "num_waypoints": ("nodim", "enum"),
}
DEFAULT_WPT_DIST = 10.0  # m, list_when_wpt_dist when the file gives none
_B_ARG = re.compile(r"^b_arg:\s*([A-Za-z_][A-Za-z0-9_]*)\s*\(([^)]*)\)\s+(\S+)$")
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)$")


def ddmm_to_degrees(value: float, limit: float) -> float:
    """NMEA degrees-and-decimal-minutes (±DDDMM.mmm) → decimal degrees; ``limit`` (90 for a
    latitude, 180 for a longitude)."""
    sign = -1.0 if value < 0.0 else 1.0
    a = abs(value)
    deg = math.floor(a / 100.0)
    minutes = a - 100.0 * deg
    if minutes >= 60.0:
        raise GliderConfigError(f"{value:g}: {minutes:.3f} minutes (DDDMM.mmm needs < 60)")
    out = deg + minutes / 60.0
    if out > limit:
        raise GliderConfigError(f"{value:g}: {out:.4f} deg is beyond {limit:g}")
    return sign * out


def _strip(line: str) -> str:
    """The line without its comment (``#`` or, in the waypoint table, a ``|`` name)."""
    return line.split("#", 1)[0].strip()


def parse_goto_list(text: str, source: str, base: str = DEFAULT_BASE) -> MissionPlan:
    """The mission of a ``goto_l*.ma`` file's ``text`` (module docstring); ``source`` names
    it in messages and gives the mission its name, ``base`` the scenario flown over.

    Raises
    ------
    GliderConfigError
        ``<source>: line N: ...`` for a malformed line, ``<source>: b_arg NAME: ...`` for an
        unsupported or bad argument.
    """
    args: dict[str, float] = {}
    rows: list[tuple[float, float, str]] = []  # lat, lon (deg), the '|' name or ''

    section = None
    seen_behavior = False
    sections_done: set[str] = set()
    for n, raw in enumerate(text.splitlines(), start=1):
        line = _strip(raw)
        if not line:
            continue
        where = f"{source}: line {n}"
        if not seen_behavior:
            if line.replace(" ", "") != "behavior_name=goto_list":
                raise GliderConfigError(f"{where}: expected 'behavior_name=goto_list', got "
                                        f"{line!r}")
            seen_behavior = True
            continue
        tag = re.fullmatch(r"<(start|end):(b_arg|waypoints)>", line)
        if tag:
            which, name = tag.groups()
            if which == "start":
                if section is not None or name in sections_done:
                    raise GliderConfigError(f"{where}: unexpected <start:{name}>")
                section = name
            else:
                if section != name:
                    raise GliderConfigError(f"{where}: <end:{name}> without <start:{name}>")
                sections_done.add(name)
                section = None
            continue
        if section == "b_arg":
            m = _B_ARG.match(line)
            if not m:
                raise GliderConfigError(f"{where}: not a 'b_arg: name(unit) value' line: "
                                        f"{line!r}")
            name, unit, value = m.groups()
            if name not in SUPPORTED_ARGS:
                raise GliderConfigError(f"{source}: b_arg {name}: not supported (supported: "
                                        f"{', '.join(SUPPORTED_ARGS)})")
            if unit not in SUPPORTED_ARGS[name]:
                raise GliderConfigError(f"{source}: b_arg {name}: unit ({unit}) is not "
                                        f"{' or '.join(SUPPORTED_ARGS[name])}")
            if not _NUMBER.match(value):
                raise GliderConfigError(f"{where}: b_arg {name}: {value!r} is not a number")
            v = float(value)
            if name in args and args[name] != v:
                raise GliderConfigError(f"{source}: b_arg {name}: given twice ({args[name]:g}, "
                                        f"{v:g})")
            args[name] = v
        elif section == "waypoints":
            body, _, label = line.partition("|")
            cols = body.split()
            if len(cols) != 2 or not all(_NUMBER.match(c) for c in cols):
                raise GliderConfigError(f"{where}: a waypoint is 'LON LAT' in DDDMM.mmm, got "
                                        f"{line!r}")
            try:
                lon = ddmm_to_degrees(float(cols[0]), 180.0)
                lat = ddmm_to_degrees(float(cols[1]), 90.0)
            except GliderConfigError as exc:
                raise GliderConfigError(f"{where}: {exc}") from None
            rows.append((lat, lon, label.strip()))
        else:
            raise GliderConfigError(f"{where}: outside <start:b_arg> and <start:waypoints>: "
                                    f"{line!r}")
    if not seen_behavior:
        raise GliderConfigError(f"{source}: empty file (expected 'behavior_name=goto_list')")
    for name in ("b_arg", "waypoints"):
        if name not in sections_done:
            raise GliderConfigError(f"{source}: no complete <start:{name}> ... <end:{name}> "
                                    "section")
    return _mission(args, rows, source, base)


def _integer(args: dict[str, float], name: str, default: int, source: str) -> int:
    v = args.get(name, float(default))
    if v != int(v):
        raise GliderConfigError(f"{source}: b_arg {name}: {v:g} is not an integer")
    return int(v)


def _mission(args: dict[str, float], rows: list[tuple[float, float, str]], source: str,
             base: str) -> MissionPlan:
    n = len(rows)
    if n == 0:
        raise GliderConfigError(f"{source}: the waypoint table is empty")
    if "num_waypoints" in args and _integer(args, "num_waypoints", n, source) != n:
        raise GliderConfigError(f"{source}: b_arg num_waypoints: {args['num_waypoints']:g}, "
                                f"but the table has {n} waypoints")
    start_when = _integer(args, "start_when", 0, source)
    if start_when != 0:
        raise GliderConfigError(f"{source}: b_arg start_when: {start_when} not supported (only "
                                "0, BAW_IMMEDIATELY)")
    stop_when = _integer(args, "list_stop_when", 7, source)
    if stop_when != 7:
        raise GliderConfigError(f"{source}: b_arg list_stop_when: {stop_when} not supported "
                                "(only 7, BAW_WHEN_WPT_DIST)")
    dist = args.get("list_when_wpt_dist", DEFAULT_WPT_DIST)
    if not dist > 0.0:
        raise GliderConfigError(f"{source}: b_arg list_when_wpt_dist: must be > 0 m (got "
                                f"{dist:g})")
    legs_arg = _integer(args, "num_legs_to_run", -2, source)
    if legs_arg == 0 or legs_arg < -2:
        raise GliderConfigError(f"{source}: b_arg num_legs_to_run: {legs_arg} is illegal "
                                "(-2 once, -1 loop, 1..N legs)")
    initial = _integer(args, "initial_wpt", 0, source)
    if initial == -1:  # one after the last achieved: none is, at the start
        initial = 0
    if not (initial == -2 or 0 <= initial < n):
        raise GliderConfigError(f"{source}: b_arg initial_wpt: {initial} is not in "
                                f"-2..{n - 1}")
    name = re.sub(r"\.ma$", "", source.replace("\\", "/").rsplit("/", 1)[-1])
    waypoints = tuple(Waypoint(lat, lon, "wgs84", None, label or f"wp{i}")
                      for i, (lat, lon, label) in enumerate(rows))
    return MissionPlan(name, waypoints, dist, base, None, None,
                   loops=0 if legs_arg == -1 else 1,
                   legs=legs_arg if legs_arg > 0 else None, initial=initial)
