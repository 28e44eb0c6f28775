"""When guidance publishes its ``guidance_status``: at a change, else once per status period.

In 2D guidance steps every control period; a status for each step would be a message per
period that only its distance to the target tells from the one before.  Its readers (the
mission runner's track, the bag analysis, the simulator) hold the latest status until the
next one (zero-order hold), so a status published at every step where what they read
changes, and otherwise once per ``period`` of sim time, gives them the same mission state,
target, outcome and events at every sample.  Pure logic: no rclpy, no message type.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

#: s of sim time between two statuses that report no change (guidance_status)
STATUS_PERIOD = 1.0


class StatusRate:
    """Whether the status of a guidance step is due.

    Parameters
    ----------
    period_ns
        Sim time (ns) after which a status is due even if nothing changed; 0: every step.
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self._last_ns: int | None = None  # stamp of the last status published
        self._last_key: Hashable = None

    def due(self, t_ns: int, key: Hashable, events: Sequence[str] = (),
            force: bool = False) -> bool:
        """Whether the status stamped ``t_ns`` (ns) is due, counted as published if it is:
        ``force`` (a status out of step: a new target, a refused goal, a cancel), its
        ``key`` (what the readers hold: mission state, mode, outcome, target, message)
        differs from the last one's, it reports ``events``, or ``period_ns`` has passed
        since the last one (or its stamp is older: a re-planned mission)."""
        last = self._last_ns
        if (not force and last is not None and key == self._last_key and not events
                and 0 <= t_ns - last < self.period_ns):
            return False
        self._last_ns, self._last_key = t_ns, key
        return True
