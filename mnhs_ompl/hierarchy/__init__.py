"""Hierarchical MNHS (paper sections 3-5)."""
from mnhs_ompl.hierarchy.generations import HMNHSParams, PlanResult, Preparation, hmnhs, prepare, warm_up
from mnhs_ompl.hierarchy.trace import GenerationTrace

__all__ = ["GenerationTrace", "HMNHSParams", "PlanResult", "Preparation", "hmnhs", "prepare", "warm_up"]
