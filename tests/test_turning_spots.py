"""Where an omnidirectional base turns on its way to a placement pose (himos_skills.planning.turning_spots).

A synthetic corridor: the base stands free facing along it or across it anywhere, but turns
between the two only in a band 2 cm wide; the spots found lie in that band, nearest the
straight way first, and the checks are remembered and bounded.
"""

from __future__ import annotations

import math

import pytest

from himos_skills.planning import turning_spots as turning
from himos_skills.planning.turning_spots import TurningSpots
from himos_skills.sim.robot import BasePose

BAND = 2.92  # m: the corridor's line where the base can turn


class Corridor:
    """Free facing along (yaw 0) or across (pi/2) the corridor; at other headings only within 1 cm of BAND."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, pose: BasePose) -> bool:
        self.calls += 1
        aligned = abs(math.sin(2.0 * pose.yaw)) < 1e-6
        return aligned or abs(pose.y - BAND) <= 0.011


def test_the_turn_is_taken_at_the_nearest_spot_where_every_heading_between_is_free() -> None:
    corridor = Corridor()
    start, goal = BasePose(10.07, 2.86, 0.0), BasePose(9.96, 2.89, math.pi / 2)
    via = TurningSpots(corridor).via(start, goal)
    assert via is not None
    before, after = via
    assert before.xy.tolist() == after.xy.tolist() and abs(before.y - BAND) <= 0.011
    assert before.yaw == start.yaw and after.yaw == pytest.approx(goal.yaw)
    assert 9.9 <= before.x <= 10.1  # between start and goal, not anywhere along the band


def test_a_turn_goes_the_short_way_round() -> None:
    via = TurningSpots(Corridor()).via(BasePose(0.0, 2.9, 3.0), BasePose(0.1, 2.9, -3.0))
    assert via is not None and via[1].yaw - via[0].yaw == pytest.approx(math.tau - 6.0)


def test_checks_are_remembered_and_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    corridor = Corridor()
    spots = TurningSpots(corridor)
    start, goal = BasePose(10.07, 2.86, 0.0), BasePose(9.96, 2.89, math.pi / 2)
    first = spots.via(start, goal)
    calls = corridor.calls
    assert spots.via(start, goal) == first and corridor.calls == calls  # the same spots and headings: no new checks

    monkeypatch.setattr(turning, "TURN_CHECK_BUDGET", 50)
    blocked = Corridor()
    nowhere = TurningSpots(lambda pose: blocked(pose) and False)
    assert nowhere.via(start, goal) is None and blocked.calls == 50
