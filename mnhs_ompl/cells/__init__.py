"""The probabilistic cell map (paper 3.1, 3.3)."""
from mnhs_ompl.cells.cellmap import CellMap

__all__ = ["CellMap"]
