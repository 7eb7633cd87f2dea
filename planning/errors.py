"""Why a planning request failed, as a value (never parsed from a message)."""

from __future__ import annotations

from enum import Enum


class FailureKind(str, Enum):
    """The kinds of planning failure a navigator counts (``.value`` is the JSON key)."""

    BAD_POSE = "bad_pose"  #: start or goal is not three finite numbers
    OFF_MAP = "off_map"  #: start or goal lies outside the costmap
    IN_COLLISION = "in_collision"  #: the footprint at start or goal touches a lethal cell
    #: the search ended without reaching the goal: the search space exhausted, or the iteration
    #: limit reached (Nav2's max_iterations, "before failing (in case unreachable)"); the result's
    #: reason says which
    NOT_FOUND = "not_found"
    TIMED_OUT = "timed_out"  #: the search ran out of time (``max_planning_time_s``)

    @classmethod
    def from_status(cls, status: str) -> "FailureKind":
        """The kind of a :class:`~planning.lattice.PlanResult` status other than ``"found"``."""
        return cls(status)


class PlanningError(ValueError):
    """The request cannot be planned at all (start or goal lethal or off the map); ``kind`` says which."""

    def __init__(self, message: str, kind: FailureKind = FailureKind.BAD_POSE) -> None:
        super().__init__(message)
        self.kind = FailureKind(kind)
