"""What a mission ended with: one outcome and its reason, shared by the guidance, the headless
loop, the guidance node's status, the mission runner, the bag analysis and the exit status.

The numbers are those of the ``OUTCOME_*`` and ``REASON_*`` constants of
``glider_msgs/GuidanceStatus`` (a test compares them). The guidance decides ``REACHED``,
``MISSED`` and ``UNREACHABLE`` (and ``FINISHED`` for a glide schedule); the loop that flies
the mission decides ``ABORTED`` and ``TIMEOUT``.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["OK_OUTCOMES", "Outcome", "OutcomeReason", "exit_status", "final_outcome"]


class Outcome(IntEnum):
    """How the mission ended (GuidanceStatus ``OUTCOME_*``)."""

    NONE = 0  # not decided yet (no mission, or the mission is in flight)
    REACHED = 1  # came within the reach radius (2D) / entered the proximity cylinder (3D)
    MISSED = 2  # passed the target farther than the reach radius (miss distance given)
    UNREACHABLE = 3  # known not to be reachable (reason given); the glider surfaces
    ABORTED = 4  # guidance lost, cancelled, simulator halted or a node died (reason given)
    TIMEOUT = 5  # the time limit passed before the mission ended
    FINISHED = 6  # a glide schedule (no target) ran to its end


class OutcomeReason(IntEnum):
    """Why (GuidanceStatus ``REASON_*``); NONE for reached, missed and finished."""

    NONE = 0
    BEHIND = 1  # unreachable: behind a planar glider, which cannot turn back
    TOO_STEEP = 2  # unreachable: the line of sight is steeper than the glide allows
    AGAINST_CURRENT = 3  # unreachable: the current is faster than the glider (hook: currents)
    GUIDANCE_LOST = 4  # aborted: the controller lost the guidance and flew to the surface
    CANCELLED = 5  # aborted: the run was stopped (Ctrl-C, a new request)
    HALTED = 6  # aborted: the simulation halted (state diverged, above the surface)
    NODE_DIED = 7  # aborted: a node of the graph exited
    TIME_LIMIT = 8  # timeout: the scenario's simulated time limit
    WALL_LIMIT = 9  # timeout: the runner's wall-time limit
    LOW_BATTERY = 10  # aborted: the battery fell below energy.end_below; the glider surfaced
    NAVIGATION_LOST = 11  # aborted: no navigation estimate for too long; glided to the surface
    BATTERY_EMPTY = 12  # aborted: the battery ran out; the actuators stopped where it was


#: outcomes after which a mission tool exits with status 0
OK_OUTCOMES = frozenset({Outcome.REACHED, Outcome.MISSED, Outcome.FINISHED})

_EXIT = {Outcome.UNREACHABLE: 3, Outcome.ABORTED: 4, Outcome.TIMEOUT: 5}


def exit_status(outcome: Outcome) -> int:
    """Exit status of a mission tool (glider-headless, glider-mission) for ``outcome``:
    0 reached, missed or finished; 3 unreachable; 4 aborted; 5 timeout; 1 undecided
    (2 stays the status of bad input)."""
    if outcome in OK_OUTCOMES:
        return 0
    return _EXIT.get(outcome, 1)


#: why a run stopped before the guidance ended the mission -> the outcome that makes
_STOPPED = {
    OutcomeReason.TIME_LIMIT: Outcome.TIMEOUT,
    OutcomeReason.WALL_LIMIT: Outcome.TIMEOUT,
    OutcomeReason.HALTED: Outcome.ABORTED,
    OutcomeReason.GUIDANCE_LOST: Outcome.ABORTED,
    OutcomeReason.CANCELLED: Outcome.ABORTED,
    OutcomeReason.NODE_DIED: Outcome.ABORTED,
    OutcomeReason.BATTERY_EMPTY: Outcome.ABORTED,
}


def final_outcome(complete: bool, guidance: Outcome, reason: OutcomeReason,
                  stop: OutcomeReason | None) -> tuple[Outcome, OutcomeReason]:
    """The mission's outcome: the guidance's (``guidance``, ``reason``) once it ended the
    mission (``complete``), else what stopped the run (``stop``: a time limit is a TIMEOUT,
    a halt, a lost guidance, a cancel, a node death or an empty battery ABORTED), else (a
    record that just ends) the guidance's so far."""
    if complete:
        return guidance, reason
    if stop is not None:
        if stop not in _STOPPED:
            raise ValueError(f"not a reason to stop a run: {stop!r}")
        return _STOPPED[stop], stop
    return guidance, reason
