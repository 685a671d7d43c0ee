"""Search core (paper section 2): grid A*, MNHS over a cell map. Pure functions, typed errors."""
from mnhs_ompl.errors import NoPathError
from mnhs_ompl.search.mnhs import LeafPath, SearchStopped, mnhs, mnhs_grid

__all__ = ["LeafPath", "NoPathError", "SearchStopped", "mnhs", "mnhs_grid"]
