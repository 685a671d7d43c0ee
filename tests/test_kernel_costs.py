"""The measured faces of the private kernels (``cells.kernel_costs``, ``search.kernel_costs``) walk what they
say they walk; their times belong to ``benchmarks/profile_hmnhs.py``."""
import numpy as np

from mnhs_ompl.cells import CellMap
from mnhs_ompl.cells.kernel_costs import neighbour_walk_cost
from mnhs_ompl.cspace import CSpaceGrid
from mnhs_ompl.search.kernel_costs import open_list_costs


def test_neighbour_walk_visits_every_leafs_neighbours():
    b = np.zeros((40, 40), bool)
    b[10:30, 18:22] = True
    cm = CellMap(CSpaceGrid(b), 8)
    cm.decompose(cm.leaf_ids()[:5])
    ns, degree = neighbour_walk_cost(cm, reps=2)
    assert ns > 0
    assert degree == np.mean([len(cm.neighbors(int(c))) for c in cm.leaf_ids()])


def test_open_list_costs_are_positive_per_operation():
    churn, bands = open_list_costs(100, ops=1000)
    assert churn > 0 and bands > 0
