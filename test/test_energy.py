"""Energy model (docs/MODEL.md "Energy"): hydraulic work against the sea pressure over the
efficiency, pump starts, shifter travel, hotel load diving and at the surface, one call per
surfacing; the running meter equals the batch; pump energy grows with the dive depth; the
headless metrics of aligned_3d; bad figures refused."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from glider_ros.model.energy import (
    WH,
    EnergyConfig,
    EnergyMeter,
    EnergyUse,
    endurance,
    mission_energy,
)
from glider_ros.model.params import GliderConfigError, section_to_dataclass
from glider_ros.model.scenario import load_scenario
from glider_ros.model.simulate import build_mission
from glider_ros.model.track import track_from_result

G = 9.81


def test_pump_out_works_against_pressure_water_in_is_free() -> None:
    cfg = EnergyConfig(pump_activation_energy=0.0, hotel_power_diving=0.0)
    n, dt, z, rate = 101, 0.1, 80.0, -2e-4  # 2 g/s out at 80 m for 10 s
    t = np.arange(n) * dt
    m_b = 1.0 + rate * t
    use = mission_energy(cfg, G, t, np.full(n, z), m_b, np.zeros((n, 3)))
    pumped = -rate * (n - 1) * dt  # kg
    # p dV = (rho g z)(m / rho) = g z m, over the efficiency
    assert use.pump == pytest.approx(G * z * pumped / cfg.pump_efficiency, rel=1e-9)
    assert use.pump_starts == 1
    intake = mission_energy(cfg, G, t, np.full(n, z), m_b[::-1], np.zeros((n, 3)))
    assert intake.pump == 0.0 and intake.pump_starts == 0
    deeper = mission_energy(cfg, G, t, np.full(n, 2 * z), m_b, np.zeros((n, 3)))
    assert deeper.pump == pytest.approx(2 * use.pump, rel=1e-12)


def test_surfacings_counted_once_per_dive() -> None:
    # bobbing at the top without reaching d_min, a NaN sample and a start on the surface
    # count nothing; three dives below d_min = 2 m, each back to the surface, count three
    z = np.array([0.0, 1.0, 0.0, 5.0, np.nan, 0.5, -0.1, 1.5, 0.0, 3.0, 2.0, 1.0, 0.0, 0.0,
                  8.0, 0.0, 4.0])
    use = mission_energy(EnergyConfig(), G, np.arange(len(z)) * 1.0, z,
                         np.ones(len(z)), np.zeros((len(z), 3)), surface_depth=0.0, d_min=2.0)
    assert use.surfacings == 3


def test_starts_shifter_hotel_and_calls() -> None:
    cfg = EnergyConfig()
    t = np.arange(8) * 10.0
    z = np.array([0.0, 5.0, 20.0, 20.0, 10.0, 0.0, 0.0, 0.0])  # one dive, one surfacing
    rate = np.array([0.0, -1e-4, -1e-4, 0.0, -1e-4, 0.0, 0.0])  # two pump starts
    m_b = np.concatenate(([1.0], 1.0 + np.cumsum(rate * 10.0)))
    r_p = np.zeros((8, 3))
    r_p[3:, 0] = 0.01  # 1 cm of travel
    use = mission_energy(cfg, G, t, z, m_b, r_p, surface_depth=0.0, d_min=2.0)
    assert use.pump_starts == 2 and use.surfacings == 1
    assert use.shifter == pytest.approx(0.01 * cfg.shifter_energy_per_m)
    surface = np.count_nonzero(z[:-1] <= 0.0) * 10.0
    assert use.hotel == pytest.approx(surface * cfg.hotel_power_surface
                                      + (70.0 - surface) * cfg.hotel_power_diving)
    assert use.comms == cfg.comms_power * cfg.comms_time
    assert use.time_s == 70.0


def _aligned() -> tuple:
    sc = load_scenario("aligned_3d")
    res = build_mission(sc).run()
    return sc, res


def test_meter_equals_batch_on_aligned_3d() -> None:
    sc, res = _aligned()
    tr = track_from_result(res)
    cfg, gd = sc.energy, sc.guidance
    batch = mission_energy(cfg, sc.vehicle.g, res.t, tr.pos_ned[:, 2], tr.m_b, tr.r_p,
                           gd.surface_depth, gd.d_min)
    meter = EnergyMeter(cfg, sc.vehicle.g, gd.surface_depth, gd.d_min)
    z, r, m_b = tr.pos_ned[:, 2], tr.r_p, tr.m_b
    for k in range(len(res.t) - 1):
        meter.step(res.t[k + 1] - res.t[k], z[k], m_b[k + 1] - m_b[k],
                   float(np.linalg.norm(r[k + 1] - r[k])), z[k + 1])
    # the ballast is integrated exactly: its change is the held rate u4 over the period
    held = mission_energy(cfg, sc.vehicle.g, res.t, z, np.concatenate(
        ([m_b[0]], m_b[0] + np.cumsum(res.u4[:-1] * np.diff(res.t)))), r, gd.surface_depth,
        gd.d_min)
    assert held.pump == pytest.approx(batch.pump, rel=1e-9)
    for name in ("pump", "shifter", "hotel", "comms"):
        assert getattr(meter.use, name) == pytest.approx(getattr(batch, name), rel=1e-9)
    assert (meter.use.pump_starts, meter.use.surfacings) == (batch.pump_starts,
                                                             batch.surfacings)
    assert batch.surfacings == 1 and batch.pump > 0.0 and batch.shifter > 0.0
    assert meter.fraction == pytest.approx(1.0 - batch.total / cfg.battery_capacity)
    # the headless metrics are this account
    m = res.metrics["energy"]
    assert m["energy_pump_wh"] == pytest.approx(batch.pump / WH)
    assert m["energy_total_wh"] == pytest.approx(batch.total / WH)
    made_good = np.hypot(*(tr.pos_ned[-1, :2] - tr.pos_ned[0, :2]))
    assert m["wh_per_km"] == pytest.approx(batch.total / WH / (made_good / 1000.0))
    assert m["endurance_days"] == pytest.approx(
        cfg.battery_capacity / batch.total * batch.time_s / 86400.0)


def test_pump_energy_grows_with_dive_depth() -> None:
    sc = load_scenario("aligned_3d")
    pump = []
    for d_max in (40.0, 70.0, 100.0):
        gd = dataclasses.replace(sc.guidance, d_max=d_max)
        res = build_mission(dataclasses.replace(sc, guidance=gd)).run()
        dives = res.metrics["energy"]
        pump.append(dives["energy_pump_wh"] / max(dives["pump_starts"], 1))
    assert pump[0] < pump[1] < pump[2]  # per pump start: deeper inflections cost more


def test_endurance_undefined_without_energy_or_way_made() -> None:
    cfg = EnergyConfig()
    out = endurance(cfg, EnergyUse(), 0.0)
    assert out["wh_per_km"] is None and out["endurance_days"] is None
    out = endurance(cfg, EnergyUse(hotel=3600.0, time_s=7200.0), 1000.0)
    assert out["mean_power_w"] == pytest.approx(0.5)
    assert out["endurance_km"] == pytest.approx(cfg.battery_capacity / 3600.0)


@pytest.mark.parametrize(("key", "value", "why"), [
    ("pump_efficiency", 1.5, "<= 1"),
    ("pump_efficiency", 0.0, "> 0"),
    ("hotel_power_diving", -0.1, ">= 0"),
    ("end_below", 1.0, "below energy.initial_charge"),
    ("battery_capacity_wh", 0.0, "> 0"),
])
def test_bad_figures_refused(key: str, value: float, why: str) -> None:
    with pytest.raises(GliderConfigError, match=why.replace(".", r"\.")):
        section_to_dataclass(EnergyConfig, {key: value}, "f.yaml", "energy")


def test_vehicle_file_figures_are_the_defaults() -> None:
    """config/slocum_3d.yaml states the documented defaults (one set of figures)."""
    sc = load_scenario("aligned_3d")
    assert sc.energy == EnergyConfig()


def test_bag_energy_figures_from_custom_data() -> None:
    from glider_ros.bag.analysis import energy_from_custom_data
    from glider_ros.bag.mission_info import energy_custom_data

    cfg = EnergyConfig(hotel_power_diving=0.7, end_below=0.2)
    assert energy_from_custom_data(energy_custom_data(cfg, 9.8)) == (cfg, 9.8, "bag")
    assert energy_from_custom_data({}) == (EnergyConfig(), 9.81, "defaults")
    with pytest.raises(ValueError, match="custom_data energy"):
        energy_from_custom_data({"energy": '{"pump_efficiency": 2.0}'})
    with pytest.raises(ValueError, match="custom_data energy"):
        energy_from_custom_data({"energy": "not json"})
