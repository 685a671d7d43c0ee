"""The OMPL side of collision checking: an ``FclChecker`` (``mnhs_ompl.collision``) as an OMPL state
validity checker over SE2 states (issue 4, "The validity checker")."""
from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mnhs_ompl.collision import FclChecker


def state_validity_checker(checker: FclChecker) -> Callable[[Any], bool]:
    """``si.setStateValidityChecker(state_validity_checker(checker))``: SE2 state -> ``checker.is_valid``."""
    is_valid = checker.is_valid

    def valid(state: Any) -> bool:
        return is_valid(state.getX(), state.getY(), state.getYaw())

    return valid
