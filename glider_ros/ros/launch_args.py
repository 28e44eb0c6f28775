"""The arguments of ``launch/glider.launch.py``, checked without ``launch`` (not installable
from wheels, so this stays a pure function the tests call directly).

:func:`parse_launch_args` turns the raw strings of ``ros2 launch glider_ros glider.launch.py
key:=value ...`` into :class:`LaunchArgs`, or raises :class:`LaunchArgumentError` with one
line naming the argument, the value and the choices (``ros2 launch`` prints it as its error).
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import config_dir, list_scenarios, vehicle_path

#: (name, default, description) of every launch argument
LAUNCH_ARGUMENTS = (
    ('scenario', 'aligned_3d', 'scenario name (config/scenarios) or a .yaml file'),
    ('vehicle', '', "vehicle name (config/*.yaml) or a .yaml file; '' = the scenario's"),
    ('namespace', 'glider', 'namespace of the nodes, topics and service'),
    ('lockstep', 'false', 'true: deterministic lockstep exchange; false: wall timers'),
    ('real_time_factor', '1.0', 'sim s per wall s, 0.0..1000.0 (lockstep: 0.0 = uncapped)'),
    ('record', 'false', 'true: run the recorder too, bag under runs/<stamp>-<scenario>/bag'),
)
BOOLEANS = ('true', 'false')
RTF_RANGE = (0.0, 1000.0)  # the simulator's real_time_factor range
_NAMESPACE = re.compile(r'/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*')


class LaunchArgumentError(ValueError):
    """A launch argument is refused; the message is one line naming it and the choices."""


@dataclass(frozen=True)
class LaunchArgs:
    """Checked launch arguments: the parameter files of the nodes and their settings."""

    scenario_file: Path
    vehicle_file: Path
    namespace: str
    lockstep: bool
    real_time_factor: float
    bag: Path | None  # record:=true: the recorder's bag directory


def _bool(name: str, raw: str) -> bool:
    if raw not in BOOLEANS:
        raise LaunchArgumentError(f"launch argument {name}: {raw!r} is not one of "
                                  f"{', '.join(BOOLEANS)}")
    return raw == 'true'


def _yaml_file(name: str, raw: str, choices: list[str], folder: Path) -> Path:
    if raw.endswith(('.yaml', '.yml')):
        path = Path(raw)
        if not path.is_file():
            raise LaunchArgumentError(f'launch argument {name}: file {raw!r} does not exist')
        return path
    path = folder / f'{raw}.yaml'
    if raw not in choices or not path.is_file():
        raise LaunchArgumentError(f"launch argument {name}: {raw!r} is not one of "
                                  f"{', '.join(choices)} (or a .yaml file)")
    return path


def parse_launch_args(raw: Mapping[str, str], runs: Path = Path('runs')) -> LaunchArgs:
    """Check the launch arguments ``raw`` (name -> string; missing ones take their default).

    ``runs`` is where ``record:=true`` puts its run directory.
    """
    known = {name for name, _, _ in LAUNCH_ARGUMENTS}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise LaunchArgumentError(f"launch argument {unknown[0]}: unknown (arguments: "
                                  f"{', '.join(sorted(known))})")
    args = {name: raw.get(name, default) for name, default, _ in LAUNCH_ARGUMENTS}
    config = config_dir()
    scenario_file = _yaml_file('scenario', args['scenario'], list_scenarios(),
                               config / 'scenarios')
    if args['vehicle']:
        vehicles = sorted(p.stem for p in config.glob('*.yaml'))
        vehicle_file = _yaml_file('vehicle', args['vehicle'], vehicles, config)
    else:
        try:
            vehicle_file = vehicle_path(_scenario_vehicle(scenario_file), scenario_file)
        except GliderConfigError as err:
            raise LaunchArgumentError(f'launch argument scenario: {err}') from None
    namespace = args['namespace']
    if not _NAMESPACE.fullmatch(namespace):
        raise LaunchArgumentError(f'launch argument namespace: {namespace!r} is not a ROS '
                                  'namespace (letters, digits, _ and /, not starting with a '
                                  'digit)')
    lockstep = _bool('lockstep', args['lockstep'])
    try:
        rtf = float(args['real_time_factor'])
    except ValueError:
        rtf = math.nan
    low, high = RTF_RANGE
    if not low <= rtf <= high:
        raise LaunchArgumentError(
            f"launch argument real_time_factor: {args['real_time_factor']!r} is not a number "
            f'in {low:g}..{high:g} (sim s per wall s; 0.0 = uncapped, lockstep only)')
    if rtf == 0.0 and not lockstep:
        raise LaunchArgumentError('launch argument real_time_factor: 0.0 (uncapped) needs '
                                  'lockstep:=true')
    bag = None
    if _bool('record', args['record']):
        stamp = time.strftime('%Y%m%d-%H%M%S')
        bag = runs / f'{stamp}-{scenario_file.stem}' / 'bag'
    return LaunchArgs(scenario_file, vehicle_file, namespace, lockstep, rtf, bag)


def _scenario_vehicle(scenario_file: Path) -> str:
    """The ``scenario.vehicle_file`` of a scenario file (relative to config/)."""
    try:
        doc = yaml.safe_load(scenario_file.read_text())
        (params,) = [body['ros__parameters'] for body in doc.values()]
        return str(params['scenario']['vehicle_file'])
    except (OSError, yaml.YAMLError, AttributeError, KeyError, TypeError, ValueError) as exc:
        raise LaunchArgumentError(f'launch argument scenario: {scenario_file} is not a '
                                  f'scenario file ({type(exc).__name__}: {exc})') from exc
