"""Test-only helpers for the OMPL adapter tests: tiny search functions that honour the search contract.

They exercise ``GridPlanner`` (statuses, lifetimes, Benchmark), not the search core; the real searches
live in ``mnhs_ompl.search`` / ``mnhs_ompl.hierarchy``.
"""
from __future__ import annotations

import collections
import time
from dataclasses import dataclass

import numpy as np

from mnhs_ompl.cspace import check_endpoints
from mnhs_ompl.errors import NoPathError
from mnhs_ompl.ompl_bridge.grid_planners import SearchStopped


@dataclass
class Result:
    path_uv: np.ndarray
    certain: bool = True


def bfs_search(grid, start_uv, goal_uv, stop):
    """8-connected breadth-first search over free unit cells (no corner cutting); exact endpoints."""
    blocked = grid.blocked
    ny, nx = blocked.shape
    s, g = check_endpoints(blocked, start_uv, goal_uv)
    prev = {s: None}
    queue = collections.deque([s])
    while queue:
        if stop():
            raise SearchStopped("stopped before a path was found")
        c = queue.popleft()
        if c == g:
            break
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                n = (c[0] + dx, c[1] + dy)
                if n in prev or not (0 <= n[0] < nx and 0 <= n[1] < ny) or blocked[n[1], n[0]]:
                    continue
                if dx and dy and (blocked[c[1], n[0]] or blocked[n[1], c[0]]):
                    continue
                prev[n] = c
                queue.append(n)
    else:
        raise NoPathError("no path on the grid")
    cells = []
    c = g
    while c is not None:
        cells.append((c[0] + 0.5, c[1] + 0.5))
        c = prev[c]
    cells.reverse()
    cells[0] = tuple(start_uv)
    cells.append(tuple(goal_uv))
    return Result(np.asarray(cells, dtype=float), True)


def spin_until_stopped(grid, start_uv, goal_uv, stop):
    """Never finds anything: waits for the termination condition (TIMEOUT)."""
    while not stop():
        time.sleep(0.001)
    raise SearchStopped("stopped")


def straight_line(certain: bool):
    """A 'search' that returns the straight segment start -> goal, claiming ``certain``."""

    def search(grid, start_uv, goal_uv, stop):
        return Result(np.array([start_uv, goal_uv], dtype=float), certain)

    return search


def broken_search(grid, start_uv, goal_uv, stop):
    raise ValueError("a bug in the search")


@dataclass
class CellsResult:
    cells: np.ndarray
    length: float


def bfs_cells(blocked, start, goal, stop=None):
    """The signature of the core's ``grid_astar(blocked, start_cell, goal_cell, stop=...)``: cells in, cells
    out (the stand-in is quick: it does not ask ``stop``)."""

    class _Grid:
        pass

    g = _Grid()
    g.blocked = blocked
    res = bfs_search(g, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5), lambda: False)
    cells = np.floor(res.path_uv[:-1]).astype(int)
    return CellsResult(cells, float(len(cells)))


# -- problems as an OMPL user writes them (issue 12): their own space, checker and start/goal ------------

class PyBoxChecker:
    """A plain-Python state validity checker a user might write: a disc robot among axis-aligned boxes.

    ``boxes`` are (x0, y0, x1, y1); a state is valid when the disc of ``radius`` around it touches no
    box and lies within ``bounds``. ``delay`` adds that many seconds of busy work per call (a slow
    checker). ``calls`` counts the calls."""

    def __init__(self, boxes, radius, bounds, delay=0.0):
        self.boxes = [tuple(map(float, b)) for b in boxes]
        self.r = float(radius)
        self.bounds = bounds
        self.delay = float(delay)
        self.calls = 0

    def free(self, x, y):
        x0, y0, x1, y1 = self.bounds
        r = self.r
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return False
        for bx0, by0, bx1, by1 in self.boxes:
            dx = max(bx0 - x, 0.0, x - bx1)
            dy = max(by0 - y, 0.0, y - by1)
            if dx * dx + dy * dy <= r * r:
                return False
        return True

    def __call__(self, state):
        self.calls += 1
        if self.delay:
            t = time.perf_counter() + self.delay
            while time.perf_counter() < t:
                pass
        try:
            x, y = state.getX(), state.getY()
        except AttributeError:
            x, y = state[0], state[1]
        return self.free(x, y)


class FclBoxChecker(PyBoxChecker):
    """The same boxes checked with python-fcl, built here as a user would (not the project's checker)."""

    def __init__(self, boxes, radius, bounds, delay=0.0):
        import fcl

        super().__init__(boxes, radius, bounds, delay)
        self._fcl = fcl
        self.manager = fcl.DynamicAABBTreeCollisionManager()
        objs = [fcl.CollisionObject(fcl.Box(b[2] - b[0], b[3] - b[1], 1.0),
                                    fcl.Transform(np.array([0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3]), 0.5])))
                for b in self.boxes]
        self.manager.registerObjects(objs)
        self.manager.setup()
        self.robot = fcl.CollisionObject(fcl.Cylinder(self.r, 1.0), fcl.Transform(np.array([0.0, 0.0, 0.5])))
        self._objs = objs

    def free(self, x, y):
        x0, y0, x1, y1 = self.bounds
        r = self.r
        if not (x0 + r <= x <= x1 - r and y0 + r <= y <= y1 - r):
            return False
        self.robot.setTranslation(np.array([x, y, 0.5]))
        data = self._fcl.CollisionData(self._fcl.CollisionRequest())
        self.manager.collide(self.robot, data, self._fcl.defaultCollisionCallback)
        return not data.result.is_collision


def user_setup(bounds, checker, start, goal, *, space="se2", threshold=None):
    """``og.SimpleSetup`` the way OMPL's demos build one: bounded space, the user's checker, start/goal."""
    import ompl.base as ob
    import ompl.geometric as og

    x0, y0, x1, y1 = bounds
    sp = ob.SE2StateSpace() if space == "se2" else ob.RealVectorStateSpace(2)
    b = ob.RealVectorBounds(2)
    b.setLow(0, x0)
    b.setLow(1, y0)
    b.setHigh(0, x1)
    b.setHigh(1, y1)
    sp.setBounds(b)
    ss = og.SimpleSetup(sp)
    ss.setStateValidityChecker(checker)

    def state(p):
        s = sp.allocState()
        if space == "se2":
            s.setXY(float(p[0]), float(p[1]))
            s.setYaw(float(p[2]) if len(p) > 2 else 0.0)
        else:
            s[0], s[1] = float(p[0]), float(p[1])
        return s

    if threshold is None:
        ss.setStartAndGoalStates(state(start), state(goal))
    else:
        ss.setStartAndGoalStates(state(start), state(goal), float(threshold))
    return ss, state


def path_is_valid(ss):
    """Every state and every motion of the solution path passes the user's checker via OMPL."""
    si = ss.getSpaceInformation()
    path = ss.getSolutionPath()
    states = [path.getState(i) for i in range(path.getStateCount())]
    return all(si.isValid(s) for s in states) and all(si.checkMotion(a, b) for a, b in zip(states, states[1:]))


def path_xy(ss):
    path = ss.getSolutionPath()
    out = []
    for i in range(path.getStateCount()):
        s = path.getState(i)
        try:
            out.append((s.getX(), s.getY()))
        except AttributeError:
            out.append((s[0], s[1]))
    return out


#: a 20 x 20 m room with two long walls (the issue's "new user" problem)
ROOM = (0.0, 0.0, 20.0, 20.0)
ROOM_BOXES = [(5.0, 0.0, 6.0, 15.0), (12.0, 5.0, 13.0, 20.0)]
#: a 40 x 5 m slalom of boxes
SLALOM = (0.0, 0.0, 40.0, 5.0)
SLALOM_BOXES = [(6.0 + 6.0 * k, 0.0 if k % 2 == 0 else 1.6, 7.0 + 6.0 * k, 3.4 if k % 2 == 0 else 5.0)
                for k in range(5)]
#: a 20 x 20 m room split by a 4 cm fence with one gap
FENCE = (0.0, 0.0, 20.0, 20.0)
FENCE_BOXES = [(9.98, 0.0, 10.02, 16.0)]
#: a wall with a 0.64 m door at y in [9.68, 10.32] (a disc of radius 0.25 passes with 7 cm to spare)
DOOR = (0.0, 0.0, 20.0, 20.0)
DOOR_BOXES = [(9.8, 0.0, 10.2, 9.68), (9.8, 10.32, 10.2, 20.0)]
#: a serpentine of five walls, alternately open at the top and at the bottom
SERPENT = (0.0, 0.0, 30.0, 30.0)
SERPENT_BOXES = [(5.0 * k - 0.3, 0.0 if k % 2 else 3.0, 5.0 * k + 0.3, 27.0 if k % 2 else 30.0)
                 for k in range(1, 6)]
