"""numba kernels of the cell map (paper 3.1, 3.3): split cells, enumerate neighbours, portals.

Kernels take arrays and scalars only; ``mnhs_ompl.cells.cellmap`` validates and owns the arrays.
Cell records live in flat arrays indexed by cell id: ``x0, y0, w, h`` (int32, unit-cell units),
``gray`` (float64, eq. 3), ``alive`` (uint8: 1 for a leaf), ``first_child``/``n_child``. There is no
per-unit-cell raster: the leaf covering a unit cell is found from its chunk down the quadtree
(``locate``), so building and refining a map costs O(cells touched), not O(map area).
"""
from __future__ import annotations

import numpy as np
from numba import njit

# Corner-adjacent leaves touch at a single grid point. A move between them is allowed only when both
# other unit cells at that point are free: the Moving AI no-corner-cutting rule, which at unit resolution
# keeps a path from squeezing between two blocked cells that touch at a corner.


@njit(cache=True, inline="always")
def block_gray(sat, x0, y0, w, h):
    b = sat[y0 + h, x0 + w] - sat[y0, x0 + w] - sat[y0 + h, x0] + sat[y0, x0]
    return 1.0 - b / (w * h)


@njit(cache=True, inline="always")
def locate(ix, iy, x0, y0, w, h, alive, first_child, cx, cy, mx):
    """Leaf covering unit cell (ix, iy): its chunk, then down the quadtree (O(depth), no raster).

    Children are created rows-outer, columns-inner with floor halves (``split_cells``), so the child
    holding a cell is ``first_child + row * ncol + col``.
    """
    c = (iy // cy) * mx + (ix // cx)
    while alive[c] == 0:
        cw = w[c]
        ch = h[c]
        col = 1 if (cw > 1 and ix >= x0[c] + cw // 2) else 0
        row = 1 if (ch > 1 and iy >= y0[c] + ch // 2) else 0
        ncol = 2 if cw > 1 else 1
        c = first_child[c] + row * ncol + col
    return c


@njit(cache=True)
def _half(lo, size, k):
    """Piece ``k`` (0 lower, 1 upper) of the extent [lo, lo + size) split floor/ceil: (start, length);
    an extent of 1 has no upper piece (length 0)."""
    low = size // 2 if size > 1 else size
    if k == 0:
        return lo, low
    if size == 1:
        return lo, low - low
    return lo + low, size - low


@njit(cache=True)
def split_cells(ids, x0, y0, w, h, gray, alive, first_child, n_child, parent, sat, n):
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
        first_child[c] = n
        k = 0
        for j in range(2):
            yy, hh = _half(y0[c], ch, j)
            if hh == 0:
                continue
            for i in range(2):
                xx, ww = _half(x0[c], cw, i)
                if ww == 0:
                    continue
                x0[n] = xx
                y0[n] = yy
                w[n] = ww
                h[n] = hh
                gray[n] = block_gray(sat, xx, yy, ww, hh)
                alive[n] = 1
                first_child[n] = -1
                n_child[n] = 0
                parent[n] = c
                n += 1
                k += 1
        n_child[c] = k
        alive[c] = 0
    return n


@njit(cache=True)
def fill_owner(n, x0, y0, w, h, alive, owner):
    for c in range(n):
        if alive[c]:
            owner[y0[c]:y0[c] + h[c], x0[c]:x0[c] + w[c]] = c


@njit(cache=True, inline="always")
def _corner(cx0, cy0, cx1, cy1, xi, yi, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out,
            cnt):
    """The leaf at unit cell (xi, yi) diagonally off a corner of the leaf [cx0, cx1) x [cy0, cy1)."""
    ny = blocked.shape[0]
    nx = blocked.shape[1]
    if xi < 0 or yi < 0 or xi >= nx or yi >= ny:
        return cnt
    o = locate(xi, yi, x0, y0, w, h, alive, first_child, cx, cy, mx)
    if mark[o] == stamp:
        return cnt
    ox0 = x0[o]
    oy0 = y0[o]
    shares_edge = (min(cx1, ox0 + w[o]) - max(cx0, ox0) > 0) or (min(cy1, oy0 + h[o]) - max(cy0, oy0) > 0)
    if not shares_edge:
        # the two other unit cells at the shared corner must be free (no corner cutting)
        ix = cx0 if xi < cx0 else cx1 - 1
        iy = cy0 if yi < cy0 else cy1 - 1
        if blocked[yi, ix] or blocked[iy, xi]:
            return cnt
    mark[o] = stamp
    out[cnt] = o
    return cnt + 1


@njit(cache=True, inline="always")
def neighbors(c, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out):
    """Write the leaves adjacent to leaf ``c`` (sharing an edge or a corner) into ``out``; return count.

    Order: SW corner, bottom side left to right, SE corner, right side upwards, NE corner, top side right
    to left, NW corner, left side downwards; so a unit leaf lists its 8 neighbours as SW, S, SE, E, NE,
    N, NW, W. Along a side the walk jumps over each neighbour's extent, so the cost is O(neighbours x
    quadtree depth), not O(perimeter). ``mark`` with ``stamp`` de-duplicates.
    """
    ny = blocked.shape[0]
    nx = blocked.shape[1]
    cx0 = x0[c]
    cy0 = y0[c]
    cx1 = cx0 + w[c]
    cy1 = cy0 + h[c]
    cnt = 0
    cnt = _corner(cx0, cy0, cx1, cy1, cx0 - 1, cy0 - 1, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out, cnt)
    if cy0 - 1 >= 0:
        xi = cx0
        while xi < cx1:
            o = locate(xi, cy0 - 1, x0, y0, w, h, alive, first_child, cx, cy, mx)
            if mark[o] != stamp:
                mark[o] = stamp
                out[cnt] = o
                cnt += 1
            xi = x0[o] + w[o]
    cnt = _corner(cx0, cy0, cx1, cy1, cx1, cy0 - 1, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out, cnt)
    if cx1 < nx:
        yi = cy0
        while yi < cy1:
            o = locate(cx1, yi, x0, y0, w, h, alive, first_child, cx, cy, mx)
            if mark[o] != stamp:
                mark[o] = stamp
                out[cnt] = o
                cnt += 1
            yi = y0[o] + h[o]
    cnt = _corner(cx0, cy0, cx1, cy1, cx1, cy1, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out, cnt)
    if cy1 < ny:
        xi = cx1 - 1
        while xi >= cx0:
            o = locate(xi, cy1, x0, y0, w, h, alive, first_child, cx, cy, mx)
            if mark[o] != stamp:
                mark[o] = stamp
                out[cnt] = o
                cnt += 1
            xi = x0[o] - 1
    cnt = _corner(cx0, cy0, cx1, cy1, cx0 - 1, cy1, x0, y0, w, h, alive, first_child, cx, cy, mx, blocked, mark, stamp, out, cnt)
    if cx0 - 1 >= 0:
        yi = cy1 - 1
        while yi >= cy0:
            o = locate(cx0 - 1, yi, x0, y0, w, h, alive, first_child, cx, cy, mx)
            if mark[o] != stamp:
                mark[o] = stamp
                out[cnt] = o
                cnt += 1
            yi = y0[o] - 1
    return cnt


@njit(cache=True)
def _overlap(a, b, x0, y0, w, h):
    """(lx, ly, hx, hy): the intersection of the closed rectangles of leaves a and b (touching leaves: one
    of its sides is zero-length, both at a corner)."""
    return (max(x0[a], x0[b]), max(y0[a], y0[b]), min(x0[a] + w[a], x0[b] + w[b]),
            min(y0[a] + h[a], y0[b] + h[b]))


@njit(cache=True)
def portal(a, b, x0, y0, w, h, out):
    """Shared boundary of leaves a and b as a segment (x0, y0, x1, y1) in grid units; a point at a corner."""
    lx, ly, hx, hy = _overlap(a, b, x0, y0, w, h)
    out[0] = lx
    out[1] = ly
    out[2] = hx
    out[3] = hy


@njit(cache=True)
def portal_chain(cells, x0, y0, w, h, left, right):
    """Portals along a chain of adjacent leaves, as (left, right) endpoints seen in the travel direction."""
    for i in range(cells.shape[0] - 1):
        a = cells[i]
        b = cells[i + 1]
        lx, ly, hx, hy = _overlap(a, b, x0, y0, w, h)
        dx = (x0[b] + 0.5 * w[b]) - (x0[a] + 0.5 * w[a])
        dy = (y0[b] + 0.5 * h[b]) - (y0[a] + 0.5 * h[a])
        cr = dx * (hy - ly) - dy * (hx - lx)
        if cr > 0:
            left[i, 0] = hx
            left[i, 1] = hy
            right[i, 0] = lx
            right[i, 1] = ly
        else:
            left[i, 0] = lx
            left[i, 1] = ly
            right[i, 0] = hx
            right[i, 1] = hy


@njit(cache=True)
def descendants(cells, alive, first_child, n_child, out):
    """Leaves now covering each given cell (the cell itself if it is still a leaf); returns the count."""
    k = 0
    stack = np.empty(64, np.int32)
    for t in range(cells.shape[0]):
        top = 0
        stack[top] = cells[t]
        top += 1
        while top > 0:
            top -= 1
            x = stack[top]
            if alive[x]:
                if k >= out.shape[0]:
                    return -1
                out[k] = x
                k += 1
            else:
                f = first_child[x]
                for j in range(n_child[x]):
                    if top >= stack.shape[0]:
                        grown = np.empty(2 * stack.shape[0], np.int32)
                        grown[:top] = stack[:top]
                        stack = grown
                    stack[top] = f + j
                    top += 1
    return k
