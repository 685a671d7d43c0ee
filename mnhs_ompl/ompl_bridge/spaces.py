"""SE2 spaces, space information and problems built from a ``World`` (issue 4), and the binding pitfalls.

``make_space_information(world, checker)`` gives an ``ob.SE2StateSpace`` bounded by the workspace with
the python-fcl checker and a motion-checking resolution tied to the unit grid; ``make_problem(world)`` a
``og.SimpleSetup`` with the world's start and goal.

Metric: for a disc robot the yaw does not change validity, so the SO2 component's distance weight is 0
and every planner's path length (and the Benchmark's "solution length") is the planar length in metres;
a rectangular robot keeps OMPL's default SE2 weight 0.5.

Pitfalls of the OMPL 2.0.1 nanobind bindings, each reproduced on this install (tests/test_ompl_planner.py):
- ``ProblemDefinition.getStartState(i)`` returns a wrapper that *owns* the C++ state the problem
  definition also owns: when the wrapper is garbage-collected it frees the state, and the next solve (the
  second Benchmark run, or a second ``SimpleSetup.solve``) crashes. Holding it in the planner is not
  enough (the crash moves to the destruction of planner and problem); ``start_states`` pins every such
  wrapper for the life of the process (a few dozen bytes per problem). ``Goal.getState()`` and
  ``PathGeometric.getState(i)`` are safe; a state from ``allocState()`` is owned by its wrapper (never
  call ``freeState`` on it: double free).
- ``Planner.params()`` raises ``TypeError`` (ParamSet is not bound): settings go in the constructor
  and in the planner name.
- ``solve`` must return ``ob.PlannerStatus(...)``: a bare ``PlannerStatus.EXACT_SOLUTION`` raises
  ``RuntimeError: std::bad_cast`` in ``SimpleSetup.solve`` (and the process then crashes at exit).
- Overriding ``getPlannerData`` in a Python planner aborts the process ("Critical nanobind error") as
  soon as OMPL calls it, even with an empty body, so Python planners cannot provide planner data.
"""
from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING, Any

import ompl.base as ob
import ompl.geometric as og

from mnhs_ompl.collision import FclChecker, motion_steps
from mnhs_ompl.ompl_bridge.validity import state_validity_checker

if TYPE_CHECKING:
    from mnhs_ompl.worlds.model import World

_pinned: set[int] = set()


def pin(obj: Any) -> Any:
    """Make a binding wrapper immortal so that it never frees the C++ object it points at (see above).

    Pinned wrappers are reported by nanobind as leaks at interpreter exit: the planners read start states
    with ``planner_start_states`` instead, which needs no pin."""
    if id(obj) not in _pinned:
        ctypes.pythonapi.Py_IncRef(ctypes.py_object(obj))
        _pinned.add(id(obj))
    return obj


def start_states(pdef: ob.ProblemDefinition) -> list[tuple[float, float, float]]:
    """(x, y, yaw) of every start state of an SE2 problem, without letting the bindings free them."""
    out = []
    for i in range(pdef.getStartStateCount()):
        s = pin(pdef.getStartState(i))
        out.append((s.getX(), s.getY(), s.getYaw()))
    return out


def planner_start_states(planner: ob.Planner) -> list[tuple[float, float, float]]:
    """(x, y, yaw) of every *valid* start state of the planner's problem, read safely.

    ``Planner.getPlannerInputStates().nextStart()`` is bound with ``rv_policy::reference_internal``: its
    wrapper does not own the state, so nothing needs pinning (unlike ``pdef.getStartState(i)``) and
    nothing is left for nanobind to report at exit. Like OMPL's own planners it skips (and logs) start
    states that are out of bounds or invalid."""
    pis = planner.getPlannerInputStates()
    pis.update()
    pis.restart()
    get = pose_getter(planner.getSpaceInformation().getStateSpace())
    out = []
    while True:
        s = pis.nextStart()
        if s is None:
            break
        out.append(get(s))
    pis.restart()
    return out


SUPPORTED_SPACES = "ob.SE2StateSpace or ob.RealVectorStateSpace(2)"


def check_planar(space: Any, who: str) -> None:
    """TypeError naming the supported spaces unless ``space`` is SE2 or a 2-D real vector space."""
    if isinstance(space, ob.SE2StateSpace):
        return
    if isinstance(space, ob.RealVectorStateSpace) and space.getDimension() == 2:
        return
    dim = f" of dimension {space.getDimension()}" if hasattr(space, "getDimension") else ""
    raise TypeError(f"{who} plans in {SUPPORTED_SPACES}; got {type(space).__name__}{dim}")


def is_se2(space: Any) -> bool:
    return isinstance(space, ob.SE2StateSpace)


def planar_bounds(space: Any) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of an SE2 or 2-D real vector space."""
    b = space.getBounds()
    return (float(b.low[0]), float(b.low[1]), float(b.high[0]), float(b.high[1]))


def pose_getter(space: Any):
    """``get(state) -> (x, y, yaw)`` for the space's states (yaw 0 in R^2)."""
    if is_se2(space):
        return lambda s: (float(s.getX()), float(s.getY()), float(s.getYaw()))
    return lambda s: (float(s[0]), float(s[1]), 0.0)


def wrap_yaw(yaw: float) -> float:
    """``yaw`` in [-pi, pi), the range OMPL's SO2 ``satisfiesBounds`` accepts (``math.remainder`` gives
    +pi for a heading of exactly pi, e.g. ``atan2(0, -1)``, which OMPL then reports out of bounds)."""
    r = math.remainder(float(yaw), 2.0 * math.pi)
    return -math.pi if r >= math.pi else r


def state_setter(space: Any):
    """``put(state, x, y, yaw)`` for the space's states (yaw ignored in R^2)."""
    if is_se2(space):
        def put_se2(s: Any, x: float, y: float, yaw: float = 0.0) -> None:
            s.setXY(float(x), float(y))
            s.setYaw(wrap_yaw(yaw))
        return put_se2

    def put_r2(s: Any, x: float, y: float, yaw: float = 0.0) -> None:
        s[0] = float(x)
        s[1] = float(y)
    return put_r2


def new_state(space: Any, x: float, y: float, yaw: float = 0.0) -> Any:
    """A new state of an SE2 or R^2 space, owned by its Python wrapper (OMPL copies it where it stores it)."""
    s = space.allocState()
    state_setter(space)(s, x, y, yaw)
    return s


def validity_step(si: ob.SpaceInformation) -> float:
    """Planar distance between two states ``si.checkMotion`` checks (OMPL's longest valid segment).

    For SE2 OMPL applies the fraction to the R2 component's own extent (see ``set_motion_resolution``)."""
    space = si.getStateSpace()
    frac = float(si.getStateValidityCheckingResolution())
    if is_se2(space):
        return frac * float(space.getSubspace(0).getMaximumExtent())
    return frac * float(space.getMaximumExtent())


def se2_state(space: ob.StateSpace, x: float, y: float, yaw: float = 0.0) -> Any:
    """A new SE2 state owned by its Python wrapper (OMPL copies it wherever it is stored)."""
    s = space.allocState()
    s.setXY(float(x), float(y))
    s.setYaw(wrap_yaw(yaw))
    return s


def make_space(world: World) -> ob.SE2StateSpace:
    """SE2 space bounded by the workspace; yaw weight 0 for a disc robot (yaw does not affect validity)."""
    space = ob.SE2StateSpace()
    x0, y0, x1, y1 = world.bounds
    b = ob.RealVectorBounds(2)
    b.setLow(0, x0)
    b.setLow(1, y0)
    b.setHigh(0, x1)
    b.setHigh(1, y1)
    space.setBounds(b)
    if not world.robot.is_rectangle:
        space.setSubspaceWeight(1, 0.0)
    return space


def set_motion_resolution(si: ob.SpaceInformation, resolution: float, footprint_radius: float = 0.0,
                          yaw_matters: bool = False) -> float:
    """Tie OMPL's discrete motion checking to the unit grid; returns the fraction set on ``si``.

    ``si.setStateValidityCheckingResolution(f)`` makes OMPL check a motion every ``f * extent`` where,
    for a compound space such as SE2, each component uses its *own* extent and the component needing
    most checks decides (measured on this install: a 1 m move in a 50 m x 50 m SE2 space at fraction f
    is checked at ceil(1 / (f * 70.71)) states, 70.71 being the R2 diagonal, not the SE2 extent). So
    f = translation step / R2 extent, with the steps of ``collision.motion_steps`` (resolution / 2 for a
    disc); the SO2 component then gets its own fraction = rotation step / pi.
    """
    space = si.getStateSpace()
    step_t, step_r = motion_steps(resolution, footprint_radius, yaw_matters)
    if isinstance(space, ob.SE2StateSpace):
        r2 = space.getSubspace(0)
        fraction = step_t / r2.getMaximumExtent()
        si.setStateValidityCheckingResolution(fraction)
        space.getSubspace(1).setLongestValidSegmentFraction(min(step_r / math.pi, 1.0))
    else:
        fraction = step_t / space.getMaximumExtent()
        si.setStateValidityCheckingResolution(fraction)
    return fraction


def make_space_information(world: World, checker: FclChecker | None = None) -> ob.SpaceInformation:
    """SpaceInformation over the world's SE2 space with the fcl checker and grid-tied motion checking."""
    checker = checker if checker is not None else FclChecker(world)
    si = ob.SpaceInformation(make_space(world))
    si.setStateValidityChecker(state_validity_checker(checker))
    set_motion_resolution(si, world.resolution, checker.footprint_radius, checker.yaw_matters)
    si.setup()
    return si


def make_problem(world: World, checker: FclChecker | None = None) -> og.SimpleSetup:
    """SimpleSetup over ``make_space_information(world, checker)`` with the world's start and goal."""
    si = make_space_information(world, checker)
    ss = og.SimpleSetup(si)
    space = si.getStateSpace()
    s, g = world.start, world.goal
    ss.setStartAndGoalStates(se2_state(space, s.x, s.y, s.yaw), se2_state(space, g.x, g.y, g.yaw))
    return ss
