"""What a bag must carry besides its messages for the analysis to need the bag alone.

The mission's figures that no message holds (depth band, surface depth, model, scenario,
energy figures, datum, ...) as ``key=value`` entries: glider-mission gives them to its
recorder (metadata.yaml ``custom_data``), and the guidance node publishes the same entries
on ``mission_info`` (std_msgs/String: a JSON object of strings, latched), with the dive band
in effect, so that a bag any recorder made of a hand-started graph carries them too
(docs/CONTRACT.md). No rclpy here: the nodes, the runner and the analysis share it.
"""

from __future__ import annotations

import dataclasses
import json

from glider_ros.model.energy import EnergyConfig
from glider_ros.model.scenario import Scenario

#: the guidance's latched topic of :func:`scenario_custom_data` (JSON), relative name
MISSION_INFO_TOPIC = 'mission_info'


def energy_custom_data(cfg: EnergyConfig, gravity: float) -> dict[str, str]:
    """The ``custom_data`` entries that carry a mission's energy figures into its bag (so
    that the analysis needs the bag alone): ``energy`` (JSON of the ``energy:`` section) and
    ``gravity`` (m/s²)."""
    return {'energy': json.dumps(dataclasses.asdict(cfg), sort_keys=True),
            'gravity': repr(gravity)}


def scenario_custom_data(sc: Scenario, band: tuple[float, float] | None = None
                         ) -> dict[str, str]:
    """The entries of scenario ``sc`` the bag analysis reads: ``scenario``, ``model``,
    ``d_min``, ``d_max`` (m; ``band`` if given, the dive band a mission flies, else the
    guidance section's), ``surface_depth``, ``cylinder_radius`` (m), the energy figures,
    the datum (``datum_*``), ``target_drifts`` and ``navigation`` when they apply."""
    g = sc.guidance
    d_min, d_max = band if band is not None else (g.d_min, g.d_max)
    out = {'scenario': sc.name, 'model': sc.info.model, 'd_min': repr(float(d_min)),
           'd_max': repr(float(d_max)), 'surface_depth': repr(g.surface_depth),
           'cylinder_radius': repr(g.cylinder_radius),
           **energy_custom_data(sc.energy, sc.vehicle.g)}
    if sc.datum is not None:  # the odom origin on WGS84 (glider-export)
        out.update(datum_latitude_deg=repr(sc.datum.latitude_deg),
                   datum_longitude_deg=repr(sc.datum.longitude_deg),
                   datum_height=repr(sc.datum.height))
    if sc.current is not None and sc.current.target_drifts:
        out['target_drifts'] = 'true'  # the status's target moves with the water
    if sc.navigation.onboard:
        out['navigation'] = sc.navigation.source
    return out


def info_to_text(entries: dict[str, str]) -> str:
    """The ``mission_info`` message text of ``entries``."""
    return json.dumps(entries, sort_keys=True)


def info_from_text(text: str) -> dict[str, str]:
    """The entries of a ``mission_info`` message text.

    Raises
    ------
    ValueError
        Not a JSON object of strings.
    """
    try:
        doc = json.loads(text)
    except json.JSONDecodeError:
        doc = None
    if not isinstance(doc, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                            for k, v in doc.items()):
        raise ValueError(f'mission_info: not a JSON object of strings: {text[:60]!r}')
    return doc
