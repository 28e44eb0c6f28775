"""Synthetic CTD (docs/MODEL.md "Synthetic CTD"): TEOS-10 round trips with the noise off,
the configured noise, seeded; the headless loop samples it every ctd.period; bad sections
refused."""

from __future__ import annotations

import dataclasses

import gsw
import numpy as np
import pytest

from glider_ros.model.ctd import CTD, CTDConfig
from glider_ros.model.params import GliderConfigError, section_to_dataclass
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission

PROFILE = {"depths": [0.0, 50.0, 200.0], "potential_temperature": [15.0, 10.0, 8.0],
           "salinity": [33.4, 33.8, 34.1]}


def _cfg(**kw: object) -> CTDConfig:
    return section_to_dataclass(CTDConfig, {**PROFILE, **kw}, "f.yaml", "ctd")


def test_noise_off_gives_the_profile_back() -> None:
    ctd = CTD(_cfg(temperature_noise=0.0, conductivity_noise=0.0), 36.8, -122.0)
    for z in (0.0, 25.0, 50.0, 120.0, 250.0):
        pt, sp, lat, lon = ctd.water(z)
        assert (lat, lon) == (36.8, -122.0)  # the profile is at the datum
        s = ctd.sample(0.0, z)
        assert s.salinity == pytest.approx(sp, abs=1e-9)  # PSS-78 inverts C_from_SP
        assert s.pressure == pytest.approx(float(gsw.p_from_z(-z, 36.8)), abs=1e-9)
        sa = gsw.SA_from_SP(sp, s.pressure, -122.0, 36.8)
        assert float(gsw.pt0_from_t(sa, s.temperature, s.pressure)) == pytest.approx(pt,
                                                                                     abs=1e-6)
        assert s.density == pytest.approx(float(gsw.rho(sa, gsw.CT_from_pt(sa, pt),
                                                        s.pressure)), abs=1e-6)
    deep, shallow = ctd.sample(0.0, 200.0), ctd.sample(0.0, 0.0)
    assert deep.pressure > 200.0 > shallow.pressure == 0.0
    assert deep.density > shallow.density + 1.0  # colder, saltier, compressed
    assert 3.0 < shallow.conductivity < 5.0  # S/m of sea water at 15 degC, 33.4 PSU


def test_noise_is_configured_and_seeded() -> None:
    cfg = _cfg(temperature_noise=0.01, conductivity_noise=0.001, seed=7)
    a, b = CTD(cfg, 36.8, -122.0), CTD(cfg, 36.8, -122.0)
    truth = CTD(_cfg(temperature_noise=0.0, conductivity_noise=0.0), 36.8, -122.0)
    ref = truth.sample(0.0, 60.0)
    samples = [a.sample(0.0, 60.0) for _ in range(4000)]
    assert samples[:5] == [b.sample(0.0, 60.0) for _ in range(5)]
    t = np.array([s.temperature for s in samples])
    c = np.array([s.conductivity for s in samples])
    assert np.std(t) == pytest.approx(0.01, rel=0.05)
    assert np.std(c) == pytest.approx(0.001, rel=0.05)
    assert np.mean(t) == pytest.approx(ref.temperature, abs=0.001)


def test_headless_samples_every_period() -> None:
    sc = load_scenario("survey_3d")
    sc = dataclasses.replace(sc, info=dataclasses.replace(sc.info, time_limit=300.0))
    mission = build_mission(sc)
    mission.run()
    smp = mission.loop.ctd_samples
    assert [s.t for s in smp[:3]] == pytest.approx([0.0, 1.0, 2.0])
    assert len(smp) == 300
    assert max(s.pressure for s in smp) > 30.0  # it dives while it samples


@pytest.mark.parametrize(("section", "why"), [
    ({**PROFILE, "depths": [0.0, 0.0, 10.0]}, "increase"),
    ({**PROFILE, "salinity": [33.0, 50.0, 34.0]}, "salinity"),
    ({**PROFILE, "salinity": [33.0]}, "same length"),
    ({**PROFILE, "temperature_noise": -1.0}, ">= 0"),
])
def test_bad_sections_refused(section: dict, why: str) -> None:
    with pytest.raises(GliderConfigError, match=why):
        section_to_dataclass(CTDConfig, section, "f.yaml", "ctd")


def test_ctd_needs_a_datum_and_a_whole_period() -> None:
    from glider_ros.model.params import merge_parameter_files
    from glider_ros.model.scenario import scenario_from_parameters

    sc = load_scenario("survey_3d")
    merged = merge_parameter_files(*sc.files)
    no_datum = {k: v for k, v in merged.items() if k != "datum"}
    no_datum["current"] = {"kind": "uniform", "north": 0.0, "east": 0.05}
    no_datum["navigation"] = {"source": "truth"}
    with pytest.raises(GliderConfigError, match="ctd needs the 'datum'"):
        scenario_from_parameters(no_datum, "x")
    merged["ctd"] = {**merged["ctd"], "period": 0.15}
    with pytest.raises(GliderConfigError, match=r"ctd\.period"):
        scenario_from_parameters(merged, "x")
