"""When guidance publishes its status (glider_ros.ros.status_rate): at every change of what its
readers hold, at every step with events, else once per status period of sim time."""

from __future__ import annotations

from glider_ros.ros.status_rate import STATUS_PERIOD, StatusRate

MS = 1_000_000  # ns
PERIOD = 100 * MS  # the 2D guidance period (every control period)


def _due(rate: StatusRate, steps: list[tuple[int, tuple, list[str]]]) -> list[int]:
    return [t for t, key, events in steps if rate.due(t, key, events)]


def test_no_change_once_per_period() -> None:
    rate = StatusRate(round(STATUS_PERIOD * 1e9))
    transit = (1, 2, 0, 0, (60.0, 500.0, -100.0), 'mission started')
    steps = [(k * PERIOD, transit, []) for k in range(35)]
    assert _due(rate, steps) == [0, 1000 * MS, 2000 * MS, 3000 * MS]


def test_change_and_events_are_published_at_their_step() -> None:
    rate = StatusRate(1000 * MS)
    a = (1, 2, 0, 0, (60.0, 500.0, -100.0), 'mission started')
    b = (1, 1, 0, 0, (60.0, 500.0, -100.0), 't = 0.3 s: mode up (was down)')  # the mode
    c = (2, 5, 1, 0, (60.0, 500.0, -100.0), 't = 0.5 s: target reached')  # state, outcome
    d = (2, 5, 1, 0, (70.0, 500.0, -100.0), 't = 0.5 s: target reached')  # the target
    steps = [(0, a, []), (1 * PERIOD, a, []), (2 * PERIOD, a, ['boundary']),
             (3 * PERIOD, b, ['mode']), (4 * PERIOD, b, []), (5 * PERIOD, c, []),
             (6 * PERIOD, c, []), (7 * PERIOD, d, []), (8 * PERIOD, d, [])]
    assert _due(rate, steps) == [0, 2 * PERIOD, 3 * PERIOD, 5 * PERIOD, 7 * PERIOD]
    # the period counts from the last status published (7), not from the first
    assert not rate.due(16 * PERIOD, d, [])
    assert rate.due(17 * PERIOD, d, [])


def test_forced_and_replanned() -> None:
    rate = StatusRate(1000 * MS)
    a = (1, 2, 0, 0, (60.0, 500.0, -100.0), 'mission started')
    assert rate.due(0, a, [])
    assert rate.due(1 * PERIOD, a, [], force=True)  # out of step (a cancel, a refused goal)
    assert not rate.due(2 * PERIOD, a, [])
    # a stamp older than the last one (a new target set from an older sample): due
    assert rate.due(0, a, [])


def test_zero_period_publishes_every_step() -> None:
    rate = StatusRate(0)
    a = (1, 2, 0, 0, None, 'mission started')
    assert _due(rate, [(k * PERIOD, a, []) for k in range(5)]) == [k * PERIOD for k in range(5)]
