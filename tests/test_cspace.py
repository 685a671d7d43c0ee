"""The C-space grid's coordinate API and the one endpoint check of the grid searches (issue 14)."""
import numpy as np
import pytest

from mnhs_ompl.cspace import CSpaceGrid, check_endpoints
from mnhs_ompl.errors import InvalidEndpointError


@pytest.fixture()
def grid():
    blocked = np.zeros((4, 6), bool)
    blocked[2, 3] = True
    return CSpaceGrid(blocked, resolution=0.5, origin=(-1.0, 2.0))


def test_units_cells_and_centres_agree(grid):
    assert grid.to_units(-1.0, 2.0) == (0.0, 0.0)
    assert grid.to_units(0.75, 3.25) == (3.5, 2.5)
    assert tuple(map(float, grid.from_units(3.5, 2.5))) == (0.75, 3.25)
    assert grid.cell_center(3, 2) == (0.75, 3.25)
    assert grid.cell_of(*grid.cell_center(3, 2)) == (3, 2)
    assert grid.cell_of(2.0, 4.0) == (5, 3)  # the far corner belongs to the last cell
    assert grid.cell_of(2.01, 4.0) is None
    assert not grid.is_free_point(0.75, 3.25) and grid.is_free_point(0.25, 3.25)


def test_check_endpoints_in_grid_units(grid):
    assert check_endpoints(grid, (0.5, 0.5), (6.0, 4.0)) == ((0, 0), (5, 3))  # far border: last cell
    assert check_endpoints(grid.blocked, (0.5, 0.5), (6.0, 4.0)) == ((0, 0), (5, 3))
    with pytest.raises(InvalidEndpointError, match=r"^goal \(3.5, 2.5\) is in collision") as e:
        check_endpoints(grid, (0.5, 0.5), (3.5, 2.5))
    assert e.value.which == "goal"
    for bad in ((6.01, 1.0), (-0.1, 1.0), (float("nan"), 1.0)):
        with pytest.raises(InvalidEndpointError, match=r"^start .* is outside the grid \[0, 6\] x \[0, 4\]"):
            check_endpoints(grid, bad, (0.5, 0.5))


def test_check_endpoints_of_cells(grid):
    assert check_endpoints(grid, (0, 0), (5, 3), cells=True) == ((0, 0), (5, 3))
    with pytest.raises(InvalidEndpointError, match=r"^start cell \(3, 2\) is blocked"):
        check_endpoints(grid, (3, 2), (0, 0), cells=True)
    with pytest.raises(InvalidEndpointError, match="^goal cell \\(6, 0\\) is outside the 6 x 4 grid"):
        check_endpoints(grid, (0, 0), (6, 0), cells=True)
    with pytest.raises(InvalidEndpointError, match="two integers"):
        check_endpoints(grid, (0, 0), (1.5, 0), cells=True)
