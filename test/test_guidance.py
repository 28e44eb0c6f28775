"""Guidance logic (thesis ch. 4) on synthetic states: boundary check, sector of sight with
course-index memory, target reached, surfacing, 3D cylinder + spiral kept to the surface,
line-of-sight turn and heading hold."""

from __future__ import annotations

import dataclasses
import math

import pytest

from glider_ros.model.frames import quat_from_euler
from glider_ros.model.guidance import (
    GlideMode,
    GlideTable,
    Guidance2D,
    Guidance3D,
    GuidanceConfig,
    MissionState,
)
from glider_ros.model.outcome import Outcome
from glider_ros.model.params import GliderConfigError, section_to_dataclass

TABLE = GlideTable(
    down=(-0.5, (0.004, 0.0, 0.04), 1.354),
    up=(0.5, (-0.004, 0.0, 0.04), 0.646),
    spiral=(0.5, (-0.003, 0.012, 0.04), 0.646),
)
CFG2 = GuidanceConfig(d_min=1.0, d_max=200.0, xi_up_deg=30.0, xi_down_deg=-30.0, r_p3=0.04,
                      V_d=0.3)
CFG3 = GuidanceConfig(d_min=2.0, d_max=100.0, xi_up_deg=30.0, xi_down_deg=-30.0, r_p3=0.04,
                      V_d=0.3, heading_gain=0.02)


def xz(x: float, z: float) -> tuple[float, ...]:
    """Planar state at (x, z); the guidance reads only position."""
    return (x, z, 0.0, 0.0, 0.3, 0.0, 0.0, 0.04, 0.0, 0.0, 1.0)


def x3(x: float, y: float, z: float, psi: float = 0.0) -> tuple[float, ...]:
    return (x, y, z, *quat_from_euler(psi, 0.0, 0.0), *([0.0] * 13))


def test_2d_starts_down_and_keeps_course_inside_sector() -> None:
    g = Guidance2D(CFG2, TABLE)
    assert g.mission_state == MissionState.IDLE
    assert g.update(0.0, xz(0, 0)).mode == GlideMode.HOLD
    g.set_target(0.0, (700.0, 0.0, 100.0), xz(0, 0))
    sp = g.update(0.0, xz(0, 0))
    assert (sp.mode, sp.xi_d, sp.m_b_d) == (GlideMode.DOWN, -0.5, 1.354)
    # inside the sector (line of sight −8°): keep going down
    assert g.update(1.0, xz(0.0, 50.0)).mode == GlideMode.DOWN


def test_2d_boundary_check_then_memory() -> None:
    g = Guidance2D(CFG2, TABLE)
    g.set_target(0.0, (2000.0, 0.0, 100.0), xz(0, 0))
    assert g.update(0.0, xz(100.0, 200.5)).mode == GlideMode.UP  # below d_max: up (eq. 4.1)
    assert g.update(1.0, xz(110.0, 150.0)).mode == GlideMode.UP  # inside: memory u0
    assert g.update(2.0, xz(200.0, 0.5)).mode == GlideMode.DOWN  # above d_min: down
    assert g.update(3.0, xz(210.0, 50.0)).mode == GlideMode.DOWN
    kinds = [(e.kind, e.data.get("which")) for e in g.events if e.kind == "boundary"]
    assert kinds == [("boundary", "d_max"), ("boundary", "d_min")]


def test_2d_sector_of_sight_takes_the_nearer_ray() -> None:
    g = Guidance2D(CFG2, TABLE)
    g.set_target(0.0, (700.0, 0.0, 100.0), xz(0, 0))
    # target 40° below the horizon: outside the sector, nearer the lower ray → down
    assert g.update(0.0, xz(700.0 - 100.0 / math.tan(math.radians(40.0)), 0.0 + 0.0)).mode \
        == GlideMode.DOWN
    # target 40° above: nearer the upper ray → up (eqs. 4.3–4.5)
    assert g.update(1.0, xz(700.0 - 50.0 / math.tan(math.radians(40.0)), 150.0)).mode \
        == GlideMode.UP
    # back inside the sector: memory keeps "up"
    assert g.update(2.0, xz(500.0, 120.0)).mode == GlideMode.UP


def test_2d_target_missed_by_passing_then_surfaces() -> None:
    g = Guidance2D(CFG2, TABLE)
    g.set_target(0.0, (700.0, 0.0, 100.0), xz(0, 0))
    g.update(0.0, xz(690.0, 95.0))
    sp = g.update(1.0, xz(700.5, 103.0))  # passed the vertical through the target, 3 m off
    assert sp.mode == GlideMode.SURFACE and sp.xi_d > 0.0 and sp.m_b_d == 0.646
    assert g.mission_state == MissionState.SURFACING
    (ev,) = [e for e in g.events if e.kind == "target_missed"]
    assert ev.data["criterion"] == "passed"
    assert g.outcome == Outcome.MISSED and g.miss_distance == pytest.approx(math.hypot(0.5, 3))
    assert g.update(2.0, xz(800.0, 10.0)).mode == GlideMode.SURFACE
    assert g.update(3.0, xz(820.0, -0.01)).mode == GlideMode.HOLD
    assert g.mission_state == MissionState.COMPLETE
    assert g.events[-1].kind == "surfaced"


def test_2d_target_reached_at_closest_approach_within_radius() -> None:
    g = Guidance2D(CFG2, TABLE)
    g.set_target(0.0, (700.0, 0.0, 100.0), xz(0, 0))
    g.update(0.0, xz(698.0, 100.5))  # 2.06 m: outside reach_radius
    g.update(1.0, xz(699.0, 101.0))  # 1.41 m
    assert g.mission_state == MissionState.TRANSIT
    # range grows again while still short of x_p (e.g. a pass below the target)
    g.update(2.0, xz(699.5, 102.0))
    assert g.mission_state == MissionState.SURFACING
    (ev,) = [e for e in g.events if e.kind == "target_reached"]
    assert ev.data["criterion"] == "closest"
    assert g.outcome == Outcome.REACHED and g.miss_distance == pytest.approx(math.sqrt(2))


def test_3d_aligned_sawtooth_with_heading_hold_and_sign_per_leg() -> None:
    g = Guidance3D(CFG3, TABLE)
    s = x3(20.0, 20.0, 0.0, math.atan2(40.0, 480.0))
    g.set_target(0.0, (500.0, 60.0, 0.0), s)
    sp = g.update(0.0, s)
    assert sp.mode == GlideMode.DOWN and sp.hold_heading and sp.heading_gain == 0.02
    assert sp.psi_d == pytest.approx(math.atan2(40.0, 480.0))
    assert g.update(1.0, x3(100.0, 27.0, 100.2)).mode == GlideMode.UP
    assert g.update(2.0, x3(150.0, 30.0, 50.0)).mode == GlideMode.UP
    sp = g.update(3.0, x3(200.0, 33.0, 1.9))
    assert sp.mode == GlideMode.DOWN and sp.m_b_d == 1.354


def test_3d_cylinder_spiral_kept_until_surface() -> None:
    g = Guidance3D(CFG3, TABLE)
    g.set_target(0.0, (500.0, 60.0, 0.0), x3(20.0, 20.0, 0.0, math.atan2(40.0, 480.0)))
    sp = g.update(0.0, x3(491.0, 59.0, 70.0))  # 9.06 m from the axis
    assert sp.mode == GlideMode.SPIRAL_UP and not sp.hold_heading
    assert sp.r_p_d == TABLE.spiral[1]
    # the helix leaves the cylinder: NOTES item 6, the spiral continues to the surface
    assert g.update(1.0, x3(470.0, 40.0, 40.0)).mode == GlideMode.SPIRAL_UP
    assert g.update(2.0, x3(470.0, 80.0, -0.05)).mode == GlideMode.HOLD
    assert g.mission_state == MissionState.COMPLETE
    assert [e.kind for e in g.events][-1] == "surfaced"


def test_3d_turn_when_facing_away_then_transit() -> None:
    g = Guidance3D(CFG3, TABLE)
    away = x3(10.0, 30.0, 0.0, math.pi)
    g.set_target(0.0, (460.0, 40.0, 0.0), away)
    sp = g.update(0.0, away)
    assert sp.mode == GlideMode.TURN and sp.hold_heading and sp.xi_d < 0.0
    los = math.atan2(10.0, 450.0)
    # aligned but still turning fast: not complete (NOTES item 5)
    g.update(1.0, x3(10.0, 30.0, 5.0, los - 0.05))
    assert g.update(2.0, x3(10.0, 30.0, 6.0, los + 0.01)).mode == GlideMode.TURN
    g.update(3.0, x3(10.0, 30.0, 7.0, los + 0.0105))
    assert g.update(4.0, x3(10.0, 30.0, 8.0, los + 0.011)).mode == GlideMode.DOWN
    assert [e.kind for e in g.events].count("turn_complete") == 1


def test_3d_boundary_check_holds_during_the_turn() -> None:
    """Issue 9 item 6: a turn that reaches d_max climbs (heading still held) and turns on,
    and at d_min dives again in TURN until the turn is complete."""
    g = Guidance3D(CFG3, TABLE)
    g.set_target(0.0, (460.0, 40.0, 0.0), x3(10.0, 30.0, 0.0, math.pi))
    assert g.update(0.0, x3(10.0, 30.0, 50.0, math.pi)).mode == GlideMode.TURN
    sp = g.update(1.0, x3(10.0, 30.0, 100.5, math.pi))
    assert sp.mode == GlideMode.UP and sp.xi_d > 0.0 and sp.hold_heading
    assert sp.psi_d == pytest.approx(math.atan2(10.0, 450.0))
    assert [e.data.get("which") for e in g.events if e.kind == "boundary"] == ["d_max"]
    assert g.update(2.0, x3(10.0, 30.0, 50.0, math.pi / 2)).mode == GlideMode.UP
    assert g.update(3.0, x3(10.0, 30.0, 1.5, math.pi / 2)).mode == GlideMode.TURN
    assert "turn_complete" not in [e.kind for e in g.events]


def test_set_target_replans_from_current_position() -> None:
    g = Guidance3D(CFG3, TABLE)
    g.set_target(0.0, (500.0, 60.0, 0.0), x3(0.0, 0.0, 0.0, math.atan2(60.0, 500.0)))
    g.update(0.0, x3(400.0, 50.0, 100.5))
    assert g.mode == GlideMode.UP
    here = x3(400.0, 50.0, 60.0, math.atan2(60.0, 500.0))
    g.set_target(10.0, (0.0, 0.0, 0.0), here)  # behind the glider now
    sp = g.update(10.0, here)
    assert sp.mode == GlideMode.TURN
    assert sp.psi_d == pytest.approx(math.atan2(-50.0, -400.0))
    assert g.distance_to_target == pytest.approx(math.hypot(400.0, 50.0))


@pytest.mark.parametrize('guidance', [Guidance2D(CFG2, TABLE), Guidance3D(CFG3, TABLE)])
def test_abort_setpoint_is_the_up_glide_without_heading_law(
        guidance: Guidance2D | Guidance3D) -> None:
    sp = guidance.abort_setpoint()
    assert sp.mode == GlideMode.SURFACE
    assert (sp.xi_d, sp.r_p_d, sp.m_b_d) == TABLE.up
    assert not sp.hold_heading and sp.heading_gain == 0.0


def test_guidance_config_validation_messages() -> None:
    good = dataclasses.asdict(CFG2)
    with pytest.raises(GliderConfigError, match=r"g\.yaml: guidance\.d_mx: unknown key"):
        section_to_dataclass(GuidanceConfig, {**good, "d_mx": 3.0}, "g.yaml", "guidance")
    with pytest.raises(GliderConfigError, match="d_min < d_max"):
        section_to_dataclass(GuidanceConfig, {**good, "d_min": 300.0}, "g.yaml", "guidance")
    bad = {k: v for k, v in good.items() if k != "V_d"}
    with pytest.raises(GliderConfigError, match=r"guidance\.V_d: missing required key"):
        section_to_dataclass(GuidanceConfig, bad, "g.yaml", "guidance")
    with pytest.raises(GliderConfigError, match="spiral"):
        Guidance3D(CFG3, dataclasses.replace(TABLE, spiral=None))


def test_surfaced_event_names_its_sample_apart_from_the_metric() -> None:
    """The surfaced event is the first guidance sample at the surface (its fields say
    sample_*), the surfacing metrics the interpolated crossing of z = 0: on aligned_3d
    25.89 m against 26.02 m, as docs/MODEL.md gives them (the event's distance_m read as
    the metric's, and disagreed)."""
    from model_fixtures import scenario_run

    res = scenario_run("aligned_3d")
    (ev,) = [e for e in res.events if e.kind == "surfaced"]
    assert set(ev.data) == {"sample_position_ned", "sample_distance_m"}
    assert ev.data["sample_position_ned"][2] <= 0.0 == res.metrics["surfacing_point_ned"][2]
    assert round(ev.data["sample_distance_m"], 2) == 25.89
    assert round(res.metrics["surfacing_distance_m"], 2) == 26.02
    assert ev.t - 1.0 < res.metrics["mission_time_s"] <= ev.t
