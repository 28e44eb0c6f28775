"""Scenario files (``config/scenarios/*.yaml``) → a typed :class:`Scenario`.

A scenario file is a ROS 2 parameter file (docs/CONTRACT.md "Configuration files"). Its
``scenario:`` section names the vehicle file (relative to ``config/``), the model (``3d`` or
``planar``) and the time limit; ``initial:`` the initial condition (a straight-glide
equilibrium or an explicit state); ``target:`` the target (NED, m) or ``schedule:`` a timed
list of glide angles; it may override any key of the vehicle file (``vehicle``, ``control``,
``guidance``, ``timing``); ``current:`` makes the water move (``model/current.py``,
absent = still water) and ``datum:`` geo-references the ``odom`` origin (``model/geo.py``);
``sensors:`` (``model/sensors.py``), ``navigation:`` (``model/navigation.py``) and
``energy:`` (``model/energy.py``) default to their documented figures and to flying the
truth. The vehicle file is read first, the
scenario file second, exactly as the nodes get them
(``--params-file vehicle --params-file scenario``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from glider_ros.model.control import ControlConfig
from glider_ros.model.ctd import CTDConfig
from glider_ros.model.current import CurrentConfig
from glider_ros.model.energy import EnergyConfig
from glider_ros.model.geo import DatumConfig
from glider_ros.model.guidance import GuidanceConfig
from glider_ros.model.navigation import NavigationConfig
from glider_ros.model.params import (
    POSITIVE,
    GliderConfigError,
    Vehicle,
    merge_parameter_files,
    param,
    read_parameter_file,
    section_to_dataclass,
    vehicle_from_parameters,
)
from glider_ros.model.sensors import SensorConfig

__all__ = [
    "OPERATING_RADIUS",
    "OPTIONAL_SECTIONS",
    "SECTIONS",
    "InitialConfig",
    "Scenario",
    "ScenarioInfo",
    "ScheduleConfig",
    "TargetConfig",
    "TimingConfig",
    "config_dir",
    "list_scenarios",
    "load_scenario",
    "scenario_from_parameters",
    "scenario_path",
    "target_problem",
]


@dataclasses.dataclass(frozen=True)
class TimingConfig:
    """The ``timing:`` section (docs/CONTRACT.md "Timing")."""

    control_period: float = param("s", "control period = one simulator step", check=POSITIVE)
    substeps: int = param("-", "RK4 substeps per control period")
    guidance_period: float = param("s", "guidance period, a multiple of control_period",
                                   check=POSITIVE)

    def __post_init__(self) -> None:
        if self.substeps < 1:
            raise GliderConfigError(f"timing.substeps must be >= 1 (got {self.substeps})")
        ratio = self.guidance_period / self.control_period
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
            raise GliderConfigError(
                f"timing.guidance_period ({self.guidance_period} s) must be an integer "
                f"multiple of control_period ({self.control_period} s)"
            )

    @property
    def guidance_every(self) -> int:
        """Control periods per guidance period."""
        return round(self.guidance_period / self.control_period)


@dataclasses.dataclass(frozen=True)
class ScenarioInfo:
    """The ``scenario:`` section."""

    name: str = param("-", "scenario name")
    vehicle_file: str = param("-", "vehicle parameter file: absolute, or relative to the "
                              "scenario's config/, its own folder or the installed config/")
    model: str = param("-", "'3d' or 'planar'")
    time_limit: float = param("s", "simulated time limit", check=POSITIVE)
    description: str = param("-", "one paragraph for people", default="")

    def __post_init__(self) -> None:
        if self.model not in ("3d", "planar"):
            raise GliderConfigError(f"scenario.model must be '3d' or 'planar' (got "
                                    f"{self.model!r})")


@dataclasses.dataclass(frozen=True)
class InitialConfig:
    """The ``initial:`` section.

    ``kind: glide`` starts on the straight-glide equilibrium at ``xi_deg`` with the
    down-glide ballast (the thesis' start); ``kind: state`` starts from the explicit
    velocities, attitude and movable-mass position given (ṙ_P, Ω as given, default 0).
    The heading is the line of sight to the target plus ``yaw_offset_deg`` (3D).
    ``m_b`` (kg) defaults to the down-glide ballast of the guidance.
    """

    kind: str = param("-", "'glide' or 'state'", default="glide")
    position_ned: tuple[float, float, float] = param("m", "start position NED",
                                                     default=(0.0, 0.0, 0.0))
    yaw_offset_deg: float = param("deg", "heading minus line of sight to the target",
                                  default=0.0)
    xi_deg: float = param("deg", "glide path angle of the initial equilibrium", default=-45.0)
    v_frd: tuple[float, float, float] = param("m/s", "body velocity (kind state)",
                                              default=(0.3, 0.0, 0.0))
    omega_frd: tuple[float, float, float] = param("rad/s", "body rates (kind state)",
                                                  default=(0.0, 0.0, 0.0))
    theta_deg: float = param("deg", "pitch (kind state)", default=0.0)
    phi_deg: float = param("deg", "roll (kind state)", default=0.0)
    r_p: tuple[float, float, float] = param("m", "movable-mass position (kind state)",
                                            default=(0.0, 0.0, 0.04))
    r_p_dot: tuple[float, float, float] = param("m/s", "movable-mass velocity (kind state)",
                                                default=(0.0, 0.0, 0.0))
    m_b: float | None = param("kg", "initial ballast (default: down-glide ballast)",
                              default=None)

    def __post_init__(self) -> None:
        if self.kind not in ("glide", "state"):
            raise GliderConfigError(f"initial.kind must be 'glide' or 'state' (got "
                                    f"{self.kind!r})")


@dataclasses.dataclass(frozen=True)
class TargetConfig:
    """The ``target:`` section: a point NED (m); in 3D on the surface (z = 0). Checked by
    :func:`target_problem` as the guidance node checks a target it is sent."""

    position_ned: tuple[float, float, float] = param("m", "target position NED")


#: m: the guidance node's default ``operating_radius`` (targets farther from the origin refused)
OPERATING_RADIUS = 2000.0


def target_problem(p_ned: tuple[float, float, float], d_max: float,
                   operating_radius: float = OPERATING_RADIUS) -> str | None:
    """Why a target (NED, m) is refused, or None: farther than ``operating_radius`` (m)
    horizontally from the origin, or deeper than ``d_max`` (m) or above the surface. The one
    rule of a scenario file's target and of a target sent to the guidance node."""
    horizontal = math.hypot(p_ned[0], p_ned[1])
    if not horizontal <= operating_radius:
        where = ", ".join(f"{c:.4g}" for c in p_ned)
        return (f"target ({where}) m NED is {horizontal:.0f} m from the odom origin, outside "
                f"operating_radius {operating_radius:g} m")
    if not 0.0 <= p_ned[2] <= d_max:
        return f"target depth {p_ned[2]:g} m is outside [0, {d_max:g}] m (guidance.d_max)"
    return None


@dataclasses.dataclass(frozen=True)
class ScheduleConfig:
    """The ``schedule:`` section: glide angle ``xi_deg[i]`` from time ``t[i]`` (s)."""

    t: tuple[float, ...] = param("s", "start times, increasing, t[0] = 0")
    xi_deg: tuple[float, ...] = param("deg", "glide path angles")

    def __post_init__(self) -> None:
        if len(self.t) != len(self.xi_deg) or not self.t:
            raise GliderConfigError("schedule.t and schedule.xi_deg need the same length >= 1")


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A loaded, validated scenario (all sections typed; SI units inside)."""

    info: ScenarioInfo
    vehicle: Vehicle
    control: ControlConfig
    guidance: GuidanceConfig
    timing: TimingConfig
    initial: InitialConfig
    target: TargetConfig | None
    schedule: ScheduleConfig | None
    files: tuple[Path, Path]  # vehicle file, scenario file
    current: CurrentConfig | None = None  # None: still water
    datum: DatumConfig | None = None  # None: odom not geo-referenced
    sensors: SensorConfig = dataclasses.field(default_factory=SensorConfig)  # sensors.py
    navigation: NavigationConfig = dataclasses.field(  # truth or estimate, surfacing policy
        default_factory=NavigationConfig)
    energy: EnergyConfig = dataclasses.field(default_factory=EnergyConfig)  # energy.py
    ctd: CTDConfig | None = None  # None: no CTD (ctd.py)

    @property
    def name(self) -> str:
        """Scenario name."""
        return self.info.name


def config_dirs() -> list[Path]:
    """Where ``config/`` may be, in order: ``$GLIDER_CONFIG_DIR``; the source tree of this
    module (an editable install, a checkout); ``share/glider_ros/config`` of the prefix this
    package is installed in (``<prefix>/lib/pythonX.Y/site-packages/glider_ros``, as colcon
    and pip install it); the same under every ``$AMENT_PREFIX_PATH`` entry."""
    here = Path(__file__).resolve()
    dirs = [Path(env)] if (env := os.environ.get("GLIDER_CONFIG_DIR")) else []
    dirs.append(here.parents[2] / "config")
    dirs += [lib.parent / "share" / "glider_ros" / "config"
             for lib in here.parents if lib.name == "lib"]
    dirs += [Path(p) / "share" / "glider_ros" / "config"
             for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return dirs


def config_dir() -> Path:
    """The ``config/`` directory: the first of :func:`config_dirs` that holds scenarios
    (``$GLIDER_CONFIG_DIR`` whatever it holds)."""
    dirs = config_dirs()
    if os.environ.get("GLIDER_CONFIG_DIR"):
        return dirs[0]
    for d in dirs:
        if (d / "scenarios").is_dir():
            return d
    raise GliderConfigError("no config/ directory with scenarios/ found (looked in "
                            + ", ".join(str(d) for d in dirs) + ")")


def list_scenarios() -> list[str]:
    """Names of the scenarios in ``config/scenarios/``."""
    return sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file from a path or a name in ``config/scenarios/``."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.is_file():
        return p
    if p.suffix in (".yaml", ".yml") or len(p.parts) > 1:  # meant as a file
        why = "a directory, not a file" if p.is_dir() else "no such file"
        raise GliderConfigError(f"scenario file {str(p)!r}: {why}")
    q = config_dir() / "scenarios" / f"{name_or_path}.yaml"
    if q.exists():
        return q
    raise GliderConfigError(
        f"no scenario {str(name_or_path)!r}: not a file and not one of {list_scenarios()}"
    )


def vehicle_path(vehicle_file: str, scenario_file: Path) -> Path:
    """The vehicle parameter file a scenario names: absolute, or the first that exists of
    it relative to the scenario's ``config/`` (the parent of its folder: the shipped
    layout), to the scenario's own folder, and to the installed ``config/`` (a copied
    scenario in another folder still finds ``slocum_3d.yaml``)."""
    given = Path(vehicle_file)
    if given.is_absolute():
        return given
    here = scenario_file.resolve().parent
    places = [here.parent, here]
    with contextlib.suppress(GliderConfigError):
        places.append(config_dir())
    for place in places:
        if (place / given).is_file():
            return place / given
    raise GliderConfigError(
        f"{scenario_file}: scenario.vehicle_file {vehicle_file!r} not found in "
        + ", ".join(str(p) for p in dict.fromkeys(places)))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read a scenario (name or file), merge it over its vehicle file and validate.

    Raises
    ------
    GliderConfigError
        Any missing, unknown or invalid key (the message names the file and key).
    """
    spath = scenario_path(name_or_path)
    own = read_parameter_file(spath)
    info = section_to_dataclass(ScenarioInfo, own.get("scenario"), spath, "scenario")
    vpath = vehicle_path(info.vehicle_file, spath)
    merged = merge_parameter_files(vpath, spath)
    return scenario_from_parameters(merged, f"{vpath} + {spath}", files=(vpath, spath))


#: sections of merged scenario parameters -> the dataclass each is read into
SECTIONS: dict[str, type] = {
    "scenario": ScenarioInfo,
    "vehicle": Vehicle,
    "control": ControlConfig,
    "guidance": GuidanceConfig,
    "timing": TimingConfig,
    "initial": InitialConfig,
    "target": TargetConfig,
    "schedule": ScheduleConfig,
    "current": CurrentConfig,
    "datum": DatumConfig,
    "sensors": SensorConfig,
    "navigation": NavigationConfig,
    "energy": EnergyConfig,
    "ctd": CTDConfig,
}
#: sections a scenario may leave out (it has a target or a schedule; initial has defaults;
#: no current = still water; no datum = not geo-referenced; sensors, navigation and energy
#: have defaults)
OPTIONAL_SECTIONS = frozenset({"initial", "target", "schedule", "current", "datum",
                               "sensors", "navigation", "energy", "ctd"})


def scenario_from_parameters(merged: Mapping[str, Any], source: str,
                             files: tuple[Path, Path] | None = None) -> Scenario:
    """Validate merged parameters (vehicle file, then scenario file) into a :class:`Scenario`.

    Used by :func:`load_scenario` and by the nodes (their declared ROS parameters).

    Parameters
    ----------
    merged
        Section name -> key -> value; ``initial`` may be absent (defaults), and exactly one
        of ``target`` and ``schedule`` must be given.
    source
        Names the parameters in error messages (``<source>: ...``).
    files
        (vehicle file, scenario file) recorded in the result; default ``source`` twice.

    Raises
    ------
    GliderConfigError
        Any missing, unknown or invalid key or section.
    """
    unknown = sorted(set(merged) - set(SECTIONS))
    if unknown:
        raise GliderConfigError(f"{source}: unknown section(s) {unknown} (known: "
                                f"{sorted(SECTIONS)})")
    target = schedule = None
    if merged.get("target") is not None:
        target = section_to_dataclass(TargetConfig, merged["target"], source, "target")
    if merged.get("schedule") is not None:
        schedule = section_to_dataclass(ScheduleConfig, merged["schedule"], source,
                                        "schedule")
    current = datum = ctd = None
    if merged.get("ctd") is not None:
        ctd = section_to_dataclass(CTDConfig, merged["ctd"], source, "ctd")
    if merged.get("current") is not None:
        current = section_to_dataclass(CurrentConfig, merged["current"], source, "current")
    if merged.get("datum") is not None:
        datum = section_to_dataclass(DatumConfig, merged["datum"], source, "datum")
    if (target is None) == (schedule is None):
        raise GliderConfigError(f"{source}: give exactly one of the sections 'target' and "
                                "'schedule'")
    sc = Scenario(
        info=section_to_dataclass(ScenarioInfo, merged.get("scenario"), source, "scenario"),
        vehicle=vehicle_from_parameters(merged, source),
        control=section_to_dataclass(ControlConfig, merged.get("control"), source, "control"),
        guidance=section_to_dataclass(GuidanceConfig, merged.get("guidance"), source,
                                      "guidance"),
        timing=section_to_dataclass(TimingConfig, merged.get("timing"), source, "timing"),
        initial=section_to_dataclass(InitialConfig, merged.get("initial", {}), source,
                                     "initial"),
        target=target,
        schedule=schedule,
        files=files if files is not None else (Path(source), Path(source)),
        current=current,
        datum=datum,
        sensors=section_to_dataclass(SensorConfig, merged.get("sensors", {}), source,
                                     "sensors"),
        navigation=section_to_dataclass(NavigationConfig, merged.get("navigation", {}),
                                        source, "navigation"),
        energy=section_to_dataclass(EnergyConfig, merged.get("energy", {}), source, "energy"),
        ctd=ctd,
    )
    if ctd is not None:
        if datum is None:
            raise GliderConfigError(f"{source}: ctd needs the 'datum' section (the latitude "
                                    "and longitude of the TEOS-10 functions)")
        from glider_ros.model.sensors import periods_per
        periods_per(ctd.period, sc.timing.control_period, f"{source}: ctd.period")
    if current is not None:
        _check_current(sc, current, source)
    nav = sc.navigation
    if sc.info.model == "planar" and (nav.estimate or nav.policy.active):
        raise GliderConfigError(f"{source}: navigation: the planar model flies the truth only "
                                "(source truth, no surfacing policy)")
    if sc.info.time_limit < sc.timing.control_period or not math.isfinite(sc.info.time_limit):
        raise GliderConfigError(f"{source}: scenario.time_limit must exceed one control period")
    if target is not None:
        why = target_problem(target.position_ned, sc.guidance.d_max)
        if why:
            raise GliderConfigError(f"{source}: target.position_ned: {why}")
    return sc


def _check_current(sc: Scenario, cur: CurrentConfig, source: str) -> None:
    """Refuse a current the scenario's model cannot fly (the plane has no cross-track axis)
    or a gridded one without a datum."""
    if cur.kind == "gridded" and sc.datum is None:
        raise GliderConfigError(f"{source}: current.kind gridded needs the 'datum' section "
                                "(latitude_deg, longitude_deg of the odom origin)")
    if sc.info.model != "planar":
        return
    if cur.kind == "gridded":
        raise GliderConfigError(f"{source}: current: the planar model takes a uniform or "
                                "profile current along x only, not a gridded one")
    cross = [abs(cur.east)] + [abs(c) for c in cur.profile_east or ()]
    cross += [abs(a * math.sin(math.radians(d))) for a, d in
              zip(cur.tide_amplitude or (), cur.tide_direction_deg or (), strict=True)]
    if max(cross) > 1e-12:
        raise GliderConfigError(f"{source}: current: the planar model (x north, z down) "
                                "flies in the x-z plane: the eastward components must be 0 "
                                "(tide directions 0 or 180 deg)")
