"""The verifier checks a motion as OMPL's DiscreteMotionValidator does, each state once (issue 12).

What ``PathVerifier`` accepts must pass ``si.checkMotion``: with the default validator it reproduces it
state by state, so these tests compare the two on random motions of a user's checker, and the states each
one asks the checker about.
"""
from __future__ import annotations

import math
import random

import ompl.base as ob

from ompl_helpers import ROOM, ROOM_BOXES, PyBoxChecker, user_setup


class Recorder:
    """A user's checker that records the states it is asked about."""

    def __init__(self, checker):
        self.checker = checker
        self.seen: list[tuple[float, float, float]] = []

    def __call__(self, s):
        try:
            self.seen.append((s.getX(), s.getY(), s.getYaw()))
        except AttributeError:
            self.seen.append((s[0], s[1], 0.0))
        return self.checker(s)


def _verifier(space="se2", validity=None):
    from mnhs_ompl.ompl_bridge.verify import PathVerifier

    rec = Recorder(PyBoxChecker(ROOM_BOXES, 0.25, ROOM))
    ss, state = user_setup(ROOM, rec, (1, 1), (19, 19), space=space)
    si = ss.getSpaceInformation()
    if validity is not None:
        si.setStateValidityCheckingResolution(validity)
    ss.setup()
    return PathVerifier(si), si, state, rec


def _random_motions(n, seed):
    rng = random.Random(seed)
    for _ in range(n):
        p = (rng.uniform(0.5, 19.5), rng.uniform(0.5, 19.5), rng.uniform(-math.pi, math.pi))
        q = (rng.uniform(0.5, 19.5), rng.uniform(0.5, 19.5), rng.uniform(-math.pi, math.pi))
        yield p, q


def test_a_motion_passes_exactly_when_si_check_motion_passes_it():
    for space, validity in (("se2", None), ("se2", 0.002), ("r2", None)):
        V, si, state, _ = _verifier(space, validity)
        assert V.discrete
        verdicts = []
        for p, q in _random_motions(120, 7):
            ours = V.motion(p, q)
            assert ours == si.checkMotion(state(p), state(q)), (space, p, q)
            verdicts.append(ours)
        assert any(verdicts) and not all(verdicts)  # both kinds were compared


def test_a_valid_motion_is_checked_in_the_states_check_motion_checks_and_each_once():
    V, si, state, rec = _verifier(validity=0.002)
    checked = 0
    for p, q in _random_motions(60, 11):
        rec.seen.clear()
        if not si.checkMotion(state(p), state(q)):
            continue
        omplset = sorted(rec.seen)
        rec.seen.clear()
        # probe the bends first (as the planner does), then check the motion: nothing asked twice
        V.probe(p, q, [0.0, 0.5, 1.0], True)
        V.probe(p, q, [0.0, 0.5, 1.0], False)
        assert V.motion(p, q)
        assert set(rec.seen) <= set(omplset) | {p}  # p: the probe at the bend itself
        assert set(omplset) <= set(rec.seen)
        assert len(rec.seen) == len(set(rec.seen))
        rec.seen.clear()
        assert V.motion(p, q) and not rec.seen  # accepted once, not checked again
        checked += 1
    assert checked >= 5


def test_a_rejected_motion_reports_the_first_invalid_state_along_it():
    V, si, state, rec = _verifier(validity=0.002)
    found = 0
    for p, q in _random_motions(60, 3):
        if not si.satisfiesBounds(state(p)) or not rec.checker(state(p)) or si.checkMotion(state(p), state(q)):
            continue
        pre = V.valid_prefix([p, q])
        n, i = V.scan(p, q)
        assert pre.broken_segment == 0 and 1 <= i <= n
        assert not rec.checker(state(pre.invalid_pose))
        for k in range(1, i):  # every state before it is valid
            assert rec.checker(state(V.state_of(p, q, k, n)))
        assert si.checkMotion(state(p), state(pre.poses[-1])) or len(pre.poses) == 1
        found += 1
    assert found >= 5


def test_another_motion_validator_is_asked_itself():
    from mnhs_ompl.ompl_bridge.verify import PathVerifier

    ss, _ = user_setup(ROOM, lambda s: True, (1, 1), (19, 19))
    si = ss.getSpaceInformation()  # set up alone: SimpleSetup.setup() crashes with a Python validator

    class Refusing(ob.MotionValidator):
        def __init__(self, si):
            super().__init__(si)
            self.asked = 0

        def checkMotion(self, a, b):
            self.asked += 1
            return False

    mv = Refusing(si)
    si.setMotionValidator(mv)
    si.setup()
    V = PathVerifier(si)
    assert not V.discrete
    assert not V.motion((1.0, 1.0, 0.0), (2.0, 2.0, 0.0)) and mv.asked == 1
    assert V.first_broken([(1.0, 1.0, 0.0), (2.0, 2.0, 0.0)]) == 0
