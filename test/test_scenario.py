"""Scenario files: every shipped scenario loads; bad files fail with actionable messages."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
import yaml

from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import config_dir, list_scenarios, load_scenario, scenario_path

EXPECTED = {"switch_2d", "target_700_100_2d", "target_1200_130_2d", "aligned_3d",
            "nonaligned_3d", "limited_3d"}


def test_shipped_scenarios_load() -> None:
    assert EXPECTED <= set(list_scenarios())
    for name in EXPECTED:
        sc = load_scenario(name)
        assert sc.name == name
        assert sc.files[0].name == sc.info.vehicle_file
        assert sc.timing.guidance_every >= 1
    assert load_scenario("limited_3d").control.limit_actuators
    assert not load_scenario("aligned_3d").control.limit_actuators
    nal = load_scenario("nonaligned_3d")
    assert nal.initial.kind == "state" and nal.initial.yaw_offset_deg == 180.0
    assert math.isclose(load_scenario("target_700_100_2d").target.position_ned[2], 100.0)


def _write(tmp_path: Path, body: str) -> Path:
    cfg = tmp_path / "config"
    (cfg / "scenarios").mkdir(parents=True)
    repo_cfg = Path(__file__).resolve().parent.parent / "config"
    (cfg / "rogue_2d.yaml").write_text((repo_cfg / "rogue_2d.yaml").read_text())
    p = cfg / "scenarios" / "s.yaml"
    p.write_text("/**:\n  ros__parameters:\n" + body)
    return p


HEAD = """    scenario:
      name: s
      vehicle_file: rogue_2d.yaml
      model: planar
      time_limit: 10.0
"""


def test_scenario_overrides_vehicle_file_sections(tmp_path: Path) -> None:
    p = _write(tmp_path, HEAD + "    target: {position_ned: [10.0, 0.0, 5.0]}\n"
               "    guidance: {d_max: 50.0}\n    timing: {guidance_period: 0.5}\n")
    sc = load_scenario(p)
    assert sc.guidance.d_max == 50.0 and sc.guidance.d_min == 1.0
    assert sc.timing.guidance_every == 5


@pytest.mark.parametrize(("body", "message"), [
    (HEAD, "exactly one of the sections 'target' and 'schedule'"),
    (HEAD + "    target: {position_ned: [1.0, 2.0]}\n", r"target\.position_ned: expected 3"),
    (HEAD + "    target: {position_ned: [1.0, 0.0, 1.0]}\n    wind: {u: 1.0}\n",
     r"unknown section\(s\) \['wind'\]"),
    (HEAD + "    target: {position_ned: [1.0, 0.0, 1.0]}\n    timing: {guidance_period: 0.15}\n",
     "integer multiple of control_period"),
    (HEAD.replace("planar", "2d") + "    target: {position_ned: [1.0, 0.0, 1.0]}\n",
     "scenario.model must be '3d' or 'planar'"),
    (HEAD + "    target: {position_ned: [1.0, 0.0, 1.0]}\n    initial: {kind: drift}\n",
     "initial.kind must be 'glide' or 'state'"),
])
def test_bad_scenarios_raise_with_key(tmp_path: Path, body: str, message: str) -> None:
    with pytest.raises(GliderConfigError, match=message):
        load_scenario(_write(tmp_path, body))


def test_unknown_scenario_lists_the_known_ones() -> None:
    with pytest.raises(GliderConfigError, match="aligned_3d"):
        scenario_path("no_such_scenario")


def test_a_scenario_file_that_is_not_there_is_said_so(tmp_path: Path) -> None:
    # it said "no scenario '...': not a file and not one of [18 names]"
    with pytest.raises(GliderConfigError, match=r"'[^']*none\.yaml': no such file$"):
        scenario_path(tmp_path / "none.yaml")
    (tmp_path / "dir.yaml").mkdir()
    with pytest.raises(GliderConfigError, match="a directory, not a file"):
        scenario_path(tmp_path / "dir.yaml")
    with pytest.raises(GliderConfigError, match="no such file"):
        scenario_path(tmp_path / "aligned_3d")
    assert scenario_path("aligned_3d").name == "aligned_3d.yaml"


def test_a_copied_scenario_finds_its_vehicle_file(tmp_path: Path) -> None:
    """The README's "copy one to make your own": a copy of aligned_3d.yaml in any folder
    finds slocum_3d.yaml in the installed config/ and flies the same mission; a vehicle file
    found nowhere is refused naming where it was looked for (it named '/slocum_3d.yaml')."""
    shipped = config_dir() / 'scenarios' / 'aligned_3d.yaml'
    for folder in (tmp_path, tmp_path / 'scenarios'):
        folder.mkdir(exist_ok=True)
        copy = folder / 'mine.yaml'
        copy.write_text(shipped.read_text())
        sc = load_scenario(copy)
        assert sc.files[0] == config_dir() / 'slocum_3d.yaml'
        assert sc.vehicle == load_scenario('aligned_3d').vehicle
    doc = yaml.safe_load(shipped.read_text())
    doc['/**']['ros__parameters']['scenario']['vehicle_file'] = 'nowhere_3d.yaml'
    (tmp_path / 'bad.yaml').write_text(yaml.safe_dump(doc))
    with pytest.raises(GliderConfigError, match=r"vehicle_file 'nowhere_3d.yaml' not found in "
                       + re.escape(str(tmp_path.parent))):
        load_scenario(tmp_path / 'bad.yaml')
