"""The figures a glider engineer reads at a glance: what each one draws and leaves out."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest
from matplotlib.patches import Circle
from test_bag_writer import _mission_bag

from glider_ros.bag.analysis import (
    MissionSeries,
    load_series,
    mission_metrics,
    stop_custom_data,
)
from glider_ros.bag.metadata import read_metadata_file, write_metadata_file
from glider_ros.bag.plots import events, figures, plot_all
from glider_ros.model.outcome import OutcomeReason


@pytest.fixture(scope='module')
def planar_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp('plots') / 'mission'
    _mission_bag(bag)
    return bag


@pytest.fixture(scope='module')
def planar(planar_bag: Path) -> MissionSeries:
    return load_series(planar_bag)


def _labels(fig: object) -> list[str]:
    return [line.get_label() for ax in fig.axes  # type: ignore[attr-defined]
            for line in ax.get_lines()]


def test_planar_figures_leave_out_what_the_plane_cannot_have(planar: MissionSeries) -> None:
    figs = figures(planar, (10.0, 40.0))
    assert [ax.name for ax in figs['path.png'].axes] == ['rectilinear']  # no 3D, no top view
    (pitch,) = figs['euler.png'].axes  # ψ and φ are zero in the plane: not drawn
    assert pitch.get_ylabel() == 'pitch θ (deg)'
    labels = _labels(figs['masses.png'])
    assert {'r_P1', 'r_P1d', 'r_P3', 'r_P3d', 'm_b', 'm_bd'} <= set(labels)
    assert 'r_P2' not in labels
    assert 'ξ_d commanded' in _labels(figs['depth_pitch.png'])
    timeline = figs['depth_pitch.png'].axes[0]
    names = {t.get_text() for t in timeline.texts}
    assert {'DOWN', 'UP', 'TRANSIT'} <= names and 'HOLD' not in names  # only what occurs
    depth = figs['depth_pitch.png'].axes[1]
    band = {line.get_label(): line.get_linestyle() for line in depth.get_lines()
            if line.get_label().startswith('d_m')}
    assert len(band) == 2 and len(set(band.values())) == 2  # d_min and d_max differ
    assert any('closest approach' in label for label in _labels(figs['path.png']))
    assert any(label.startswith('surfaced') for label in _labels(figs['path.png']))


def test_truncated_mission_says_incomplete(planar: MissionSeries, tmp_path: Path) -> None:
    cut = dataclasses.replace(planar, t_complete=None)
    for name, fig in figures(cut, (10.0, 40.0)).items():
        assert fig._suptitle is not None and 'INCOMPLETE' in fig._suptitle.get_text(), name
    full = figures(planar, (10.0, 40.0))
    assert all(fig._suptitle is None for fig in full.values())
    report = {t.get_text() for ax in full['report.png'].axes for t in ax.texts}
    outcome = mission_metrics(planar, bounds=(10.0, 40.0))['outcome']
    assert any(f'outcome: {outcome}' in text for text in report)  # the outcome, not INCOMPLETE
    assert not any('INCOMPLETE' in text for text in report)
    cut_report = {t.get_text() for ax in figures(cut, (10.0, 40.0))['report.png'].axes
                  for t in ax.texts}
    assert any('outcome: INCOMPLETE' in text for text in cut_report)
    paths = plot_all(cut, tmp_path, (10.0, 40.0))
    assert [p.name for p in paths] == ['path.png', 'depth_pitch.png', 'masses.png',
                                       'euler.png', 'report.png', 'energy.png']


def test_state_of_charge_axis_reads_in_percent(planar: MissionSeries) -> None:
    """A short mission's state of charge changes in the seventh digit: the axis reads the
    percentages themselves (it read ticks of -8e-05 ... 0 under an offset of 90)."""
    t = np.linspace(0.0, 160.0, 50)
    worn = dataclasses.replace(planar, t_battery=t, battery_fraction=0.9 - 1e-8 * t,
                               battery_power=np.full(50, 1.2))
    fig = figures(worn, (10.0, 40.0))['energy.png']
    fig.canvas.draw()
    soc = next(ax for ax in fig.axes if ax.get_ylabel() == 'state of charge (%)')
    ticks = [float(t.get_text().replace('\u2212', '-')) for t in soc.get_yticklabels()
             if t.get_text()]
    assert ticks and all(89.99 < v <= 90.01 for v in ticks)


def test_long_missions_are_in_hours(planar: MissionSeries) -> None:
    assert figures(planar, None)['euler.png'].axes[-1].get_xlabel() == 'time (s)'
    stretch = 200.0  # 160 s -> 8.9 h
    long = dataclasses.replace(planar, t=planar.t * stretch,
                               t_internal=planar.t_internal * stretch,
                               t_mode=planar.t_mode * stretch, t_state=planar.t_state * stretch,
                               t_complete=planar.t_complete * stretch)
    for name in ('depth_pitch.png', 'masses.png', 'euler.png'):
        assert figures(long, None)[name].axes[-1].get_xlabel() == 'time (h)', name


def _helix_series() -> MissionSeries:
    """A 3D run: straight north 400 m diving to 80 m, a turn, then a spiral up around
    the target at (450, 30) m inside a 10 m cylinder."""
    t = np.arange(0.0, 3000.0, 1.0)
    leg = t < 2000.0
    x = np.where(leg, t * 0.2, 400.0 + 45.0 + 5.0 * np.cos((t - 2000.0) / 50.0))
    y = np.where(leg, 0.015 * t, 30.0 + 5.0 * np.sin((t - 2000.0) / 50.0))
    z = np.where(leg, np.minimum(t * 0.08, 80.0), 80.0 - 0.08 * (t - 2000.0))
    euler = np.column_stack([np.where(leg, 0.1, (t - 2000.0) / 50.0 + np.pi / 2),
                             np.full_like(t, -0.4), np.where(leg, 0.0, 0.4)])
    t_mode = np.arange(0.0, 3000.0, 10.0)
    mode = np.where(t_mode < 500.0, 4, np.where(t_mode < 2000.0, 2, 3))
    return MissionSeries(
        t=t, pos_ned=np.column_stack([x, y, z]), euler=euler, t_internal=t,
        r_p=np.zeros((len(t), 3)), m_b=np.ones(len(t)), m_b_dot=np.zeros(len(t)),
        t_mode=t_mode, mode=mode, xi_d=np.full(len(t_mode), -0.5),
        r_pd=np.zeros((len(t_mode), 3)), m_bd=np.ones(len(t_mode)),
        psi_d=np.where(mode == 3, np.nan, 0.1), t_state=t_mode,
        state=np.where(t_mode < 2000.0, 1, np.where(t_mode < 2990.0, 2, 3)),
        t_complete=2990.0, target_ned=np.array([450.0, 30.0, 0.0]),
        custom_data={'model': '3d', 'scenario': 'helix', 'cylinder_radius': '10.0'})


def test_3d_path_is_to_scale_with_cylinder_and_events() -> None:
    s = _helix_series()
    metrics = mission_metrics(s, bounds=(2.0, 100.0))
    labels = [label for _, label in events(s, metrics)]
    assert labels[0] == 'turn' and labels[-1] == 'surfaced'
    assert any('cylinder entry' in label for label in labels)
    fig = figures(s, (2.0, 100.0), metrics)['path.png']
    ax3, top, _ = fig.axes
    assert ax3.name == '3d'
    east, north, depth = (np.ptp(lim) for lim in (ax3.get_xlim(), ax3.get_ylim(),
                                                   ax3.get_zlim()))
    aspect = np.asarray(ax3.get_box_aspect())
    np.testing.assert_allclose(aspect / aspect[1], [east / north, 1.0, depth / north],
                               rtol=1e-6)  # one metre is one metre on every axis
    circles = [p for p in top.patches if isinstance(p, Circle)]
    assert len(circles) == 1 and circles[0].radius == 10.0
    assert circles[0].center == (30.0, 450.0)
    euler = figures(s, None, metrics)['euler.png']
    assert [ax.get_ylabel() for ax in euler.axes] == ['yaw ψ (deg)', 'pitch θ (deg)',
                                                      'roll φ (deg)']
    assert 'ψ_d commanded (heading held)' in _labels(euler)


@pytest.mark.parametrize(('stopped_by', 'stop', 'said'), [
    ('wall_limit', OutcomeReason.WALL_LIMIT, ('timeout', 'wall_limit')),
    ('interrupted', OutcomeReason.CANCELLED, ('aborted', 'cancelled'))])
def test_a_run_the_runner_stopped_has_its_outcome(stopped_by: str, stop: OutcomeReason,
                                                  said: tuple[str, str], planar_bag: Path,
                                                  tmp_path: Path) -> None:
    """A bag whose custom_data says the runner stopped the run (glider-mission's Ctrl-C or
    --wall-limit): the metrics and every figure's title carry the outcome the run's summary
    has, not the guidance's 'none' and INCOMPLETE."""
    bag = tmp_path / 'mission'
    shutil.copytree(planar_bag, bag)
    info = read_metadata_file(bag)
    info.custom_data.update(stop_custom_data(stopped_by, stop))
    write_metadata_file(bag, info)
    s = load_series(bag)
    m = mission_metrics(s, bounds=(10.0, 40.0))
    assert (m['outcome'], m['outcome_reason']) == said
    head = f'{said[0]} ({said[1]}): {stopped_by}'
    figs = figures(s, (10.0, 40.0), m)
    for name, fig in figs.items():
        assert fig._suptitle.get_text().startswith(f'{head} (it ends at t = '), name
    report = {t.get_text() for ax in figs['report.png'].axes for t in ax.texts}
    assert any(f'outcome: {head}' in text for text in report)


def test_a_waypoint_missions_turn_is_marked_at_its_turn_complete_event() -> None:
    """A waypoint mission's turn_time_s is a corner's duration (247 s of a turn from 1407 s
    to 1654 s): the mark stood at t = 247 s; it is at the first "turn complete" event."""
    s = _helix_series()
    metrics = {'turn_time_s': 247.0, 'turn_complete_time_s': 1654.0,
               'waypoints': [{'name': 'A'}, {'name': 'B'}]}
    assert (1654.0, 'turn') in events(s, metrics)
    assert all(t != 247.0 for t, _ in events(s, metrics))
