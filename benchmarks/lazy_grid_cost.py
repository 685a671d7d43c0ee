"""Cost of a LazyValidityGrid read from a plain Python OMPL validity checker (issue 4, cell map source b).

The unit square with an invalid disc of radius 0.2 at its centre; for n x n unit cells it prints the cost
of the sampled grayness of the initial 50 x 50-cell chunks and of evaluating every cell (what the current
core triggers on its first read of ``blocked`` / ``sat``).

    python benchmarks/lazy_grid_cost.py
"""
from __future__ import annotations

import os
import time

import ompl.base as ob

from mnhs_ompl.ompl_bridge import LazyValidityGrid


def main() -> None:
    space = ob.SE2StateSpace()
    b = ob.RealVectorBounds(2)
    b.setLow(0.0)
    b.setHigh(1.0)
    space.setBounds(b)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: (s.getX() - 0.5) ** 2 + (s.getY() - 0.5) ** 2 > 0.04)
    si.setup()
    for n in (128, 256, 512, 1000):
        g = LazyValidityGrid.from_space_information(si, max_cells=n)
        m = -(-n // 50)
        blocks = [(i * 50, j * 50, min(50, n - i * 50), min(50, n - j * 50))
                  for i in range(m) for j in range(m)]
        t = time.perf_counter()
        g.grayness(*(list(c) for c in zip(*blocks)))
        t_sampled, c_sampled = time.perf_counter() - t, g.checks
        t = time.perf_counter()
        g.blocked  # noqa: B018 -- evaluates every remaining cell
        t_full = time.perf_counter() - t
        print(f"{n} x {n}: sampled grayness of {len(blocks)} chunks {1e3 * t_sampled:.0f} ms "
              f"({c_sampled} checks); every cell {t_full:.2f} s ({g.checks} checks, "
              f"{1e6 * t_full / g.checks:.2f} us per cell)")


if __name__ == "__main__":
    main()
    os._exit(0)  # skip the bindings' "nanobind: leaked" report at interpreter exit
