"""numba kernels of the cell map (paper 3.1, 3.3): split cells, enumerate neighbours, portals.

Kernels take arrays and scalars only; ``mnhs_ompl.cells.cellmap`` validates and owns the arrays.
Cell records live in flat arrays indexed by cell id: ``x0, y0, w, h`` (int32, unit-cell units),
``gray`` (float64, eq. 3), ``alive`` (uint8: 1 for a leaf), ``first_child``/``n_child``. ``owner[iy, ix]``
is the id of the leaf that covers unit cell (ix, iy).
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Corner-adjacent leaves touch at a single grid point. A move between them is allowed only when both
# other unit cells at that point are free: the Moving AI no-corner-cutting rule, which at unit resolution
# keeps a path from squeezing between two blocked cells that touch at a corner.


@njit(cache=True)
def block_gray(sat, x0, y0, w, h):
    b = sat[y0 + h, x0 + w] - sat[y0, x0 + w] - sat[y0 + h, x0] + sat[y0, x0]
    return 1.0 - b / (w * h)


@njit(cache=True)
def split_cells(ids, x0, y0, w, h, gray, alive, first_child, n_child, parent, owner, sat, n):
    """Split every leaf in ``ids`` that is larger than one unit cell into (up to) 4 children.

    Sizes that do not halve evenly split as floor/ceil; a 1 x k cell splits into 2. Returns the new
    number of cells. Arrays must have capacity for 4 new cells per id.
    """
    for t in range(ids.shape[0]):
        c = ids[t]
        if alive[c] == 0:
            continue
        cw = w[c]
        ch = h[c]
        if cw == 1 and ch == 1:
            continue
        wl = cw // 2
        hb = ch // 2
        first_child[c] = n
        k = 0
        for j in range(2):
            if j == 0:
                yy = y0[c]
                hh = hb if ch > 1 else ch
            else:
                if ch == 1:
                    continue
                yy = y0[c] + hb
                hh = ch - hb
            for i in range(2):
                if i == 0:
                    xx = x0[c]
                    ww = wl if cw > 1 else cw
                else:
                    if cw == 1:
                        continue
                    xx = x0[c] + wl
                    ww = cw - wl
                x0[n] = xx
                y0[n] = yy
                w[n] = ww
                h[n] = hh
                gray[n] = block_gray(sat, xx, yy, ww, hh)
                alive[n] = 1
                first_child[n] = -1
                n_child[n] = 0
                parent[n] = c
                for yi in range(yy, yy + hh):
                    for xi in range(xx, xx + ww):
                        owner[yi, xi] = n
                n += 1
                k += 1
        n_child[c] = k
        alive[c] = 0
    return n


@njit(cache=True)
def _corner_ok(blocked, ax, ay, bx, by):
    """Unit cells (ax, by) and (bx, ay) are the two other cells at the shared corner of (ax, ay), (bx, by)."""
    return (not blocked[by, ax]) and (not blocked[ay, bx])


@njit(cache=True)
def neighbors(c, x0, y0, w, h, owner, blocked, mark, stamp, out):
    """Write the leaves adjacent to leaf ``c`` (sharing an edge or a corner) into ``out``; return count.

    Walks the ring of unit cells around ``c`` in a fixed order (bottom row left to right, right column
    upwards, top row right to left, left column downwards), so a unit leaf lists its 8 neighbours as
    SW, S, SE, E, NE, N, NW, W. ``mark`` with ``stamp`` de-duplicates leaves seen several times.
    Corner-only neighbours obey the no-corner-cutting rule.
    """
    ny = owner.shape[0]
    nx = owner.shape[1]
    cx0 = x0[c]
    cy0 = y0[c]
    cx1 = cx0 + w[c]
    cy1 = cy0 + h[c]
    cnt = 0
    m = 2 * (w[c] + h[c]) + 4
    for s in range(m):
        # position s along the ring
        if s <= w[c] + 1:
            xi = cx0 - 1 + s
            yi = cy0 - 1
        elif s <= w[c] + 1 + h[c]:
            xi = cx1
            yi = cy0 + (s - (w[c] + 2))
        elif s <= 2 * w[c] + h[c] + 3:
            xi = cx1 - (s - (w[c] + h[c] + 2))
            yi = cy1
        else:
            xi = cx0 - 1
            yi = cy1 - 1 - (s - (2 * w[c] + h[c] + 4))
        if xi < 0 or yi < 0 or xi >= nx or yi >= ny:
            continue
        o = owner[yi, xi]
        if mark[o] == stamp:
            continue
        # corner-only adjacency: the ring corners
        cornerx = xi == cx0 - 1 or xi == cx1
        cornery = yi == cy0 - 1 or yi == cy1
        if cornerx and cornery:
            ox0 = x0[o]
            oy0 = y0[o]
            ox1 = ox0 + w[o]
            oy1 = oy0 + h[o]
            shares_edge = (min(cx1, ox1) - max(cx0, ox0) > 0) or (min(cy1, oy1) - max(cy0, oy0) > 0)
            if not shares_edge:
                # inner unit cell of c at this corner
                ix = cx0 if xi < cx0 else cx1 - 1
                iy = cy0 if yi < cy0 else cy1 - 1
                if not _corner_ok(blocked, ix, iy, xi, yi):
                    continue  # do not mark: it may still be reached through an edge later in the ring
        mark[o] = stamp
        out[cnt] = o
        cnt += 1
    return cnt


@njit(cache=True)
def portal(a, b, x0, y0, w, h, out):
    """Shared boundary of leaves a and b as a segment (x0, y0, x1, y1) in grid units; a point at a corner."""
    ax0 = x0[a]
    ay0 = y0[a]
    ax1 = ax0 + w[a]
    ay1 = ay0 + h[a]
    bx0 = x0[b]
    by0 = y0[b]
    bx1 = bx0 + w[b]
    by1 = by0 + h[b]
    lx = max(ax0, bx0)
    hx = min(ax1, bx1)
    ly = max(ay0, by0)
    hy = min(ay1, by1)
    # touching rectangles: one of the overlaps is zero-length
    out[0] = lx
    out[1] = ly
    out[2] = hx
    out[3] = hy
